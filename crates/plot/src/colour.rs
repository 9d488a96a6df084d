//! Colours: viridis for log10 GEAF, the colour scale of a set of maps (clipping the poorest
//! designs), and the tint and hatching of infeasible cells by their first violated constraint.

use hsm_jobs::sweep::{Cell, MapResult};
use hsm_model::constraints::ConstraintKind;
use hsm_model::design::Var;
use plotters::prelude::*;
use std::sync::LazyLock;

/// matplotlib's viridis sampled at t = 0, 1/8, ..., 1.
const VIRIDIS: [RGBColor; 9] = [
    RGBColor(68, 1, 84),
    RGBColor(71, 44, 122),
    RGBColor(59, 81, 139),
    RGBColor(44, 113, 142),
    RGBColor(33, 144, 141),
    RGBColor(39, 173, 129),
    RGBColor(92, 200, 99),
    RGBColor(170, 220, 50),
    RGBColor(253, 231, 37),
];

/// Viridis at t in [0, 1] (piecewise linear through `VIRIDIS`; non-finite t gives the
/// bottom colour).
///
/// This is plotters' colour-map interpolation over matplotlib's samples, not plotters' own
/// `ViridisRGB`: that one interpolates 8 other samples and differs from these by up to 8 units
/// in a channel (the test `viridis_matches_the_former_colours` measures both).
pub fn viridis(t: f64) -> RGBColor {
    static MAP: LazyLock<DerivedColorMap<RGBColor>> =
        LazyLock::new(|| DerivedColorMap::new(&VIRIDIS));
    let t = if t.is_finite() { t } else { 0.0 };
    MAP.get_color_normalized(t, 0.0, 1.0)
}

/// A class of infeasibility, as shaded on the maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Reason {
    Workspace,
    Singularity,
    Spacing,
    Bound,
    Rails,
    Links,
    Task,
}

impl Reason {
    pub(super) const ALL: [Reason; 7] = [
        Reason::Workspace,
        Reason::Singularity,
        Reason::Spacing,
        Reason::Bound,
        Reason::Rails,
        Reason::Links,
        Reason::Task,
    ];

    /// The shading of a constraint (every bound shares one).
    pub(super) fn of(kind: ConstraintKind) -> Reason {
        match kind {
            ConstraintKind::Workspace => Reason::Workspace,
            ConstraintKind::ArchitectureSingularity => Reason::Singularity,
            ConstraintKind::JointSpacing => Reason::Spacing,
            ConstraintKind::Bound(_) => Reason::Bound,
            ConstraintKind::ActuatorSpacing => Reason::Rails,
            ConstraintKind::LinkInterference => Reason::Links,
            ConstraintKind::Task => Reason::Task,
        }
    }

    /// The shading of a cell's first violated constraint, by its code.
    pub(super) fn of_code(code: usize) -> Reason {
        let kind = ConstraintKind::from_code(code);
        Reason::of(kind.expect("a sweep cell holds constraint codes"))
    }

    /// The legend's name of the shading (the label of its constraints).
    pub(super) fn label(self) -> &'static str {
        match self {
            Reason::Workspace => ConstraintKind::Workspace,
            Reason::Singularity => ConstraintKind::ArchitectureSingularity,
            Reason::Spacing => ConstraintKind::JointSpacing,
            Reason::Bound => ConstraintKind::Bound(Var::H),
            Reason::Rails => ConstraintKind::ActuatorSpacing,
            Reason::Links => ConstraintKind::LinkInterference,
            Reason::Task => ConstraintKind::Task,
        }
        .label()
    }

    /// (tint, hatch ink).
    fn colours(self) -> (RGBColor, RGBColor) {
        match self {
            Reason::Workspace => (RGBColor(214, 214, 214), RGBColor(90, 90, 90)),
            Reason::Singularity => (RGBColor(250, 196, 196), RGBColor(190, 30, 30)),
            Reason::Spacing => (RGBColor(255, 221, 170), RGBColor(215, 110, 0)),
            Reason::Bound => (RGBColor(205, 205, 240), RGBColor(40, 40, 140)),
            Reason::Rails => (RGBColor(200, 235, 200), RGBColor(20, 120, 40)),
            Reason::Links => (RGBColor(235, 205, 240), RGBColor(130, 30, 150)),
            Reason::Task => (RGBColor(200, 232, 238), RGBColor(0, 105, 125)),
        }
    }

    /// Whether pixel (x, y) is on the hatch: "/" workspace, "\" singularity, "x" spacing,
    /// "-" bounds, "|" actuator spacing, "+" link interference, dots the task space; period 7 px.
    fn hatch(self, x: i32, y: i32) -> bool {
        let p = 7;
        match self {
            Reason::Workspace => (x + y).rem_euclid(p) == 0,
            Reason::Singularity => (x - y).rem_euclid(p) == 0,
            Reason::Spacing => (x + y).rem_euclid(p) == 0 || (x - y).rem_euclid(p) == 0,
            Reason::Bound => y.rem_euclid(p) == 0,
            Reason::Rails => x.rem_euclid(p) == 0,
            Reason::Links => x.rem_euclid(p) == 0 || y.rem_euclid(p) == 0,
            Reason::Task => x.rem_euclid(p) < 2 && y.rem_euclid(p) < 2,
        }
    }

    pub(super) fn pixel(self, x: i32, y: i32) -> RGBColor {
        let (tint, ink) = self.colours();
        if self.hatch(x, y) {
            ink
        } else {
            tint
        }
    }
}

/// Share of the largest log10 GEAF values above the top of the colour scale (drawn in its top
/// colour), so that a few very poor designs do not flatten the rest of the scale.
pub const CLIP_SHARE: f64 = 0.02;

/// Which colour range the maps of a sweep are drawn on (`sweep --colour-scale`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ColourScale {
    /// One range over every map of the sweep (the maps compare by colour).
    #[default]
    Shared,
    /// Each map (and each overview panel) on its own range (each map's detail shows).
    PerMap,
}

/// The log10 GEAF colour scale of some maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Scale {
    pub(super) lo: f64,
    pub(super) hi: f64,
    /// Whether values above `hi` exist (drawn in the top colour).
    pub(super) clipped: bool,
}

impl Scale {
    /// From the least value to the (1 - CLIP_SHARE) quantile, over the feasible cells (else
    /// every finite cell).
    pub(super) fn of<'a>(maps: impl Iterator<Item = &'a MapResult> + Clone) -> Scale {
        let values = |feasible_only: bool| -> Vec<f64> {
            maps.clone()
                .flat_map(|m| m.cells.iter())
                .filter(|c| c.geaf.is_finite() && c.geaf > 0.0 && (!feasible_only || c.feasible()))
                .map(|c| c.geaf.log10())
                .collect()
        };
        let mut v = values(true);
        if v.is_empty() {
            v = values(false);
        }
        if v.is_empty() {
            return Scale {
                lo: 0.0,
                hi: 1.0,
                clipped: false,
            };
        }
        v.sort_by(f64::total_cmp);
        let lo = v[0];
        let max = v[v.len() - 1];
        let q = v[((v.len() - 1) as f64 * (1.0 - CLIP_SHARE)).round() as usize];
        let hi = if q > lo { q } else { max };
        if hi - lo < 1e-9 {
            return Scale {
                lo: lo - 0.5,
                hi: hi + 0.5,
                clipped: false,
            };
        }
        Scale {
            lo,
            hi,
            clipped: max > hi,
        }
    }

    fn t(&self, log10: f64) -> f64 {
        (log10 - self.lo) / (self.hi - self.lo)
    }

    /// The GEAF ratio the colour range spans (top colour over bottom colour).
    pub(super) fn ratio(&self) -> f64 {
        10f64.powf(self.hi - self.lo)
    }

    /// Decimals for tick labels of this range.
    pub(super) fn decimals(&self) -> usize {
        let step = (self.hi - self.lo) / 6.0;
        (-step.log10()).ceil().clamp(1.0, 4.0) as usize
    }
}

pub(super) fn cell_pixel(c: &Cell, scale: &Scale, x: i32, y: i32) -> RGBColor {
    match c.first_violation() {
        None if c.geaf.is_finite() => viridis(scale.t(c.geaf.log10())),
        None => Reason::Workspace.pixel(x, y),
        Some(code) => Reason::of_code(code).pixel(x, y),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hand-written viridis this module had before it used plotters' colour maps.
    fn former_viridis(t: f64) -> RGBColor {
        const C: [(f64, f64, f64); 9] = [
            (68.0, 1.0, 84.0),
            (71.0, 44.0, 122.0),
            (59.0, 81.0, 139.0),
            (44.0, 113.0, 142.0),
            (33.0, 144.0, 141.0),
            (39.0, 173.0, 129.0),
            (92.0, 200.0, 99.0),
            (170.0, 220.0, 50.0),
            (253.0, 231.0, 37.0),
        ];
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let s = t * 8.0;
        let k = (s.floor() as usize).min(7);
        let f = s - k as f64;
        let (a, b) = (C[k], C[k + 1]);
        let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
        RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
    }

    fn channel_diff(a: RGBColor, b: RGBColor) -> u8 {
        [(a.0, b.0), (a.1, b.1), (a.2, b.2)]
            .iter()
            .map(|&(x, y)| x.abs_diff(y))
            .max()
            .unwrap()
    }

    #[test]
    fn viridis_matches_the_former_colours() {
        // over t in [0, 1]: equal but for rounding at exact halves (at most 1 unit)
        let n = 200_000;
        let (mut max, mut differ) = (0, 0);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let d = channel_diff(viridis(t), former_viridis(t));
            max = max.max(d);
            differ += (d > 0) as usize;
        }
        assert!(max <= 1, "max channel difference {max}");
        assert!(differ * 10_000 <= n, "{differ} of {n} samples differ");
        // the colour bar's 200 steps, the ends and non-finite t: identical
        for k in 0..200 {
            let t = (k as f64 + 0.5) / 200.0;
            assert_eq!(viridis(t), former_viridis(t), "t = {t}");
        }
        for t in [
            -1.0,
            0.0,
            1.0,
            2.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(viridis(t), former_viridis(t), "t = {t}");
        }
        // plotters' own ViridisRGB (other samples) is visibly off: not used
        let max_own = (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                channel_diff(ViridisRGB.get_color(t), former_viridis(t))
            })
            .max()
            .unwrap();
        assert!(max_own >= 5, "ViridisRGB differs by at most {max_own}");
    }
}

//! The workspace volume by columns: the room of a design as one number, fast enough to be an
//! objective (the accuracy-room front, `optimise --min-volume`).
//!
//! ## Why columns
//! At R = I each chain's conditions on a vertical line (x, y fixed) are polynomial in the
//! height. With d = B_i - A_i,0 = (dx, dy, w) (w the height above the rail start, so w = z +
//! B'_iz - A_i,0z), c = a_i . d = p + a_z w and |d|^2 = q + w^2 (p = a_x dx + a_y dy,
//! q = dx^2 + dy^2):
//!
//! * reachable: disc(w) = c^2 - |d|^2 + l^2 = (a_z^2 - 1) w^2 + 2 p a_z w + p^2 - q + l^2
//!   >= 0, a downward parabola (a_z < 1): one interval;
//! * lambda = c - sqrt(disc) >= 0 exactly when c >= 0 and |d|^2 >= l^2 (the platform joint is
//!   outside the sphere of radius l around the rail start): a half line and the outside of
//!   an interval;
//! * lambda <= lambda_max exactly when c <= lambda_max or |d - lambda_max a_i|^2 <= l^2
//!   ((c - L)^2 <= disc expands to the second): a half line or an interval.
//!
//! So a chain's in-stroke heights on the line are a few intervals whose ends are roots of
//! quadratics, found in closed form; the workspace's heights are their intersection over the
//! six chains. The volume is then a sum over N x N columns of the box's x-y extent (midpoint
//! rule in x and y), the z direction exact: N^2 columns rather than N^3 points, and no
//! discretisation error in z.
//!
//! ## Singularity, link interference and accuracy
//! * The singular poses (some c_i below [`crate::error_model::SINGULAR_COS`], or the scaled G
//!   with a condition number above [`crate::error_model::KAPPA_SINGULAR`]) form shells around
//!   surfaces whose thickness is of the order of those thresholds (1e-9 and 1e-6 relative):
//!   they have no measurable volume, and the column volume does not remove them. (The point
//!   grid removes the grid points that fall in them: none on the paper designs' 128^3 grids.)
//! * The link rule and the accuracy limit are decided only inside the intervals, on the z
//!   cells of an N-cell lattice over the box's height (the point grid's z cells): each cell's
//!   part inside an interval is decided at the cell centre, or at the part's midpoint where the
//!   centre lies outside, and counts with its length. The link rule is pruned by capsules
//!   (below) before anything is measured exactly, so a column far from any interference costs
//!   a few distances.
//!
//! The capsule bound: the link of chain i at a decision point k has its slider within
//! |lambda_k - lambda_m| and its platform joint within |z_k - z_m| of those of decision point
//! m, so every point of it is within r = the larger of the two of the link at m, and its
//! distance to any set is at least the distance of the link at m less r. A pair is ruled out
//! for a whole interval by its boxes (the link's over the interval's points, the rail's), else
//! by that bound at the interval's middle point with the interval's radii; a pair left is
//! walked along the points, measured exactly at a point only where the links have moved by
//! the last measured distance's slack since it was measured.

use super::bounds::workspace_box;
use crate::collision::{boxes_apart, distance2_known_lengths, inverse_length2, Rails};
use crate::design::Design;
use crate::geometry::Geometry;
use crate::kinematics::Frame;
use crate::math::{at, dot, sub, Mat3, Real, Vec3, CHAINS, V3};
use crate::position_error::PositionAccuracy;
use serde::Serialize;

/// Default columns per side of the box (N): the volume within 0.1 % of the 512-column value
/// on the paper designs (measured in the tests).
pub const DEFAULT_COLUMNS: usize = 32;
/// Fewest and most columns per side.
pub const MIN_COLUMNS: usize = 4;
pub const MAX_COLUMNS: usize = 2048;

/// Most intervals a set on one line holds here (a chain's set has at most three, the
/// intersection over chains at most the sum of the counts).
const CAP: usize = 8;

/// What a column volume computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeSpec {
    /// Columns per side (N); the z cells of the link rule and the accuracy limit are N too.
    pub columns: usize,
    /// The link rule's clearance (mm).
    pub link_clearance: Real,
    /// 3 sigma limits of x, y and z (um) of the accuracy-constrained volume, if asked for.
    pub max_error_um: Option<[Real; 3]>,
}

impl Default for VolumeSpec {
    fn default() -> Self {
        VolumeSpec {
            columns: DEFAULT_COLUMNS,
            link_clearance: crate::design::Limits::default().link_clearance,
            max_error_um: None,
        }
    }
}

/// The room of one design at R = I, by columns.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ColumnVolume {
    /// Reachable and in stroke (mm^3).
    pub volume_mm3: Real,
    /// ... and free of link interference (mm^3): V of the accuracy-room front (docs/model.md).
    pub volume_collision_free_mm3: Real,
    /// ... and within the accuracy limit (mm^3), with one.
    pub volume_accurate_mm3: Option<Real>,
}

/// A set of disjoint closed intervals on a line, in increasing order.
#[derive(Debug, Clone, Copy)]
struct Intervals {
    len: usize,
    at: [[Real; 2]; CAP],
}

impl Intervals {
    const EMPTY: Intervals = Intervals {
        len: 0,
        at: [[0.0; 2]; CAP],
    };

    fn push(&mut self, lo: Real, hi: Real) {
        if !(hi > lo) {
            return;
        }
        if self.len > 0 && self.at[self.len - 1][1] >= lo {
            self.at[self.len - 1][1] = self.at[self.len - 1][1].max(hi);
        } else if self.len < CAP {
            self.at[self.len] = [lo, hi];
            self.len += 1;
        }
    }

    fn as_slice(&self) -> &[[Real; 2]] {
        &self.at[..self.len]
    }

    /// The intersection with another set.
    fn intersect(&self, o: &Intervals) -> Intervals {
        let mut out = Intervals::EMPTY;
        let (a, b) = (self.as_slice(), o.as_slice());
        let (mut i, mut j) = (0, 0);
        while i < a.len() && j < b.len() {
            let lo = a[i][0].max(b[j][0]);
            let hi = a[i][1].min(b[j][1]);
            out.push(lo, hi);
            if a[i][1] < b[j][1] {
                i += 1;
            } else {
                j += 1;
            }
        }
        out
    }
}

/// One chain's terms on the columns: A_i,0, a_i and B'_i at R = I, l_i and the stroke.
#[derive(Debug, Clone, Copy)]
struct Chain {
    a0: V3,
    a: V3,
    bp: V3,
    l: Real,
    stroke: Real,
}

impl Chain {
    /// The heights z (clipped to [z_lo, z_hi]) of the line through (x, y) at which the chain
    /// is reachable and in stroke.
    fn heights(&self, x: Real, y: Real, z_lo: Real, z_hi: Real) -> Intervals {
        let mut out = Intervals::EMPTY;
        let dx = x + self.bp[0] - self.a0[0];
        let dy = y + self.bp[1] - self.a0[1];
        let shift = self.bp[2] - self.a0[2];
        let [ax, ay, az] = self.a;
        let (l2, big_l) = (self.l * self.l, self.stroke);
        let p = ax * dx + ay * dy;
        let q = dx * dx + dy * dy;
        // w range: the box, then reachability (disc >= 0), then c >= 0.
        let (mut lo, mut hi) = (z_lo + shift, z_hi + shift);
        let qa = az * az - 1.0;
        let qb = p * az;
        let qc = p * p - q + l2;
        if qa < -1e-12 {
            let d = qb * qb - qa * qc;
            if !(d >= 0.0) {
                return out;
            }
            let s = d.sqrt();
            // qa < 0: the larger root is (-qb - s) / qa.
            lo = lo.max((-qb + s) / qa);
            hi = hi.min((-qb - s) / qa);
        } else if qb.abs() > 0.0 {
            // A vertical rail: disc = 2 qb w + qc, linear.
            let w0 = -qc / (2.0 * qb);
            if qb > 0.0 {
                lo = lo.max(w0);
            } else {
                hi = hi.min(w0);
            }
        } else if qc < 0.0 {
            return out;
        }
        // c = p + az w >= 0 (az > 0 for every valid design; az = 0 leaves c = p).
        if az > 0.0 {
            lo = lo.max(-p / az);
        } else if p < 0.0 {
            return out;
        }
        if !(hi > lo) {
            return out;
        }
        // The other conditions change only at these heights inside (lo, hi).
        let mut cuts = [0.0; 5];
        let mut n = 0;
        let mut cut = |w: Real| {
            if w > lo && w < hi {
                cuts[n] = w;
                n += 1;
            }
        };
        if l2 > q {
            let s = (l2 - q).sqrt();
            cut(-s);
            cut(s);
        }
        if az > 0.0 {
            cut((big_l - p) / az);
        }
        let ex = dx - big_l * ax;
        let ey = dy - big_l * ay;
        let q1 = ex * ex + ey * ey;
        if l2 > q1 {
            let s = (l2 - q1).sqrt();
            cut(big_l * az - s);
            cut(big_l * az + s);
        }
        let cuts = &mut cuts[..n];
        cuts.sort_unstable_by(Real::total_cmp);
        let holds = |w: Real| {
            let c = p + az * w;
            let f0 = q + w * w - l2;
            let ew = w - big_l * az;
            let f1 = q1 + ew * ew - l2;
            f0 >= 0.0 && (c <= big_l || f1 <= 0.0)
        };
        let mut from = lo;
        for &to in cuts.iter().chain(std::iter::once(&hi)) {
            if to > from && holds(0.5 * (from + to)) {
                out.push(from - shift, to - shift);
            }
            from = to;
        }
        out
    }

    /// The slider travel at height w above the rail start (column offsets dx, dy), NaN when
    /// unreachable.
    #[inline]
    fn travel(&self, dx: Real, dy: Real, w: Real) -> Real {
        let c = self.a[0] * dx + self.a[1] * dy + self.a[2] * w;
        let d2 = dx * dx + dy * dy + w * w;
        c - (c * c - d2 + self.l * self.l).sqrt()
    }
}

/// A design prepared for column volumes.
#[derive(Debug, Clone)]
pub struct ColumnModel {
    geometry: Geometry,
    chains: [Chain; CHAINS],
    lo: [Real; 3],
    hi: [Real; 3],
    empty: bool,
    /// Whether the design is its own mirror image under y -> -y (a nominal design), so that
    /// the rows of columns at y and -y hold the same heights and only half are computed.
    mirror: bool,
    /// Each rail's box.
    rail_box: [(V3, V3); CHAINS],
}

impl ColumnModel {
    /// The nominal geometry of `design`, at R = I.
    pub fn new(design: &Design) -> ColumnModel {
        let mut m = ColumnModel::from_geometry(Geometry::from_design(design));
        // The mirror takes the box onto itself up to rounding; make its y range symmetric
        // (it still contains the workspace).
        let y = m.hi[1].max(-m.lo[1]);
        m.lo[1] = -y;
        m.hi[1] = y;
        m.mirror = true;
        m
    }

    /// Any geometry at R = I.
    pub fn from_geometry(g: Geometry) -> ColumnModel {
        let b = workspace_box(&g, &Mat3::identity());
        let p = |v: &Vec3| [v.x, v.y, v.z];
        let rail_box = std::array::from_fn(|j| {
            let (a, b) = (p(&g.a0[j]), p(&g.rail_end(j)));
            (
                std::array::from_fn(|c| a[c].min(b[c])),
                std::array::from_fn(|c| a[c].max(b[c])),
            )
        });
        ColumnModel {
            chains: std::array::from_fn(|i| Chain {
                a0: p(&g.a0[i]),
                a: p(&g.a[i]),
                bp: p(&g.bp[i]),
                l: g.l[i],
                stroke: g.lambda_max,
            }),
            geometry: g,
            lo: b.lo,
            hi: b.hi,
            empty: b.is_empty(),
            mirror: false,
            rail_box,
        }
    }

    /// The workspace's heights on the vertical line through (x, y): reachable and in stroke
    /// for every chain.
    fn heights(&self, x: Real, y: Real) -> Intervals {
        let (z_lo, z_hi) = (self.lo[2], self.hi[2]);
        let mut set = self.chains[0].heights(x, y, z_lo, z_hi);
        for c in &self.chains[1..] {
            if set.len == 0 {
                break;
            }
            set = set.intersect(&c.heights(x, y, z_lo, z_hi));
        }
        set
    }

    /// The geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// The box's corners (mm; the y range symmetric for a nominal design).
    pub fn bounds(&self) -> ([Real; 3], [Real; 3]) {
        (self.lo, self.hi)
    }

    /// Whether the box, and so the workspace, is empty.
    pub fn is_empty(&self) -> bool {
        self.empty
    }

    /// Whether the point (x, y, z) is in the workspace by the column sets (for tests: the
    /// point verdict of reach and stroke, singularity aside).
    pub fn contains(&self, x: Real, y: Real, z: Real) -> bool {
        self.heights(x, y)
            .as_slice()
            .iter()
            .any(|iv| iv[0] <= z && z <= iv[1])
    }

    /// The volume on `spec.columns`^2 columns (the z cells of the link rule and the accuracy
    /// limit: `spec.columns` over the box's height). `accuracy` is needed with a limit.
    pub fn volume(&self, spec: &VolumeSpec, accuracy: Option<&PositionAccuracy>) -> ColumnVolume {
        let mut out = ColumnVolume {
            volume_accurate_mm3: spec.max_error_um.map(|_| 0.0),
            ..ColumnVolume::default()
        };
        if self.empty {
            return out;
        }
        let n = spec.columns.clamp(MIN_COLUMNS, MAX_COLUMNS);
        let h: [Real; 3] = std::array::from_fn(|k| (self.hi[k] - self.lo[k]) / n as Real);
        let area = h[0] * h[1];
        let mut scratch = Scratch::default();
        let (mut v, mut v_free, mut v_acc) = (0.0, 0.0, 0.0);
        // With the mirror, rows below the middle count twice and a middle row (odd n) once.
        let rows = if self.mirror { n.div_ceil(2) } else { n };
        for iy in 0..rows {
            let y = self.lo[1] + (iy as Real + 0.5) * h[1];
            let weight = if self.mirror && 2 * iy + 1 != n {
                2.0
            } else {
                1.0
            };
            let (mut rv, mut rf, mut ra) = (0.0, 0.0, 0.0);
            for ix in 0..n {
                let x = self.lo[0] + (ix as Real + 0.5) * h[0];
                let set = self.heights(x, y);
                for iv in set.as_slice() {
                    rv += iv[1] - iv[0];
                    let (free, acc) = self.decide(x, y, *iv, h[2], spec, accuracy, &mut scratch);
                    rf += free;
                    ra += acc;
                }
            }
            v += weight * rv;
            v_free += weight * rf;
            v_acc += weight * ra;
        }
        out.volume_mm3 = v * area;
        out.volume_collision_free_mm3 = v_free * area;
        if out.volume_accurate_mm3.is_some() {
            out.volume_accurate_mm3 = Some(v_acc * area);
        }
        out
    }

    /// The lengths of interval `iv` of the column (x, y) that are free of link interference,
    /// and free and within the accuracy limit.
    #[allow(clippy::too_many_arguments)]
    fn decide(
        &self,
        x: Real,
        y: Real,
        iv: [Real; 2],
        hz: Real,
        spec: &VolumeSpec,
        accuracy: Option<&PositionAccuracy>,
        s: &mut Scratch,
    ) -> (Real, Real) {
        // The decision points and their lengths.
        s.z.clear();
        s.w.clear();
        let cell = |z: Real| ((z - self.lo[2]) / hz).floor();
        let (k0, k1) = (cell(iv[0]) as i64, cell(iv[1]) as i64);
        for k in k0..=k1 {
            let c_lo = self.lo[2] + k as Real * hz;
            let (a, b) = (c_lo.max(iv[0]), (c_lo + hz).min(iv[1]));
            if !(b > a) {
                continue;
            }
            let centre = c_lo + 0.5 * hz;
            let at = if a <= centre && centre <= b {
                centre
            } else {
                0.5 * (a + b)
            };
            s.z.push(at);
            s.w.push(b - a);
        }
        let m = s.z.len();
        if m == 0 {
            return (0.0, 0.0);
        }
        // Travels, sliders and links at every decision point.
        s.lambda.clear();
        for c in &self.chains {
            let dx = x + c.bp[0] - c.a0[0];
            let dy = y + c.bp[1] - c.a0[1];
            let shift = c.bp[2] - c.a0[2];
            s.lambda
                .extend(s.z.iter().map(|&z| c.travel(dx, dy, z + shift)));
        }
        s.bad.clear();
        s.bad.resize(m, false);
        self.link_rule(x, y, spec.link_clearance, s);
        let mut free = 0.0;
        let mut acc = 0.0;
        for k in 0..m {
            if s.bad[k] {
                continue;
            }
            free += s.w[k];
            if let (Some(lim), Some(pa)) = (spec.max_error_um, accuracy) {
                let frame = Frame {
                    position: Vec3::new(x, y, s.z[k]),
                    rotation: Mat3::identity(),
                };
                let ok = crate::kinematics::inverse_frame(&self.geometry, &frame)
                    .ok()
                    .and_then(|sol| pa.three_sigma_regular(&sol, &frame))
                    .is_some_and(|e| (0..3).all(|j| e[j] <= lim[j]));
                if ok {
                    acc += s.w[k];
                }
            }
        }
        (free, acc)
    }

    /// Marks in `s.bad` the decision points at which some link comes closer than `clearance`
    /// to another chain's rail or link (the pairs of [`crate::collision::Rails::link_clearance`],
    /// measured the same way), measuring a pair exactly only where the capsule bound cannot
    /// clear it: first over the whole interval, then walking the points, a point is clear
    /// while the links have moved less than the last measured distance's slack.
    fn link_rule(&self, x: Real, y: Real, clearance: Real, s: &mut Scratch) {
        let m = s.z.len();
        let lim2 = clearance * clearance;
        // Sliders, links and their inverse squared lengths, chain-major.
        s.slider.clear();
        s.link.clear();
        s.inv.clear();
        for (i, c) in self.chains.iter().enumerate() {
            for k in 0..m {
                let a = at(&c.a0, &c.a, s.lambda[i * m + k]);
                let b = [x + c.bp[0], y + c.bp[1], s.z[k] + c.bp[2]];
                let d = sub(&b, &a);
                s.slider.push(a);
                s.inv.push(inverse_length2(dot(&d, &d)));
                s.link.push(d);
            }
        }
        let rails: [V3; CHAINS] = std::array::from_fn(|j| {
            let c = &self.chains[j];
            c.a.map(|v| v * c.stroke)
        });
        let inv_rail = inverse_length2(self.geometry.lambda_max * self.geometry.lambda_max);
        let dist2 = |s: &Scratch, i: usize, j: usize, rail: bool, k: usize| -> Real {
            let (u, v) = (i * m + k, j * m + k);
            if rail {
                let r = sub(&s.slider[u], &self.chains[j].a0);
                distance2_known_lengths(&r, &s.link[u], s.inv[u], &rails[j], inv_rail)
            } else {
                let r = sub(&s.slider[u], &s.slider[v]);
                distance2_known_lengths(&r, &s.link[u], s.inv[u], &s.link[v], s.inv[v])
            }
        };
        // How far chain i's link at point k is from its link at point k0.
        let moved = |s: &Scratch, i: usize, k: usize, k0: usize| -> Real {
            (s.lambda[i * m + k] - s.lambda[i * m + k0])
                .abs()
                .max((s.z[k] - s.z[k0]).abs())
        };
        // Boxes first: each link's over the points (its sliders' and platform joints'), each
        // rail's.
        let link_box: [(V3, V3); CHAINS] = std::array::from_fn(|i| {
            let (mut lo, mut hi) = ([Real::INFINITY; 3], [Real::NEG_INFINITY; 3]);
            for k in 0..m {
                let a = &s.slider[i * m + k];
                let b = [
                    a[0] + s.link[i * m + k][0],
                    a[1] + s.link[i * m + k][1],
                    a[2] + s.link[i * m + k][2],
                ];
                for c in 0..3 {
                    lo[c] = lo[c].min(a[c]).min(b[c]);
                    hi[c] = hi[c].max(a[c]).max(b[c]);
                }
            }
            (lo, hi)
        });
        let mid = m / 2;
        let radii: [Real; CHAINS] =
            std::array::from_fn(|i| (0..m).fold(0.0, |r: Real, k| r.max(moved(s, i, k, mid))));
        for pair in Rails::pairs(0) {
            let (i, j, rail) = (pair.first, pair.second, pair.rail);
            let other = if rail {
                &self.rail_box[j]
            } else {
                &link_box[j]
            };
            if boxes_apart(&link_box[i], other, clearance) {
                continue;
            }
            let slack = |r: [Real; 2]| r[0] + if rail { 0.0 } else { r[1] };
            if dist2(s, i, j, rail, mid).sqrt() - slack([radii[i], radii[j]]) >= clearance {
                continue;
            }
            // The walk: `last` is the last point measured, `spare` its distance less the
            // clearance.
            let (mut last, mut spare) = (0, Real::NEG_INFINITY);
            for k in 0..m {
                if spare > 0.0 && slack([moved(s, i, k, last), moved(s, j, k, last)]) < spare {
                    continue;
                }
                let e2 = dist2(s, i, j, rail, k);
                if e2 < lim2 {
                    s.bad[k] = true;
                }
                last = k;
                spare = e2.sqrt() - clearance;
            }
        }
    }
}

/// Buffers reused from interval to interval.
#[derive(Debug, Default)]
struct Scratch {
    /// Decision heights and their lengths.
    z: Vec<Real>,
    w: Vec<Real>,
    /// `lambda[i * m + k]`: chain i's travel at point k.
    lambda: Vec<Real>,
    /// Points that fail the link rule.
    bad: Vec<bool>,
    /// Chain-major (index `i * m + k`): slider i, link i (slider to platform joint) and its
    /// inverse squared length at point k.
    slider: Vec<V3>,
    link: Vec<V3>,
    inv: Vec<Real>,
}

/// The column volumes of `designs`, a design per rayon task on the calling pool.
pub fn volumes(
    designs: &[Design],
    spec: &VolumeSpec,
    accuracy: &PositionAccuracy,
) -> Vec<ColumnVolume> {
    use rayon::prelude::*;
    designs
        .par_iter()
        .map(|d| column_volume(d, spec, Some(accuracy)))
        .collect()
}

/// The column volume of `design` (R = I) with `spec`; `accuracy` needed with a limit.
pub fn column_volume(
    design: &Design,
    spec: &VolumeSpec,
    accuracy: Option<&PositionAccuracy>,
) -> ColumnVolume {
    ColumnModel::new(design).volume(spec, accuracy)
}

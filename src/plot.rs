//! PNG plots (plotters, bitmap backend, the bundled DejaVu Sans font: no system libraries).
//!
//! * [`map_png`]: heatmap of log10 GEAF over one sweep map, with a colour bar, axes in real units,
//!   the infeasible cells tinted and hatched by their first violated constraint (with a legend),
//!   the base design and the best feasible cell marked;
//! * [`overview_png`]: all maps of a sweep as a corner plot on one colour scale;
//! * [`convergence_png`]: best GEAF (log scale) against evaluations, for the optimiser;
//! * [`designs_png`]: top and side views of HexaSlide designs at their region-centre pose.
//!
//! Images are drawn into memory and written atomically.

use crate::design::{Design, Problem, RegionSpec, Var};
use crate::geometry::Geometry;
use crate::kinematics::{inverse, Pose};
use crate::math::{Vec3, CHAINS};
use crate::region::Region;
use crate::sweep::{Cell, MapResult, SweepError, CONSTRAINTS};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::ops::Range;
use std::path::Path;

/// The bundled font (DejaVu Sans; licence in data/fonts/).
static FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");
const SANS: &str = "sans-serif";

/// Pixel size of a map image.
pub const MAP_SIZE: (u32, u32) = (960, 700);
/// Pixel size of a convergence plot.
pub const CONVERGENCE_SIZE: (u32, u32) = (800, 500);
/// Width of one design's column in [`designs_png`] (each view is a square of this size).
pub const DESIGN_PANEL: u32 = 460;
/// Height of the side view of a design in [`designs_png`].
pub const DESIGN_SIDE: u32 = 330;
/// Height of the text line under each design's views.
const DESIGN_FOOTER: u32 = 40;
/// Width of the colour bar and legend column of the overview.
const OVERVIEW_SIDE: u32 = 260;
/// Height of the overview's title strip.
const OVERVIEW_TOP: u32 = 50;

type DrawResult<T = ()> = Result<T, Box<dyn Error>>;

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(SANS, FontStyle::Normal, FONT).is_err() {
            panic!("the bundled DejaVu Sans font is not a valid TrueType font");
        }
    });
}

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (SANS, size).into_font().color(&BLACK)
}

/// Render `draw` into an RGB buffer of `size` and write it as PNG to `path`, atomically.
pub(crate) fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
) -> Result<(), SweepError> {
    register_font();
    let fail = |m: String| SweepError::Plot {
        path: path.display().to_string(),
        message: m,
    };
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        draw(&root).map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    let png = encode_png(&buf, size).map_err(|e| fail(e.to_string()))?;
    crate::io::write_atomic(path, &png).map_err(|e| SweepError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// Encode an RGB8 buffer as PNG.
pub fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut wr = enc.write_header()?;
        wr.write_image_data(rgb)?;
    }
    Ok(out)
}

// ---------------------------------------------------------------------------------------------
// Colours

/// Viridis at t in [0, 1] (piecewise linear through 9 reference colours).
pub fn viridis(t: f64) -> RGBColor {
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

/// A class of infeasibility, as shaded on the maps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Reason {
    Workspace,
    Singularity,
    Spacing,
    Bound,
}

impl Reason {
    const ALL: [Reason; 4] = [
        Reason::Workspace,
        Reason::Singularity,
        Reason::Spacing,
        Reason::Bound,
    ];

    fn of(code: usize) -> Reason {
        match CONSTRAINTS[code] {
            "workspace" => Reason::Workspace,
            "architecture_singularity" => Reason::Singularity,
            "joint_spacing" => Reason::Spacing,
            _ => Reason::Bound,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Reason::Workspace => "workspace",
            Reason::Singularity => "arch. singularity",
            Reason::Spacing => "joint spacing",
            Reason::Bound => "bounds",
        }
    }

    /// (tint, hatch ink).
    fn colours(self) -> (RGBColor, RGBColor) {
        match self {
            Reason::Workspace => (RGBColor(214, 214, 214), RGBColor(90, 90, 90)),
            Reason::Singularity => (RGBColor(250, 196, 196), RGBColor(190, 30, 30)),
            Reason::Spacing => (RGBColor(255, 221, 170), RGBColor(215, 110, 0)),
            Reason::Bound => (RGBColor(205, 205, 240), RGBColor(40, 40, 140)),
        }
    }

    /// Whether pixel (x, y) is on the hatch: "/" workspace, "\" singularity, "x" spacing,
    /// "-" bounds; period 7 px.
    fn hatch(self, x: i32, y: i32) -> bool {
        let p = 7;
        match self {
            Reason::Workspace => (x + y).rem_euclid(p) == 0,
            Reason::Singularity => (x - y).rem_euclid(p) == 0,
            Reason::Spacing => (x + y).rem_euclid(p) == 0 || (x - y).rem_euclid(p) == 0,
            Reason::Bound => y.rem_euclid(p) == 0,
        }
    }

    fn pixel(self, x: i32, y: i32) -> RGBColor {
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

/// The log10 GEAF colour scale of some maps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scale {
    lo: f64,
    hi: f64,
    /// Whether values above `hi` exist (drawn in the top colour).
    clipped: bool,
}

impl Scale {
    /// From the least value to the (1 - CLIP_SHARE) quantile, over the feasible cells (else
    /// every finite cell).
    fn of<'a>(maps: impl Iterator<Item = &'a MapResult> + Clone) -> Scale {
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

    /// Decimals for tick labels of this range.
    fn decimals(&self) -> usize {
        let step = (self.hi - self.lo) / 6.0;
        (-step.log10()).ceil().clamp(1.0, 4.0) as usize
    }
}

fn cell_pixel(c: &Cell, scale: &Scale, x: i32, y: i32) -> RGBColor {
    match c.first_violation() {
        None if c.geaf.is_finite() => viridis(scale.t(c.geaf.log10())),
        None => Reason::Workspace.pixel(x, y),
        Some(code) => Reason::of(code).pixel(x, y),
    }
}

// ---------------------------------------------------------------------------------------------
// Maps

fn axis_label(v: Var) -> String {
    format!("{} [{}]", v.name(), v.unit())
}

/// Data range of a map axis: the levels with half a cell either side.
fn axis_range(levels: &[f64]) -> Range<f64> {
    let n = levels.len();
    let d = (levels[n - 1] - levels[0]) / (n - 1) as f64;
    (levels[0] - d / 2.0)..(levels[n - 1] + d / 2.0)
}

/// Paint the cells of a map into the pixel rectangle of a chart's plotting area.
fn paint_cells<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    px: (Range<i32>, Range<i32>),
    map: &MapResult,
    scale: &Scale,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = map.n();
    let (xr, yr) = px;
    let (w, h) = ((xr.end - xr.start).max(1), (yr.end - yr.start).max(1));
    let cols: Vec<usize> = (xr.start..xr.end)
        .map(|x| ((((x - xr.start) as f64 + 0.5) / w as f64 * n as f64) as usize).min(n - 1))
        .collect();
    for y in yr.clone() {
        let from_top = (((y - yr.start) as f64 + 0.5) / h as f64 * n as f64) as usize;
        let j = n - 1 - from_top.min(n - 1);
        for (x, &i) in (xr.start..xr.end).zip(&cols) {
            let c = map.cell(i, j);
            root.draw_pixel((x, y), &cell_pixel(c, scale, x, y))?;
        }
    }
    Ok(())
}

fn in_range(r: &Range<f64>, v: f64) -> bool {
    v >= r.start && v <= r.end
}

/// Draw the base-design and best-cell markers on a map chart.
fn draw_markers<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    map: &MapResult,
    base: &Design,
    xr: &Range<f64>,
    yr: &Range<f64>,
    size: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let bx = base.get(map.x);
    let by = base.get(map.y);
    if in_range(xr, bx) && in_range(yr, by) {
        base_marker(chart.plotting_area(), (bx, by), size)?;
    }
    if let Some(b) = map.best() {
        best_marker(chart.plotting_area(), (b.x, b.y), size)?;
    }
    Ok(())
}

fn base_marker<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    at: CT::From,
    size: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
    CT::From: Clone,
{
    area.draw(&Cross::new(at.clone(), size + 1, WHITE.stroke_width(5)))?;
    area.draw(&Cross::new(at, size, BLACK.stroke_width(2)))?;
    Ok(())
}

fn best_marker<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    at: CT::From,
    size: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
    CT::From: Clone,
{
    area.draw(&Circle::new(at.clone(), size + 1, WHITE.stroke_width(5)))?;
    area.draw(&Circle::new(at, size, RED.stroke_width(3)))?;
    Ok(())
}

/// A vertical colour bar of log10 GEAF.
fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, scale: &Scale) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut bar = ChartBuilder::on(area)
        .margin_top(10)
        .margin_bottom(10)
        .margin_left(10)
        .set_label_area_size(LabelAreaPosition::Right, 70)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)?;
    let decimals = scale.decimals();
    let desc = if scale.clipped {
        format!("log10 GEAF (top {:.0}% clipped)", CLIP_SHARE * 100.0)
    } else {
        "log10 GEAF".to_string()
    };
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| format!("{v:.decimals$}"))
        .y_desc(desc)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .draw()?;
    let steps = 200;
    let d = (scale.hi - scale.lo) / steps as f64;
    bar.draw_series((0..steps).map(|k| {
        let v0 = scale.lo + d * k as f64;
        Rectangle::new(
            [(0.0, v0), (1.0, v0 + d)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))?;
    Ok(())
}

/// The legend: the infeasibility shadings that occur, then the two markers.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    origin: (i32, i32),
    reasons: &[Reason],
    has_best: bool,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (x0, mut y) = origin;
    area.draw(&Text::new(
        "infeasible (first violated):",
        (x0, y),
        font(14),
    ))?;
    y += 22;
    for r in reasons {
        for py in y..y + 16 {
            for px in x0..x0 + 30 {
                area.draw_pixel((px, py), &r.pixel(px, py))?;
            }
        }
        area.draw(&Rectangle::new(
            [(x0, y), (x0 + 30, y + 16)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(r.label(), (x0 + 40, y + 1), font(14)))?;
        y += 24;
    }
    if reasons.is_empty() {
        area.draw(&Text::new("(none)", (x0 + 40, y + 1), font(14)))?;
        y += 24;
    }
    y += 8;
    base_marker(area, (x0 + 15, y + 8), 6)?;
    area.draw(&Text::new("base design", (x0 + 40, y + 1), font(14)))?;
    y += 26;
    if has_best {
        best_marker(area, (x0 + 15, y + 8), 6)?;
        area.draw(&Text::new("best feasible", (x0 + 40, y + 1), font(14)))?;
    }
    Ok(())
}

fn reasons_present<'a>(maps: impl Iterator<Item = &'a MapResult>) -> Vec<Reason> {
    let mut seen = [false; 4];
    for m in maps {
        for c in &m.cells {
            if let Some(code) = c.first_violation() {
                let r = Reason::of(code);
                seen[Reason::ALL.iter().position(|x| *x == r).unwrap_or(0)] = true;
            } else if !c.geaf.is_finite() {
                seen[0] = true;
            }
        }
    }
    Reason::ALL
        .iter()
        .zip(seen)
        .filter(|(_, s)| *s)
        .map(|(r, _)| *r)
        .collect()
}

/// Draw one map as PNG ([`MAP_SIZE`]).
pub fn map_png(path: &Path, map: &MapResult, base: &Problem) -> Result<(), SweepError> {
    render(path, MAP_SIZE, |root| {
        let scale = Scale::of(std::iter::once(map));
        let (left, right) = root.split_horizontally(MAP_SIZE.1 as i32);
        let xr = axis_range(&map.xs);
        let yr = axis_range(&map.ys);
        let n = map.n();
        let feasible = map.feasible_count();
        let mut chart = ChartBuilder::on(&left)
            .caption(
                format!(
                    "log10 GEAF over {} x {} ({n} x {n}, {:.1}% feasible)",
                    map.x.name(),
                    map.y.name(),
                    100.0 * feasible as f64 / map.cells.len() as f64
                ),
                font(20),
            )
            .margin(12)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(xr.clone(), yr.clone())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(axis_label(map.x))
            .y_desc(axis_label(map.y))
            .x_labels(8)
            .y_labels(8)
            .label_style(font(14))
            .axis_desc_style(font(16))
            .draw()?;
        let px = chart.plotting_area().get_pixel_range();
        paint_cells(root, px, map, &scale)?;
        draw_markers(&mut chart, map, &base.design, &xr, &yr, 7)?;
        let (bar_area, legend_area) = right.split_vertically(400);
        colour_bar(&bar_area.margin(50, 0, 0, 60), &scale)?;
        let reasons = reasons_present(std::iter::once(map));
        legend(&legend_area, (20, 20), &reasons, map.best().is_some())?;
        if let Some(b) = map.best() {
            legend_area.draw(&Text::new(
                format!("best: GEAF {:.4e}", b.geaf),
                (20, 250),
                font(13),
            ))?;
            legend_area.draw(&Text::new(
                format!(
                    "at {} = {:.4}, {} = {:.4}",
                    map.x.name(),
                    b.x,
                    map.y.name(),
                    b.y
                ),
                (20, 268),
                font(13),
            ))?;
        }
        Ok(())
    })
}

/// The variables of a set of maps, in file order.
fn map_vars(maps: &[MapResult]) -> Vec<Var> {
    let mut v: Vec<Var> = maps.iter().flat_map(|m| [m.x, m.y]).collect();
    v.sort();
    v.dedup();
    v
}

fn overview_panel(k: usize) -> u32 {
    if k <= 3 {
        300
    } else {
        220
    }
}

/// Pixel size of the overview of maps over `k` variables (a (k-1) x (k-1) corner plot).
pub fn overview_size(k: usize) -> (u32, u32) {
    let p = overview_panel(k);
    let cells = (k.max(2) - 1) as u32;
    (
        cells * p + OVERVIEW_SIDE,
        (cells * p + OVERVIEW_TOP).max(520),
    )
}

/// Pixel size of the overview of these maps.
pub fn overview_size_of(maps: &[MapResult]) -> (u32, u32) {
    overview_size(map_vars(maps).len())
}

/// Draw every map as one corner plot: the map of (vars[i], vars[j]), i < j, in row j - 1 and
/// column i, on one colour scale.
pub fn overview_png(path: &Path, maps: &[MapResult], base: &Problem) -> Result<(), SweepError> {
    let vars = map_vars(maps);
    let size = overview_size(vars.len());
    let p = overview_panel(vars.len()) as i32;
    render(path, size, |root| {
        let scale = Scale::of(maps.iter());
        let n = maps.first().map_or(0, |m| m.n());
        root.draw(&Text::new(
            format!("GEAF maps ({n} x {n} each; other variables at the base design)",),
            (16, 14),
            font(20),
        ))?;
        for m in maps {
            let col = vars.iter().position(|v| *v == m.x).unwrap_or(0) as i32;
            let row = vars.iter().position(|v| *v == m.y).unwrap_or(1) as i32 - 1;
            let x0 = col * p;
            let y0 = OVERVIEW_TOP as i32 + row * p;
            let area = root.clone().shrink((x0, y0), (p as u32, p as u32));
            let xr = axis_range(&m.xs);
            let yr = axis_range(&m.ys);
            let mut chart = ChartBuilder::on(&area)
                .margin(6)
                .x_label_area_size(36)
                .y_label_area_size(50)
                .build_cartesian_2d(xr.clone(), yr.clone())?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(axis_label(m.x))
                .y_desc(axis_label(m.y))
                .x_labels(5)
                .y_labels(5)
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| format!("{v:.0}"))
                .label_style(font(11))
                .axis_desc_style(font(12))
                .draw()?;
            let px = chart.plotting_area().get_pixel_range();
            paint_cells(root, px, m, &scale)?;
            draw_markers(&mut chart, m, &base.design, &xr, &yr, 4)?;
        }
        let side_x = size.0 as i32 - OVERVIEW_SIDE as i32;
        let side = root.clone().shrink(
            (side_x, OVERVIEW_TOP as i32),
            (OVERVIEW_SIDE, size.1 - OVERVIEW_TOP),
        );
        let (bar_area, legend_area) = side.split_vertically(300);
        colour_bar(&bar_area.margin(10, 0, 20, 80), &scale)?;
        let reasons = reasons_present(maps.iter());
        legend(
            &legend_area,
            (16, 10),
            &reasons,
            maps.iter().any(|m| m.best().is_some()),
        )?;
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Optimiser plots

/// Best GEAF (log scale) against evaluations ([`CONVERGENCE_SIZE`]). Points whose GEAF is not
/// a positive finite number are left out.
pub fn convergence_png(path: &Path, points: &[(f64, f64)], title: &str) -> Result<(), SweepError> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(e, g)| e.is_finite() && g.is_finite() && *g > 0.0)
        .collect();
    render(path, CONVERGENCE_SIZE, |root| {
        let xmax = pts.iter().map(|p| p.0).fold(0.0, f64::max).max(1.0);
        let xmin = pts.iter().map(|p| p.0).fold(xmax, f64::min).min(0.0);
        let (mut ylo, mut yhi) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.1), b.max(p.1))
            });
        if !ylo.is_finite() {
            (ylo, yhi) = (1e-8, 1e-4);
        }
        if yhi / ylo < 10.0 {
            let mid = (ylo * yhi).sqrt();
            (ylo, yhi) = (mid / 3.2, mid * 3.2);
        } else {
            (ylo, yhi) = (ylo / 1.5, yhi * 1.5);
        }
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(20))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(xmin..xmax * 1.02, (ylo..yhi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("evaluations")
            .y_desc("best GEAF")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .label_style(font(14))
            .axis_desc_style(font(16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let blue = RGBColor(31, 119, 180);
        chart.draw_series(LineSeries::new(pts.iter().copied(), blue.stroke_width(2)))?;
        if pts.len() <= 200 {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, blue.filled())))?;
        }
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let note = match pts.last() {
            Some(&(e, g)) => format!("best GEAF {g:.4e} after {e:.0} evaluations"),
            None => "no feasible design yet".to_string(),
        };
        root.draw(&Text::new(note, (xr.end - 330, yr.start + 12), font(14)))?;
        Ok(())
    })
}

/// Pixel size of [`designs_png`] for `n` designs.
pub fn designs_size(n: usize) -> (u32, u32) {
    (
        DESIGN_PANEL * n.max(1) as u32,
        DESIGN_PANEL + DESIGN_SIDE + DESIGN_FOOTER,
    )
}

/// What is drawn of one design.
struct Drawing {
    a0: [Vec3; CHAINS],
    a1: [Vec3; CHAINS],
    /// Sliders and platform joints at the region-centre pose, when it is reachable.
    pose: Option<([Vec3; CHAINS], [Vec3; CHAINS], Vec3)>,
}

fn drawing(d: &Design) -> Drawing {
    let g = Geometry::from_design(d);
    let a0 = g.a0;
    let a1: [Vec3; CHAINS] = std::array::from_fn(|i| g.rail_end(i));
    let pose = Region::new(&g, &RegionSpec::default()).and_then(|r| {
        let p = Pose::new(r.centre.x, r.centre.y, r.centre.z, 0.0, 0.0, 0.0);
        inverse(&g, &p).ok().map(|s| {
            let sliders: [Vec3; CHAINS] = std::array::from_fn(|i| g.a0[i] + s.lambda[i] * g.a[i]);
            (sliders, s.b, r.centre)
        })
    });
    Drawing { a0, a1, pose }
}

/// Draw HexaSlide designs like the paper's Fig. 5: per design a column with the top view (x-y)
/// above the side view (x-z): base circle, the six rails from A_i,0 to A_i,1, the sliders and
/// links at the region-centre pose, and the platform hexagon. Size: [`designs_size`].
pub fn designs_png(path: &Path, designs: &[(&str, Design)]) -> Result<(), SweepError> {
    let size = designs_size(designs.len());
    render(path, size, |root| {
        let rail = RGBColor(150, 150, 150);
        let link = RGBColor(31, 119, 180);
        let plat = RGBColor(230, 120, 20);
        // one scale for every design, as in the paper's figure
        let drawings: Vec<Drawing> = designs.iter().map(|(_, d)| drawing(d)).collect();
        let mut reach: f64 = 1.0;
        let mut zmax: f64 = 0.0;
        for (dr, (_, d)) in drawings.iter().zip(designs) {
            let mut pts: Vec<Vec3> = dr.a0.iter().chain(&dr.a1).copied().collect();
            if let Some((s, b, _)) = &dr.pose {
                pts.extend(s.iter().chain(b));
            }
            reach = pts
                .iter()
                .map(|p| p.x.abs().max(p.y.abs()))
                .fold(reach.max(d.r_a), f64::max);
            zmax = pts.iter().map(|p| p.z).fold(zmax, f64::max);
        }
        let reach = reach * 1.12;
        // about equal scales on both axes of the side view
        let zlo = -0.1 * reach;
        let aspect = (DESIGN_SIDE as f64 - 80.0) / (DESIGN_PANEL as f64 - 80.0);
        let zhi = (zlo + 2.0 * reach * aspect).max(zmax * 1.1);
        for (k, ((label, d), dr)) in designs.iter().zip(drawings).enumerate() {
            let x0 = k as i32 * DESIGN_PANEL as i32;
            let col = root.clone().shrink((x0, 0), (DESIGN_PANEL, size.1));
            let (top, rest) = col.split_vertically(DESIGN_PANEL);
            let (side, footer) = rest.split_vertically(DESIGN_SIDE);

            // top view
            let mut c = ChartBuilder::on(&top)
                .caption(format!("{label}: top view"), font(18))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(-reach..reach, -reach..reach)?;
            c.configure_mesh()
                .x_desc("x [mm]")
                .y_desc("y [mm]")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_labels(5)
                .y_labels(5)
                .label_style(font(12))
                .axis_desc_style(font(13))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            let circle: Vec<(f64, f64)> = (0..=120)
                .map(|t| {
                    let a = t as f64 / 120.0 * std::f64::consts::TAU;
                    (d.r_a * a.cos(), d.r_a * a.sin())
                })
                .collect();
            c.draw_series(std::iter::once(PathElement::new(
                circle,
                RGBColor(170, 170, 170).stroke_width(1),
            )))?;
            if let Some((_, b, _)) = &dr.pose {
                let hex: Vec<(f64, f64)> = b.iter().map(|p| (p.x, p.y)).collect();
                c.draw_series(std::iter::once(Polygon::new(
                    hex.clone(),
                    plat.mix(0.25).filled(),
                )))?;
                let mut outline = hex;
                outline.push(outline[0]);
                c.draw_series(std::iter::once(PathElement::new(
                    outline,
                    plat.stroke_width(2),
                )))?;
            }
            for i in 0..CHAINS {
                c.draw_series(std::iter::once(PathElement::new(
                    vec![(dr.a0[i].x, dr.a0[i].y), (dr.a1[i].x, dr.a1[i].y)],
                    rail.stroke_width(6),
                )))?;
                c.draw_series(std::iter::once(Rectangle::new(
                    [
                        (dr.a0[i].x - reach * 0.012, dr.a0[i].y - reach * 0.012),
                        (dr.a0[i].x + reach * 0.012, dr.a0[i].y + reach * 0.012),
                    ],
                    RGBColor(60, 60, 60).filled(),
                )))?;
            }
            if let Some((s, b, _)) = &dr.pose {
                for i in 0..CHAINS {
                    c.draw_series(std::iter::once(PathElement::new(
                        vec![(s[i].x, s[i].y), (b[i].x, b[i].y)],
                        link.stroke_width(2),
                    )))?;
                    c.draw_series(std::iter::once(Circle::new(
                        (s[i].x, s[i].y),
                        5,
                        link.filled(),
                    )))?;
                    c.draw_series(std::iter::once(Circle::new(
                        (b[i].x, b[i].y),
                        4,
                        plat.filled(),
                    )))?;
                }
            }

            // side view
            let mut c = ChartBuilder::on(&side)
                .caption(format!("{label}: side view"), font(18))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(-reach..reach, zlo..zhi)?;
            c.configure_mesh()
                .x_desc("x [mm]")
                .y_desc("z [mm]")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_labels(5)
                .y_labels(5)
                .label_style(font(12))
                .axis_desc_style(font(13))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            c.draw_series(std::iter::once(PathElement::new(
                vec![(-d.r_a, 0.0), (d.r_a, 0.0)],
                RGBColor(120, 120, 120).stroke_width(3),
            )))?;
            for i in 0..CHAINS {
                c.draw_series(std::iter::once(PathElement::new(
                    vec![(dr.a0[i].x, dr.a0[i].z), (dr.a1[i].x, dr.a1[i].z)],
                    rail.stroke_width(6),
                )))?;
            }
            match &dr.pose {
                Some((s, b, centre)) => {
                    for i in 0..CHAINS {
                        c.draw_series(std::iter::once(PathElement::new(
                            vec![(s[i].x, s[i].z), (b[i].x, b[i].z)],
                            link.stroke_width(2),
                        )))?;
                        c.draw_series(std::iter::once(Circle::new(
                            (s[i].x, s[i].z),
                            5,
                            link.filled(),
                        )))?;
                    }
                    let xs = b.iter().map(|p| p.x);
                    let lo = xs.clone().fold(f64::INFINITY, f64::min);
                    let hi = xs.fold(f64::NEG_INFINITY, f64::max);
                    c.draw_series(std::iter::once(PathElement::new(
                        vec![(lo, centre.z), (hi, centre.z)],
                        plat.stroke_width(5),
                    )))?;
                }
                None => {
                    c.plotting_area().draw(&Text::new(
                        "no central region: links cannot reach",
                        (-reach * 0.9, zhi * 0.8),
                        font(14),
                    ))?;
                }
            }

            let text = format!(
                "h {:.1} mm, beta {:.2}, psi {:.2} deg, l {:.1}, r_b {:.1} mm, alpha {:.2} deg",
                d.get(Var::H),
                d.get(Var::Beta),
                d.get(Var::Psi),
                d.get(Var::L),
                d.get(Var::RB),
                d.get(Var::Alpha)
            );
            footer.draw(&Text::new(text, (10, 10), font(12)))?;
        }
        Ok(())
    })
}

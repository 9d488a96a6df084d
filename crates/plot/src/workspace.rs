//! Pictures of the constant-orientation workspace ([`hsm_jobs::workspace`]), PNG through
//! plotters with the bundled font of [`crate`]:
//!
//! * [`workspace_png`]: one design, sections x-y (at the region-centre height) and x-z (through
//!   the axis), coloured by status with a legend, then by log10 EAF inside the workspace with a
//!   colour bar, then (with an error limit) by the largest 3 sigma position error; the central
//!   region's box drawn in every panel;
//! * [`workspace_comparison_png`]: several designs side by side on one scale, coloured by
//!   status (the paper's Fig. 6);
//! * [`section_csv`]: a section as CSV (x, y, z, status, interfering, eaf, error_um).

use super::colour::viridis;
use super::style::{encode_png, font, register_font};
use hsm_jobs::workspace::grid::PointState;
use hsm_jobs::workspace::{Plane, Section, WorkspaceResult};
use hsm_model::accuracy::PoseStatus;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use thiserror::Error;

/// Pixel size of one section panel.
pub const PANEL: u32 = 470;
/// Width of the legend or colour-bar column beside a row of panels.
const SIDE: u32 = 250;
/// Height of the title strip.
const TOP: u32 = 64;

/// Why a picture could not be written.
#[derive(Debug, Error)]
pub enum WorkspacePlotError {
    #[error("cannot draw {path}: {message}")]
    Draw { path: String, message: String },
    #[error("cannot write {path}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<super::style::Backend<'_>, Shift>) -> DrawResult,
) -> Result<(), WorkspacePlotError> {
    register_font();
    let fail = |m: String| WorkspacePlotError::Draw {
        path: path.display().to_string(),
        message: m,
    };
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = super::text::GlyphText::new(BitMapBackend::with_buffer(&mut buf, size))
            .into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        draw(&root).map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    let png = encode_png(&buf, size).map_err(|e| fail(e.to_string()))?;
    hsm_model::io::write_atomic(path, &png).map_err(|source| WorkspacePlotError::Io {
        path: path.display().to_string(),
        source,
    })
}

// ---------------------------------------------------------------------------------------------
// Colours

/// The status classes drawn, in legend order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    Inside,
    Interfering,
    OutOfStroke,
    Singular,
    Unreachable,
}

impl Class {
    const ALL: [Class; 5] = [
        Class::Inside,
        Class::Interfering,
        Class::OutOfStroke,
        Class::Singular,
        Class::Unreachable,
    ];

    fn of(s: &PointState) -> Class {
        match s.status {
            PoseStatus::Ok if s.interfering => Class::Interfering,
            PoseStatus::Ok => Class::Inside,
            PoseStatus::OutOfStroke => Class::OutOfStroke,
            PoseStatus::Singular => Class::Singular,
            PoseStatus::Unreachable => Class::Unreachable,
        }
    }

    fn colour(self) -> RGBColor {
        match self {
            Class::Inside => RGBColor(44, 160, 44),
            Class::Interfering => RGBColor(148, 103, 189),
            Class::OutOfStroke => RGBColor(253, 200, 140),
            Class::Singular => RGBColor(214, 39, 40),
            Class::Unreachable => RGBColor(228, 228, 228),
        }
    }

    fn label(self) -> &'static str {
        match self {
            Class::Inside => "workspace (ok)",
            Class::Interfering => "links interfere",
            Class::OutOfStroke => "out of stroke",
            Class::Singular => "singular",
            Class::Unreachable => "unreachable",
        }
    }
}

/// Colour outside the workspace in the value maps.
const OUTSIDE: RGBColor = RGBColor(235, 235, 235);
/// Colour of inside points above the error limit in the accuracy map.
const OVER_LIMIT: RGBColor = RGBColor(250, 170, 170);

/// A linear colour scale [lo, hi].
#[derive(Debug, Clone, Copy)]
struct Scale {
    lo: f64,
    hi: f64,
}

impl Scale {
    /// From the least value to the 98th percentile (a few extreme values do not flatten it).
    fn of(mut v: Vec<f64>) -> Scale {
        v.retain(|x| x.is_finite());
        if v.is_empty() {
            return Scale { lo: 0.0, hi: 1.0 };
        }
        v.sort_by(f64::total_cmp);
        let lo = v[0];
        let hi = v[((v.len() - 1) as f64 * 0.98).round() as usize];
        if hi - lo < 1e-9 {
            Scale {
                lo: lo - 0.5,
                hi: hi + 0.5,
            }
        } else {
            Scale { lo, hi }
        }
    }

    fn colour(&self, x: f64) -> RGBColor {
        viridis((x - self.lo) / (self.hi - self.lo))
    }
}

fn log_eaf(s: &PointState) -> Option<f64> {
    (s.status == PoseStatus::Ok && s.eaf.is_finite() && s.eaf > 0.0).then(|| s.eaf.log10())
}

// ---------------------------------------------------------------------------------------------
// Panels

/// What a panel is drawn in: axis ranges shared by the panels of one picture.
#[derive(Debug, Clone, Copy)]
struct Frame {
    u: [f64; 2],
    v: [f64; 2],
}

fn v_name(s: &Section) -> &'static str {
    match s.plane {
        Plane::Xy { .. } => "y [mm]",
        Plane::Xz { .. } => "z [mm]",
    }
}

fn plane_title(s: &Section) -> String {
    match s.plane {
        Plane::Xy { z } => format!("x-y section at z = {z:.1} mm"),
        Plane::Xz { y } => format!("x-z section at y = {y:.0} mm"),
    }
}

/// The central region's box in the section's (u, v) coordinates, when the plane cuts it.
fn region_rect(r: &WorkspaceResult, s: &Section) -> Option<[(f64, f64); 2]> {
    let c = r.region_centre?;
    let h = r.region_half;
    match s.plane {
        Plane::Xy { z } => ((z - c[2]).abs() <= h[2] + 1e-9)
            .then_some([(c[0] - h[0], c[1] - h[1]), (c[0] + h[0], c[1] + h[1])]),
        Plane::Xz { y } => ((y - c[1]).abs() <= h[1] + 1e-9)
            .then_some([(c[0] - h[0], c[2] - h[2]), (c[0] + h[0], c[2] + h[2])]),
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    r: &WorkspaceResult,
    s: &Section,
    frame: Frame,
    colour: &dyn Fn(&PointState) -> RGBColor,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let mut c = ChartBuilder::on(area)
        .caption(title, font(16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(frame.u[0]..frame.u[1], frame.v[0]..frame.v[1])?;
    c.configure_mesh()
        .x_desc("x [mm]")
        .y_desc(v_name(s))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .x_labels(6)
        .y_labels(6)
        .label_style(font(12))
        .axis_desc_style(font(14))
        .disable_mesh()
        .draw()?;
    let du = (s.u_range[1] - s.u_range[0]) / s.cells as f64;
    let dv = (s.v_range[1] - s.v_range[0]) / s.cells as f64;
    c.draw_series((0..s.cells * s.cells).map(|k| {
        let (iu, iv) = (k % s.cells, k / s.cells);
        let u0 = s.u_range[0] + iu as f64 * du;
        let v0 = s.v_range[0] + iv as f64 * dv;
        Rectangle::new(
            [(u0, v0), (u0 + du, v0 + dv)],
            colour(&s.states[k]).filled(),
        )
    }))?;
    if let Some(rect) = region_rect(r, s) {
        c.draw_series(std::iter::once(Rectangle::new(rect, BLACK.stroke_width(2))))?;
    }
    // the axis of the z range
    if matches!(s.plane, Plane::Xz { .. }) {
        if let Some([z0, z1]) = r.z_range {
            c.draw_series(std::iter::once(PathElement::new(
                vec![(0.0, z0), (0.0, z1)],
                BLACK.mix(0.6).stroke_width(1),
            )))?;
        }
    }
    Ok(())
}

fn status_legend<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, region: bool) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (x0, mut y) = (12, 40);
    area.draw(&Text::new("status of the point", (x0, y), font(15)))?;
    y += 26;
    for c in Class::ALL {
        area.draw(&Rectangle::new(
            [(x0, y), (x0 + 28, y + 16)],
            c.colour().filled(),
        ))?;
        area.draw(&Rectangle::new(
            [(x0, y), (x0 + 28, y + 16)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(c.label(), (x0 + 38, y + 1), font(14)))?;
        y += 24;
    }
    if region {
        y += 8;
        area.draw(&Rectangle::new(
            [(x0, y), (x0 + 28, y + 16)],
            BLACK.stroke_width(2),
        ))?;
        area.draw(&Text::new("central region", (x0 + 38, y + 1), font(14)))?;
    }
    Ok(())
}

fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: Scale,
    desc: &str,
    extra: &[(RGBColor, &str)],
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let bottom = 30 + 24 * extra.len() as u32;
    let mut bar = ChartBuilder::on(area)
        .margin_top(40)
        .margin_bottom(bottom)
        .margin_left(12)
        .margin_right(110)
        .set_label_area_size(LabelAreaPosition::Right, 60)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)?;
    let step = (scale.hi - scale.lo) / 6.0;
    let decimals = (-step.log10()).ceil().clamp(0.0, 4.0) as usize;
    super::legend::draw_bar(&mut bar, scale.lo, scale.hi, decimals, desc, 14)
        .map_err(|e| -> Box<dyn std::error::Error> { e })?;
    let (_, h) = area.dim_in_pixel();
    let mut y = h as i32 - bottom as i32 + 12;
    for (c, label) in extra {
        area.draw(&Rectangle::new([(12, y), (40, y + 16)], c.filled()))?;
        area.draw(&Rectangle::new(
            [(12, y), (40, y + 16)],
            BLACK.stroke_width(1),
        ))?;
        area.draw(&Text::new(*label, (48, y + 1), font(13)))?;
        y += 24;
    }
    Ok(())
}

/// A row split into two panels and the side column.
type Row<DB> = (
    DrawingArea<DB, Shift>,
    DrawingArea<DB, Shift>,
    DrawingArea<DB, Shift>,
);

fn cols<DB: DrawingBackend>(a: &DrawingArea<DB, Shift>) -> Row<DB> {
    let (p, side) = a.split_horizontally(2 * PANEL);
    let (l, rt) = p.split_horizontally(PANEL);
    (l, rt, side)
}

fn frame_of(s: &Section) -> Frame {
    Frame {
        u: s.u_range,
        v: s.v_range,
    }
}

fn volume_text(v: f64) -> String {
    format!("{:.4} m^3", v * 1e-9)
}

fn summary(label: &str, r: &WorkspaceResult) -> String {
    let z = r.z_range.map_or("axis outside".to_string(), |[a, b]| {
        format!("z on axis {a:.1} .. {b:.1} mm")
    });
    let [t, p, f] = r.orientation_deg;
    let err = r.discretisation_estimate_mm3.map_or(String::new(), |e| {
        format!(
            " (grid N/2 differs by {:.2}%)",
            100.0 * e / r.volume_mm3.max(1e-300)
        )
    });
    format!(
        "{label}: volume {}{err}, {z}; orientation ({t}, {p}, {f}) deg, grid {}^3",
        volume_text(r.volume_mm3),
        r.grid
    )
}

/// Pixel size of [`workspace_png`]: two panels and a side column per row; two rows, three with
/// an error limit.
pub fn workspace_size(r: &WorkspaceResult) -> (u32, u32) {
    let rows = if r.accuracy.is_some() { 3 } else { 2 };
    (2 * PANEL + SIDE, TOP + rows * PANEL)
}

/// One design's sections: by status, by log10 EAF inside, and (with an error limit) by the
/// largest 3 sigma position error. Size: [`workspace_size`].
pub fn workspace_png(
    path: &Path,
    label: &str,
    r: &WorkspaceResult,
) -> Result<(), WorkspacePlotError> {
    let size = workspace_size(r);
    render(path, size, |root| {
        let (top, body) = root.split_vertically(TOP);
        top.draw(&Text::new(
            format!("Constant-orientation workspace: {label}"),
            (14, 8),
            font(20),
        ))?;
        top.draw(&Text::new(summary(label, r), (14, 36), font(14)))?;
        let rows = body.split_evenly((((size.1 - TOP) / PANEL) as usize, 1));
        let [xy, xz] = &r.sections;

        // status
        let (a, b, side) = cols(&rows[0]);
        let by_status = |s: &PointState| Class::of(s).colour();
        panel(
            &a,
            &format!("status, {}", plane_title(xy)),
            r,
            xy,
            frame_of(xy),
            &by_status,
        )?;
        panel(
            &b,
            &format!("status, {}", plane_title(xz)),
            r,
            xz,
            frame_of(xz),
            &by_status,
        )?;
        status_legend(&side, r.region_centre.is_some())?;

        // log10 EAF
        let values: Vec<f64> = xy
            .states
            .iter()
            .chain(&xz.states)
            .filter_map(log_eaf)
            .collect();
        let scale = Scale::of(values);
        let by_eaf = |s: &PointState| log_eaf(s).map_or(OUTSIDE, |v| scale.colour(v));
        let (a, b, side) = cols(&rows[1]);
        panel(
            &a,
            &format!("log10 EAF, {}", plane_title(xy)),
            r,
            xy,
            frame_of(xy),
            &by_eaf,
        )?;
        panel(
            &b,
            &format!("log10 EAF, {}", plane_title(xz)),
            r,
            xz,
            frame_of(xz),
            &by_eaf,
        )?;
        colour_bar(&side, scale, "log10 EAF", &[(OUTSIDE, "outside")])?;

        // largest 3 sigma position error
        if let Some(acc) = &r.accuracy {
            let lim = acc.max_error_um;
            let err = |s: &PointState| s.error_um.filter(|_| s.status == PoseStatus::Ok);
            let values: Vec<f64> = xy
                .states
                .iter()
                .chain(&xz.states)
                .filter_map(err)
                .filter(|&e| e <= lim)
                .collect();
            let scale = Scale::of(values);
            let by_err = |s: &PointState| match err(s) {
                Some(e) if e <= lim => scale.colour(e),
                Some(_) => OVER_LIMIT,
                None => OUTSIDE,
            };
            let (a, b, side) = cols(&rows[2]);
            let t = |s: &Section| format!("3 sigma <= {lim} um, {}", plane_title(s));
            panel(&a, &t(xy), r, xy, frame_of(xy), &by_err)?;
            panel(&b, &t(xz), r, xz, frame_of(xz), &by_err)?;
            let over = format!("above {lim} um");
            colour_bar(
                &side,
                scale,
                "max(3 sigma x, y, z) [um]",
                &[(OVER_LIMIT, over.as_str()), (OUTSIDE, "outside")],
            )?;
        }
        Ok(())
    })
}

/// Pixel size of [`workspace_comparison_png`] for `n` designs.
pub fn comparison_size(n: usize) -> (u32, u32) {
    (n.max(1) as u32 * PANEL + SIDE, TOP + 2 * PANEL)
}

/// Designs side by side, each a column with its x-y and x-z sections coloured by status, every
/// panel of a row on the same axes (the union of the sections' ranges), like the paper's Fig. 6.
/// Size: [`comparison_size`].
pub fn workspace_comparison_png(
    path: &Path,
    designs: &[(&str, &WorkspaceResult)],
) -> Result<(), WorkspacePlotError> {
    let size = comparison_size(designs.len());
    let union = |k: usize| {
        designs.iter().fold(
            Frame {
                u: [f64::INFINITY, f64::NEG_INFINITY],
                v: [f64::INFINITY, f64::NEG_INFINITY],
            },
            |f, (_, r)| {
                let s = &r.sections[k];
                Frame {
                    u: [f.u[0].min(s.u_range[0]), f.u[1].max(s.u_range[1])],
                    v: [f.v[0].min(s.v_range[0]), f.v[1].max(s.v_range[1])],
                }
            },
        )
    };
    let frames = [union(0), union(1)];
    render(path, size, |root| {
        let (top, body) = root.split_vertically(TOP);
        top.draw(&Text::new(
            "Constant-orientation workspaces on one scale",
            (14, 8),
            font(20),
        ))?;
        let line = designs
            .iter()
            .map(|(l, r)| {
                let z = r
                    .z_range
                    .map_or("-".into(), |[a, b]| format!("{a:.0}..{b:.0} mm"));
                format!("{l}: {}, z {z}", volume_text(r.volume_mm3))
            })
            .collect::<Vec<_>>()
            .join(";   ");
        top.draw(&Text::new(line, (14, 36), font(14)))?;
        let (panels, side) = body.split_horizontally(designs.len().max(1) as u32 * PANEL);
        let by_status = |s: &PointState| Class::of(s).colour();
        for (k, (label, r)) in designs.iter().enumerate() {
            let col = panels
                .clone()
                .shrink((k as u32 * PANEL, 0), (PANEL, 2 * PANEL));
            let (a, b) = col.split_vertically(PANEL);
            for (area, s, f) in [
                (a, &r.sections[0], frames[0]),
                (b, &r.sections[1], frames[1]),
            ] {
                panel(
                    &area,
                    &format!("{label}: {}", plane_title(s)),
                    r,
                    s,
                    f,
                    &by_status,
                )?;
            }
        }
        status_legend(
            &side,
            designs.iter().any(|(_, r)| r.region_centre.is_some()),
        )?;
        Ok(())
    })
}

/// A section as CSV text: header `x,y,z,status,interfering,eaf,error_um` (eaf and error_um empty
/// where not defined).
pub fn section_csv(s: &Section) -> String {
    let mut out = String::from("x,y,z,status,interfering,eaf,error_um\n");
    for iv in 0..s.cells {
        for iu in 0..s.cells {
            let p = s.point(iu, iv);
            let st = &s.states[iv * s.cells + iu];
            let eaf = if st.eaf.is_finite() {
                format!("{:e}", st.eaf)
            } else {
                String::new()
            };
            let err = st.error_um.map_or(String::new(), |e| format!("{e:.6}"));
            out.push_str(&format!(
                "{:.4},{:.4},{:.4},{},{},{eaf},{err}\n",
                p.x,
                p.y,
                p.z,
                st.status.name(),
                st.interfering
            ));
        }
    }
    out
}

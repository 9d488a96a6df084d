//! HexaSlide designs drawn like the paper's Fig. 5: top and side views at the region-centre
//! pose, with a legend, the design's variables with units and its GEAF.

use super::style::{font, render, PlotError};
use hsm_model::accuracy::{geaf, EafMethod};
use hsm_model::design::{Design, RegionSpec, Var};
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::{inverse, Pose};
use hsm_model::math::{Vec3, CHAINS};
use hsm_model::region::Region;
use plotters::prelude::*;
use std::path::Path;

/// Width of one design's column in [`designs_png`] (each view is a square of this size).
pub const DESIGN_PANEL: u32 = 460;
/// Height of the side view of a design in [`designs_png`].
pub const DESIGN_SIDE: u32 = 330;
/// Height of the text lines under each design's views.
const DESIGN_FOOTER: u32 = 62;
/// Height of the legend strip under every column.
const DESIGN_LEGEND: u32 = 56;
/// The side view looks horizontally along this azimuth (degrees from x) plus 90: its
/// horizontal axis u = x cos(a) + y sin(a) lies off every mirror line of the three-fold
/// symmetric design, so no chain hides another (the x-z view hid three of the six).
pub const SIDE_VIEW_AZIMUTH: f64 = 20.0;

/// Pixel size of [`designs_png`] for `n` designs.
pub fn designs_size(n: usize) -> (u32, u32) {
    (
        DESIGN_PANEL * n.max(1) as u32,
        DESIGN_PANEL + DESIGN_SIDE + DESIGN_FOOTER + DESIGN_LEGEND,
    )
}

/// Colours of the rails, the links and sliders, and the platform.
const RAIL: RGBColor = RGBColor(150, 150, 150);
const LINK: RGBColor = RGBColor(31, 119, 180);
const PLATFORM: RGBColor = RGBColor(230, 120, 20);

/// The horizontal coordinate of the side view.
fn side_u(p: &Vec3) -> f64 {
    let a = SIDE_VIEW_AZIMUTH.to_radians();
    p.x * a.cos() + p.y * a.sin()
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
/// above a side view (horizontal axis u at [`SIDE_VIEW_AZIMUTH`] to x, so all six chains show):
/// the r_a circle, the six rails from A_i,0 (square) to A_i,1, the sliders and links at the
/// region-centre pose, and the platform hexagon; under them the variables with units and the
/// GEAF over the default region, and one legend for all columns. Size: [`designs_size`].
pub fn designs_png(path: &Path, designs: &[(&str, Design)]) -> Result<(), PlotError> {
    let size = designs_size(designs.len());
    render(path, size, |root| {
        let (rail, link, plat) = (RAIL, LINK, PLATFORM);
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
                .map(|p| p.x.hypot(p.y))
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
            let col = root
                .clone()
                .shrink((x0, 0), (DESIGN_PANEL, size.1 - DESIGN_LEGEND));
            let (top, rest) = col.split_vertically(DESIGN_PANEL);
            let (side, footer) = rest.split_vertically(DESIGN_SIDE);

            top_view(&top, &format!("{label}: top view"), d, &dr, reach, 18)?;

            // side view
            let mut c = ChartBuilder::on(&side)
                .caption(
                    format!("{label}: side view (u at {SIDE_VIEW_AZIMUTH:.0} deg to x)"),
                    font(16),
                )
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(56)
                .build_cartesian_2d(-reach..reach, zlo..zhi)?;
            c.configure_mesh()
                .x_desc("u [mm]")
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
                    vec![
                        (side_u(&dr.a0[i]), dr.a0[i].z),
                        (side_u(&dr.a1[i]), dr.a1[i].z),
                    ],
                    rail.stroke_width(6),
                )))?;
                let (u, z) = (side_u(&dr.a0[i]), dr.a0[i].z);
                c.draw_series(std::iter::once(Rectangle::new(
                    [
                        (u - reach * 0.012, z - reach * 0.012),
                        (u + reach * 0.012, z + reach * 0.012),
                    ],
                    RGBColor(60, 60, 60).filled(),
                )))?;
            }
            match &dr.pose {
                Some((s, b, centre)) => {
                    for i in 0..CHAINS {
                        c.draw_series(std::iter::once(PathElement::new(
                            vec![(side_u(&s[i]), s[i].z), (side_u(&b[i]), b[i].z)],
                            link.stroke_width(2),
                        )))?;
                        c.draw_series(std::iter::once(Circle::new(
                            (side_u(&s[i]), s[i].z),
                            5,
                            link.filled(),
                        )))?;
                    }
                    let us = b.iter().map(side_u);
                    let lo = us.clone().fold(f64::INFINITY, f64::min);
                    let hi = us.fold(f64::NEG_INFINITY, f64::max);
                    c.draw_series(std::iter::once(PathElement::new(
                        vec![(lo, centre.z), (hi, centre.z)],
                        plat.stroke_width(5),
                    )))?;
                    c.draw_series(
                        b.iter()
                            .map(|p| Circle::new((side_u(p), p.z), 4, plat.filled())),
                    )?;
                }
                None => {
                    c.plotting_area().draw(&Text::new(
                        "no central region: links cannot reach",
                        (-reach * 0.9, zhi * 0.8),
                        font(14),
                    ))?;
                }
            }

            let g = Geometry::from_design(d);
            let geaf_text = match Region::new(&g, &RegionSpec::default()) {
                Some(r) => {
                    let v = geaf(&g, &r, EafMethod::Determinant);
                    if v.geaf.is_finite() {
                        format!(
                            "GEAF {:.4e} (mean EAF over {} region poses)",
                            v.geaf, v.poses
                        )
                    } else {
                        "GEAF undefined (a region pose is unreachable or singular)".to_string()
                    }
                }
                None => "GEAF undefined (no central region)".to_string(),
            };
            let lines = [
                geaf_text,
                format!(
                    "h {:.1} mm, beta {:.2} deg, psi {:.2} deg, l {:.1} mm,",
                    d.get(Var::H),
                    d.get(Var::Beta),
                    d.get(Var::Psi),
                    d.get(Var::L),
                ),
                format!(
                    "r_b {:.1} mm, alpha {:.2} deg (r_a {:.0} mm, stroke {:.0} mm)",
                    d.get(Var::RB),
                    d.get(Var::Alpha),
                    d.r_a,
                    d.lambda_max
                ),
            ];
            for (k, line) in lines.iter().enumerate() {
                footer.draw(&Text::new(line.as_str(), (12, 4 + 19 * k as i32), font(13)))?;
            }
        }
        let strip = root
            .clone()
            .shrink((0, size.1 - DESIGN_LEGEND), (size.0, DESIGN_LEGEND));
        design_legend(&strip, rail, link, plat)?;
        Ok(())
    })
}

/// The top view (x-y) of one design on `area`, on the square [-reach, reach]^2 (mm): the r_a
/// circle, the rails from A_i,0 (square) to A_i,1, the sliders and links at the region-centre
/// pose and the platform hexagon.
fn top_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    d: &Design,
    dr: &Drawing,
    reach: f64,
    caption_px: u32,
) -> super::style::DrawResult
where
    DB::ErrorType: 'static,
{
    let rail = RAIL;
    let link = LINK;
    let plat = PLATFORM;
    let mut c = ChartBuilder::on(area)
        .caption(caption, font(caption_px))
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

    Ok(())
}

/// A small top view of `d` on `area` (for the front's figure): the same drawing on the square
/// that holds its rails, links and platform.
pub(super) fn small_top_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    d: &Design,
) -> super::style::DrawResult
where
    DB::ErrorType: 'static,
{
    let dr = drawing(d);
    let mut pts: Vec<Vec3> = dr.a0.iter().chain(&dr.a1).copied().collect();
    if let Some((s, b, _)) = &dr.pose {
        pts.extend(s.iter().chain(b));
    }
    let reach = 1.12 * pts.iter().map(|p| p.x.hypot(p.y)).fold(d.r_a, f64::max);
    top_view(area, caption, d, &dr, reach, 14)
}

/// The legend strip: what each mark of the views is.
fn design_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    rail: RGBColor,
    link: RGBColor,
    plat: RGBColor,
) -> super::style::DrawResult
where
    DB::ErrorType: 'static,
{
    let dark = RGBColor(60, 60, 60);
    let circle = RGBColor(170, 170, 170);
    let (w, _) = area.dim_in_pixel();
    let items: [(&str, u8); 7] = [
        ("r_a circle (rail starts)", 0),
        ("rail A_i,0 .. A_i,1", 1),
        ("rail start A_i,0", 2),
        ("slider", 3),
        ("link", 4),
        ("platform, joints B_i", 5),
        ("(region-centre pose)", 6),
    ];
    let per_row = 4usize;
    let step = (w as i32 - 20) / per_row as i32;
    for (k, (text, kind)) in items.iter().enumerate() {
        let x = 12 + step * (k % per_row) as i32;
        let y = 12 + 24 * (k / per_row) as i32;
        match *kind {
            0 => area.draw(&PathElement::new(
                vec![(x, y), (x + 26, y)],
                circle.stroke_width(1),
            ))?,
            1 => area.draw(&PathElement::new(
                vec![(x, y), (x + 26, y)],
                rail.stroke_width(6),
            ))?,
            2 => area.draw(&Rectangle::new(
                [(x + 9, y - 4), (x + 17, y + 4)],
                dark.filled(),
            ))?,
            3 => area.draw(&Circle::new((x + 13, y), 5, link.filled()))?,
            4 => area.draw(&PathElement::new(
                vec![(x, y), (x + 26, y)],
                link.stroke_width(2),
            ))?,
            5 => {
                area.draw(&Rectangle::new(
                    [(x, y - 5), (x + 26, y + 5)],
                    plat.mix(0.25).filled(),
                ))?;
                area.draw(&Circle::new((x + 13, y), 4, plat.filled()))?;
            }
            _ => {}
        }
        let tx = if *kind == 6 { x } else { x + 34 };
        area.draw(&Text::new(*text, (tx, y - 7), font(13)))?;
    }
    Ok(())
}

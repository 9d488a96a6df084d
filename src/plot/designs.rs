//! HexaSlide designs drawn like the paper's Fig. 5: top and side views at the region-centre
//! pose.

use super::style::{font, render, PlotError};
use crate::design::{Design, RegionSpec, Var};
use crate::geometry::Geometry;
use crate::kinematics::{inverse, Pose};
use crate::math::{Vec3, CHAINS};
use crate::region::Region;
use plotters::prelude::*;
use std::path::Path;

/// Width of one design's column in [`designs_png`] (each view is a square of this size).
pub const DESIGN_PANEL: u32 = 460;
/// Height of the side view of a design in [`designs_png`].
pub const DESIGN_SIDE: u32 = 330;
/// Height of the text line under each design's views.
const DESIGN_FOOTER: u32 = 40;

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
pub fn designs_png(path: &Path, designs: &[(&str, Design)]) -> Result<(), PlotError> {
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

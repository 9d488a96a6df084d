//! PNG plots of a calibration study (`hsm-gpu calibrate --figures DIR`):
//!
//! * [`accuracy_png`]: predicted 3 sigma of x, y and z after calibration against the number of
//!   measured poses N, planned against the median of random sets, the uncalibrated values as
//!   horizontal lines (log scale: a few random poses do worse than no calibration);
//! * [`poses_png`]: the candidates and the chosen poses in the workspace, top (x-y) and side
//!   (x-z) views, with the rails for scale.

use super::style::{font, render, PlotError};
use hsm_model::calibration::study::CurvePoint;
use hsm_model::geometry::Geometry;
use hsm_model::kinematics::Pose;
use hsm_model::math::{Real, Vec3, CHAINS};
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of the accuracy-against-N figure.
pub const ACCURACY_SIZE: (u32, u32) = (1000, 620);
/// Pixel size of the poses figure (two panels).
pub const POSES_SIZE: (u32, u32) = (1400, 700);

const COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];
const AXES: [&str; 3] = ["x", "y", "z"];

/// 3 sigma (um) after calibration against N: planned (solid, dots), random median (dashed,
/// crosses), uncalibrated (thin horizontal lines), for x, y and z.
pub fn accuracy_png(
    path: &Path,
    curve: &[CurvePoint],
    before: &[Real; 6],
    criterion: &str,
) -> Result<(), PlotError> {
    render(path, ACCURACY_SIZE, |root| {
        let values = curve
            .iter()
            .flat_map(|c| c.planned[..3].iter().chain(&c.random_median[..3]))
            .chain(&before[..3])
            .copied()
            .filter(|v| v.is_finite() && *v > 0.0);
        let (lo, hi) = values.fold((Real::INFINITY, 0.0 as Real), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (lo, hi) = if lo.is_finite() {
            (lo / 1.3, hi * 1.3)
        } else {
            (1.0, 100.0)
        };
        let nmax = curve.iter().map(|c| c.poses).max().unwrap_or(1) as Real;
        let nmin = curve.iter().map(|c| c.poses).min().unwrap_or(1) as Real;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("predicted 3 sigma after calibration (max over the region), criterion {criterion}"),
                font(20),
            )
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((nmin - 1.0)..(nmax + 2.0), (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("measured poses N")
            .y_desc("3 sigma (um, log scale)")
            .x_labels(14)
            .y_labels(12)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style(font(14))
            .axis_desc_style(font(16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (j, colour) in COLOURS.iter().enumerate() {
            let c = *colour;
            let planned: Vec<(Real, Real)> = curve
                .iter()
                .map(|p| (p.poses as Real, p.planned[j]))
                .filter(|p| p.1.is_finite() && p.1 > 0.0)
                .collect();
            let random: Vec<(Real, Real)> = curve
                .iter()
                .map(|p| (p.poses as Real, p.random_median[j].min(hi)))
                .filter(|p| p.1.is_finite() && p.1 > 0.0)
                .collect();
            chart
                .draw_series(LineSeries::new(planned.iter().copied(), c.stroke_width(3)))?
                .label(format!("{} planned", AXES[j]))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(3))
                });
            chart.draw_series(planned.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
            chart
                .draw_series(DashedLineSeries::new(
                    random.iter().copied(),
                    8,
                    5,
                    c.stroke_width(2),
                ))?
                .label(format!("{} random (median of 100 sets)", AXES[j]))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 8, y)], c.stroke_width(2))
                });
            chart.draw_series(random.iter().map(|&p| Cross::new(p, 4, c.stroke_width(2))))?;
            let b = before[j];
            chart
                .draw_series(LineSeries::new(
                    vec![(nmin - 1.0, b), (nmax + 2.0, b)],
                    c.mix(0.6).stroke_width(1),
                ))?
                .label(format!("{} uncalibrated {b:.1}", AXES[j]))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], c.mix(0.6).stroke_width(1))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(font(14))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })
}

/// The candidates (grey) and the chosen poses (red) in top and side views, with the rails
/// (black) and the box of the region poses (blue; `region`: its lower and upper corners).
pub fn poses_png(
    path: &Path,
    g: &Geometry,
    region: (Vec3, Vec3),
    candidates: &[Pose],
    chosen: &[Pose],
) -> Result<(), PlotError> {
    render(path, POSES_SIZE, |root| {
        let (body, footer) = root.split_vertically(POSES_SIZE.1 - 30);
        let (left, right) = body.split_horizontally(POSES_SIZE.0 / 2);
        let grey = RGBColor(170, 170, 170);
        let red = RGBColor(214, 39, 40);
        let rail = RGBColor(60, 60, 60);
        for (panel, (a, b), title) in [
            (&left, (0usize, 1usize), "top view (x, y)"),
            (&right, (0, 2), "side view (x, z)"),
        ] {
            let pts = candidates
                .iter()
                .chain(chosen)
                .map(|p| (p.position[a], p.position[b]));
            let rails = (0..CHAINS).flat_map(|i| {
                let e = g.rail_end(i);
                [(g.a0[i][a], g.a0[i][b]), (e[a], e[b])]
            });
            let all: Vec<(Real, Real)> = pts.chain(rails).collect();
            let (x0, x1) = span(all.iter().map(|p| p.0));
            let (y0, y1) = span(all.iter().map(|p| p.1));
            // Equal scales: pad the shorter range.
            let half = 0.5 * (x1 - x0).max(y1 - y0) * 1.08;
            let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "{title}: {} candidates, {} chosen",
                        candidates.len(),
                        chosen.len()
                    ),
                    font(18),
                )
                .margin(14)
                .x_label_area_size(44)
                .y_label_area_size(64)
                .build_cartesian_2d((cx - half)..(cx + half), (cy - half)..(cy + half))?;
            chart
                .configure_mesh()
                .x_desc(format!("{} (mm)", AXES[a]))
                .y_desc(format!("{} (mm)", AXES[b]))
                .label_style(font(13))
                .axis_desc_style(font(15))
                .light_line_style(RGBColor(240, 240, 240))
                .draw()?;
            for i in 0..CHAINS {
                let e = g.rail_end(i);
                chart.draw_series(LineSeries::new(
                    vec![(g.a0[i][a], g.a0[i][b]), (e[a], e[b])],
                    rail.stroke_width(3),
                ))?;
            }
            chart.draw_series(
                candidates
                    .iter()
                    .map(|p| Circle::new((p.position[a], p.position[b]), 1, grey.filled())),
            )?;
            chart.draw_series(
                chosen
                    .iter()
                    .map(|p| Circle::new((p.position[a], p.position[b]), 5, red.filled())),
            )?;
            let (lo, hi) = region;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(lo[a], lo[b]), (hi[a], hi[b])],
                RGBColor(31, 119, 180).stroke_width(2),
            )))?;
        }
        footer.draw(&Text::new(
            "grey: candidates;  red: chosen;  blue: the box of the region poses;  black: rails",
            (20, 4),
            font(14),
        ))?;
        Ok(())
    })
}

fn span(v: impl Iterator<Item = Real>) -> (Real, Real) {
    v.fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

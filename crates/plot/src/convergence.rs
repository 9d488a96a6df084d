//! The optimiser's convergence plot: best GEAF against evaluations, both on log scales (the
//! progress of a run sits in its first few hundred evaluations), with the IPOP restarts marked.

use super::style::{font, render, PlotError};
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of a convergence plot.
pub const CONVERGENCE_SIZE: (u32, u32) = (800, 500);

/// Best GEAF against evaluations, both on log scales ([`CONVERGENCE_SIZE`]). Points whose
/// GEAF is not a positive finite number, or whose evaluation count is not positive, are left
/// out.
pub fn convergence_png(path: &Path, points: &[(f64, f64)], title: &str) -> Result<(), PlotError> {
    convergence_restarts_png(path, points, &[], title)
}

/// [`convergence_png`] with a dashed vertical line and the run number at each evaluation count
/// of `restarts` (where an IPOP restart began).
pub fn convergence_restarts_png(
    path: &Path,
    points: &[(f64, f64)],
    restarts: &[f64],
    title: &str,
) -> Result<(), PlotError> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(e, g)| e.is_finite() && *e > 0.0 && g.is_finite() && *g > 0.0)
        .collect();
    render(path, CONVERGENCE_SIZE, |root| {
        let xmax = pts.iter().map(|p| p.0).fold(10.0, f64::max);
        // The log axis starts at the first evaluation.
        let xmin = 1.0;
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
            .build_cartesian_2d(
                (xmin..xmax * 1.2).log_scale(),
                (ylo..yhi).log_scale().with_key_points(log_keys(ylo, yhi)),
            )?;
        chart
            .configure_mesh()
            .x_desc("evaluations (log scale)")
            .y_desc("best feasible GEAF (log scale)")
            .x_labels(12)
            .y_labels(12)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.1e}"))
            .label_style(font(14))
            .axis_desc_style(font(16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let blue = RGBColor(31, 119, 180);
        let grey = RGBColor(150, 150, 150);
        for (k, &r) in restarts.iter().enumerate() {
            if r <= xmin || r >= xmax * 1.2 {
                continue;
            }
            // dashed: short segments in log y
            let steps = 40;
            let ratio = (yhi / ylo).powf(1.0 / steps as f64);
            chart.draw_series((0..steps).step_by(2).map(|s| {
                let y0 = ylo * ratio.powi(s);
                PathElement::new(vec![(r, y0), (r, y0 * ratio)], grey.stroke_width(1))
            }))?;
            chart.draw_series(std::iter::once(Text::new(
                format!("restart {}", k + 1),
                (r * 1.03, yhi / 1.25),
                font(12),
            )))?;
        }
        chart.draw_series(LineSeries::new(pts.iter().copied(), blue.stroke_width(2)))?;
        if pts.len() <= 200 {
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, blue.filled())))?;
        }
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let notes: Vec<String> = match pts.last() {
            Some(&(e, g)) => {
                let mut v = vec![
                    format!("best GEAF {g:.4e}"),
                    format!("after {e:.0} evaluations"),
                ];
                match restarts.len() {
                    0 => {}
                    1 => v.push("1 restart (dashed)".into()),
                    k => v.push(format!("{k} restarts (dashed)")),
                }
                v
            }
            None => vec!["no feasible design yet".to_string()],
        };
        for (k, line) in notes.iter().enumerate() {
            root.draw(&Text::new(
                line.as_str(),
                (xr.start + 12, yr.start + 8 + 18 * k as i32),
                font(14),
            ))?;
        }
        Ok(())
    })
}

/// Labels at 1, 2 and 5 times each power of ten within [lo, hi].
fn log_keys(lo: f64, hi: f64) -> Vec<f64> {
    let mut keys = Vec::new();
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    for k in k0..=k1 {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if v >= lo && v <= hi {
                keys.push(v);
            }
        }
    }
    keys
}

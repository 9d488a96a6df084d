//! The optimiser's convergence plot: best GEAF (log scale) against evaluations.

use super::style::{font, render, PlotError};
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of a convergence plot.
pub const CONVERGENCE_SIZE: (u32, u32) = (800, 500);

/// Best GEAF (log scale) against evaluations ([`CONVERGENCE_SIZE`]). Points whose GEAF is not
/// a positive finite number are left out.
pub fn convergence_png(path: &Path, points: &[(f64, f64)], title: &str) -> Result<(), PlotError> {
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

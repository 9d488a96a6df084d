//! PNG plots of the tolerance analysis (`hsm-gpu tolerance`):
//!
//! * [`pareto_png`]: per pose component, the error sources' variance shares at the component's
//!   worst region pose as bars sorted by share, the cumulative share as a line, and the share
//!   averaged over the region as a marker;
//! * [`tradeoff_png`]: the optimal tolerance cost and the cost of the uniformly scaled budget
//!   against the target scale factor (0.5x to 2x).
//!
//! Drawn with `plot`'s bundled font and atomic PNG writer.

use super::style::{font, render};
use hsm_model::error_groups::ErrorGroup;
use hsm_model::math::Real;
use hsm_model::tolerance::tradeoff::TradeoffPoint;
use hsm_model::tolerance::{Contributions, Source, COMPONENTS, COMPONENT_UNITS};
use plotters::prelude::*;
use std::error::Error;
use std::path::Path;

/// Pixel size of the Pareto chart (3 x 2 panels).
pub const PARETO_SIZE: (u32, u32) = (1500, 960);
/// Pixel size of the trade-off curve.
pub const TRADEOFF_SIZE: (u32, u32) = (900, 560);
/// Bars shown per panel; the rest are summed into one "other" bar.
pub const PARETO_BARS: usize = 9;

type PlotResult = Result<(), Box<dyn Error + Send + Sync>>;

/// A short bar label: "platform", or "rail 3" for chain 3.
fn short_label(s: &Source) -> String {
    let g = match s.group {
        ErrorGroup::Actuator => "actuator",
        ErrorGroup::Link => "link",
        ErrorGroup::PlatformJoint => "platform",
        ErrorGroup::BaseJoint => "base",
        ErrorGroup::RailAlignment => "rail",
    };
    match s.chain {
        None => g.to_string(),
        // Nine bars per panel: keep the label within a bar's width.
        Some(i) => format!("{} {}", if g == "platform" { "plat" } else { g }, i + 1),
    }
}

/// Bars of one component: (label, share at the worst pose, region-mean share), sorted by share.
fn bars(c: &Contributions, k: usize) -> Vec<(String, Real, Real)> {
    let mut v: Vec<(String, Real, Real)> = c
        .sources
        .iter()
        .enumerate()
        .map(|(s, src)| (short_label(src), c.at_worst[k][s], c.mean[k][s]))
        .collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1));
    if v.len() > PARETO_BARS {
        let rest = v.split_off(PARETO_BARS - 1);
        let n = rest.len();
        let (a, m) = rest.iter().fold((0.0, 0.0), |(a, m), r| (a + r.1, m + r.2));
        v.push((format!("other {n}"), a, m));
    }
    v
}

/// The Pareto chart of a contributions table ([`PARETO_SIZE`]).
pub fn pareto_png(path: &Path, c: &Contributions, title: &str) -> PlotResult {
    render(path, PARETO_SIZE, |root| {
        let (top, body) = root.split_vertically(70);
        top.draw(&Text::new(title.to_string(), (20, 10), font(22)))?;
        top.draw(&Text::new(
            "bars: share of var(dX) at the component's worst region pose (its 3 sigma in the panel title);  \
             red line: cumulative share;  black diamond: share averaged over the region",
            (20, 42),
            font(14),
        ))?;
        let panels = body.split_evenly((2, 3));
        let blue = RGBColor(31, 119, 180);
        let red = RGBColor(214, 39, 40);
        for (k, panel) in panels.iter().enumerate() {
            let b = bars(c, k);
            let nb = b.len();
            let caption = format!(
                "{}: 3 sigma {:.4} {} (pose {})",
                COMPONENTS[k], c.three_sigma[k], COMPONENT_UNITS[k], c.worst_pose[k]
            );
            let mut chart = ChartBuilder::on(panel)
                .caption(caption, font(16))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(55)
                .build_cartesian_2d(-0.5..nb as f64 - 0.5, 0.0..105.0)?;
            let labels: Vec<String> = b.iter().map(|x| x.0.clone()).collect();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(nb)
                .x_label_formatter(&|v| {
                    let i = v.round();
                    if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                        labels[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .y_desc("share, %")
                .y_labels(11)
                .y_label_formatter(&|v| format!("{v:.0}"))
                .label_style(font(12))
                .axis_desc_style(font(13))
                .bold_line_style(RGBColor(225, 225, 225))
                .light_line_style(TRANSPARENT)
                .draw()?;
            chart.draw_series(b.iter().enumerate().map(|(i, x)| {
                let i = i as f64;
                Rectangle::new([(i - 0.38, 0.0), (i + 0.38, 100.0 * x.1)], blue.filled())
            }))?;
            let mut cum = 0.0;
            let line: Vec<(f64, f64)> = b
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    cum += 100.0 * x.1;
                    (i as f64, cum.min(100.0))
                })
                .collect();
            chart.draw_series(LineSeries::new(line.iter().copied(), red.stroke_width(2)))?;
            chart.draw_series(line.iter().map(|&p| Circle::new(p, 3, red.filled())))?;
            chart.draw_series(b.iter().enumerate().map(|(i, x)| {
                let (cx, cy) = (i as f64, 100.0 * x.2);
                EmptyElement::at((cx, cy))
                    + Polygon::new(vec![(0, -6), (6, 0), (0, 6), (-6, 0)], BLACK.filled())
            }))?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Cost against the target scale factor ([`TRADEOFF_SIZE`]); infeasible factors are left out.
pub fn tradeoff_png(path: &Path, points: &[TradeoffPoint], title: &str) -> PlotResult {
    render(path, TRADEOFF_SIZE, |root| {
        let opt: Vec<(f64, f64)> = points
            .iter()
            .filter_map(|p| p.cost.map(|c| (p.factor, c)))
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .collect();
        let uni: Vec<(f64, f64)> = points
            .iter()
            .map(|p| (p.factor, p.uniform_cost))
            .filter(|p| p.1.is_finite() && p.1 > 0.0)
            .collect();
        let all = opt.iter().chain(&uni).map(|p| p.1);
        let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        let (lo, hi) = if lo.is_finite() {
            (lo / 1.3, hi * 1.3)
        } else {
            (0.1, 10.0)
        };
        let mut chart = ChartBuilder::on(root)
            .caption(title, font(20))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(0.45..2.05, (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("target scale factor (x the given target)")
            .y_desc("tolerance cost sum c_g / t_g (1/um, log scale)")
            .x_labels(16)
            .y_labels(12)
            .x_label_formatter(&|v| format!("{v:.1}"))
            .y_label_formatter(&|v| format!("{v:.2}"))
            .label_style(font(14))
            .axis_desc_style(font(16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let blue = RGBColor(31, 119, 180);
        let grey = RGBColor(120, 120, 120);
        chart
            .draw_series(LineSeries::new(opt.iter().copied(), blue.stroke_width(3)))?
            .label("optimal allocation")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], blue.stroke_width(3))
            });
        chart.draw_series(opt.iter().map(|&p| Circle::new(p, 4, blue.filled())))?;
        chart
            .draw_series(LineSeries::new(uni.iter().copied(), grey.stroke_width(2)))?
            .label("design budget scaled uniformly")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2))
            });
        chart.draw_series(uni.iter().map(|&p| Cross::new(p, 4, grey.stroke_width(2))))?;
        chart.draw_series(LineSeries::new(
            vec![(1.0, lo), (1.0, hi)],
            RGBColor(200, 200, 200).stroke_width(1),
        ))?;
        let at_one = points
            .iter()
            .find(|p| (p.factor - 1.0).abs() < 1e-9)
            .and_then(|p| p.cost.map(|c| (c, p.uniform_cost)));
        if let Some((c, u)) = at_one {
            let (xr, yr) = chart.plotting_area().get_pixel_range();
            root.draw(&Text::new(
                format!(
                    "at the target (1x): optimal {c:.4}, uniform {u:.4} ({:.1} % less)",
                    100.0 * (1.0 - c / u)
                ),
                (xr.start + 12, yr.end - 24),
                font(15),
            ))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .label_font(font(15))
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()?;
        Ok(())
    })?;
    Ok(())
}

//! The accuracy-room front: log10 GEAF against the room (m^3), with marked designs (the
//! paper's two and the GEAF optimum), four front designs drawn small (top views, lettered on
//! the front) so that a designer sees what changes along it, and the hypervolume against
//! evaluations beside it.

use super::designs::small_top_view;
use super::style::{font, render, PlotError};
use hsm_jobs::pareto::ParetoResult;
use hsm_model::design::{Design, Var};
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of [`front_png`].
pub const FRONT_SIZE: (u32, u32) = (1500, 1040);
/// Height of the main row (the front and the hypervolume).
const MAIN_ROW: u32 = 620;

/// A design marked on the front's figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontMarker<'a> {
    pub label: &'a str,
    pub geaf: f64,
    pub room_m3: f64,
}

/// Which front designs are drawn small: the least GEAF, the most room and two between, evenly
/// spaced in room.
pub fn drawn_indices(r: &ParetoResult) -> Vec<usize> {
    let n = r.front.len();
    if n <= 4 {
        return (0..n).collect();
    }
    let (lo, hi) = (r.front[0].room_m3(), r.front[n - 1].room_m3());
    let mut out: Vec<usize> = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0]
        .iter()
        .map(|t| {
            let want = lo + t * (hi - lo);
            (0..n)
                .min_by(|&a, &b| {
                    (r.front[a].room_m3() - want)
                        .abs()
                        .total_cmp(&(r.front[b].room_m3() - want).abs())
                })
                .unwrap_or(0)
        })
        .collect();
    out.dedup();
    out
}

/// The front's figure ([`FRONT_SIZE`]): `room` names the second objective ("V", the
/// collision-free volume, or "V_T", the accuracy-constrained one).
pub fn front_png(
    path: &Path,
    r: &ParetoResult,
    markers: &[FrontMarker],
    room: &str,
) -> Result<(), PlotError> {
    let drawn = drawn_indices(r);
    render(path, FRONT_SIZE, |root| {
        let (top, bottom) = root.split_vertically(MAIN_ROW);
        let (left, right) = top.split_horizontally(1000);
        let blue = RGBColor(31, 119, 180);
        let red = RGBColor(214, 39, 40);
        let dark = RGBColor(40, 40, 40);

        // The front.
        let pts: Vec<(f64, f64)> = r
            .front
            .iter()
            .map(|d| (d.room_m3(), d.geaf.log10()))
            .collect();
        let all = pts.iter().copied().chain(
            markers
                .iter()
                .filter(|m| m.geaf.is_finite() && m.geaf > 0.0)
                .map(|m| (m.room_m3, m.geaf.log10())),
        );
        let (mut xmax, mut ylo, mut yhi) = (0.1f64, f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in all {
            xmax = xmax.max(x);
            ylo = ylo.min(y);
            yhi = yhi.max(y);
        }
        if !ylo.is_finite() {
            (ylo, yhi) = (-8.0, -5.0);
        }
        let (ylo, yhi) = ((ylo - 0.15).floor(), (yhi + 0.15).ceil().max(ylo + 1.0));
        let mut c = ChartBuilder::on(&left)
            .caption(
                format!(
                    "accuracy-room front ({} designs, {}): hypervolume {:.3}",
                    r.front.len(),
                    r.method.name(),
                    r.hypervolume
                ),
                font(20),
            )
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..xmax * 1.08, ylo..yhi)?;
        // Enough decimals that neighbouring labels differ (10 labels over the range).
        let decimals = (-(xmax / 10.0).log10()).ceil().clamp(1.0, 6.0) as usize;
        let x_desc = if room == "V" {
            "V: collision-free workspace volume at R = I [m^3]".to_string()
        } else {
            format!(
                "{room}: accuracy-constrained workspace volume at R = I (3 sigma of x, y, z within the limits) [m^3]"
            )
        };
        c.configure_mesh()
            .x_desc(x_desc)
            .y_desc("GEAF (log scale)")
            .y_label_formatter(&|v| format!("1e{v:.0}"))
            .x_label_formatter(&|v| format!("{v:.decimals$}"))
            .x_labels(10)
            .y_labels(8)
            .label_style(font(14))
            .axis_desc_style(font(16))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        c.draw_series(LineSeries::new(pts.iter().copied(), blue.stroke_width(2)))?
            .label("front (checked by the reference engine)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], blue.stroke_width(2))
            });
        c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, blue.filled())))?;
        for m in markers {
            if !(m.geaf.is_finite() && m.geaf > 0.0) {
                continue;
            }
            let p = (m.room_m3, m.geaf.log10());
            c.draw_series(std::iter::once(TriangleMarker::new(p, 8, red.filled())))?;
            c.draw_series(std::iter::once(Text::new(
                format!("{} (GEAF {:.3e}, {:.3} m^3)", m.label, m.geaf, m.room_m3),
                // Below and to the right: the front rises to the right, so it stays clear.
                (
                    m.room_m3 + 0.02 * xmax,
                    m.geaf.log10() - 0.025 * (yhi - ylo),
                ),
                font(14),
            )))?;
        }
        for (k, &i) in drawn.iter().enumerate() {
            let d = &r.front[i];
            let p = (d.room_m3(), d.geaf.log10());
            c.draw_series(std::iter::once(Circle::new(p, 9, dark.stroke_width(2))))?;
            c.draw_series(std::iter::once(Text::new(
                letter(k).to_string(),
                (p.0 - 0.03 * xmax, p.1 + 0.05 * (yhi - ylo)),
                font(18),
            )))?;
        }
        c.configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font(font(14))
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(180, 180, 180))
            .draw()?;

        // The hypervolume against evaluations.
        let h: Vec<(f64, f64)> = r
            .history
            .iter()
            .map(|h| (h.evaluations as f64, h.hypervolume))
            .collect();
        let emax = h.last().map_or(1.0, |p| p.0).max(1.0);
        let hmax = h
            .iter()
            .map(|p| p.1)
            .fold(r.hypervolume, f64::max)
            .max(1e-3);
        let mut c = ChartBuilder::on(&right)
            .caption("hypervolume against evaluations", font(18))
            .margin(16)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..emax * 1.02, 0.0..hmax * 1.1)?;
        c.configure_mesh()
            .x_desc("designs evaluated")
            .y_desc("hypervolume [decades x m^3]")
            .x_labels(5)
            .y_labels(8)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.1}"))
            .label_style(font(13))
            .axis_desc_style(font(14))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        c.draw_series(LineSeries::new(h.iter().copied(), blue.stroke_width(2)))?;
        c.draw_series(std::iter::once(Text::new(
            format!(
                "search {:.3}, checked {:.3}",
                r.search_hypervolume, r.hypervolume
            ),
            (0.25 * emax, 0.15 * hmax),
            font(14),
        )))?;
        c.draw_series(std::iter::once(Text::new(
            format!(
                "reference point ({}, {})",
                r.reference_point[0], r.reference_point[1]
            ),
            (0.25 * emax, 0.07 * hmax),
            font(14),
        )))?;

        // The drawn designs.
        let cols = bottom.split_evenly((1, drawn.len().max(1)));
        for (k, (&i, area)) in drawn.iter().zip(cols.iter()).enumerate() {
            let d = &r.front[i];
            let caption = format!("{}: {:.2} m^3, GEAF {:.2e}", letter(k), d.room_m3(), d.geaf);
            let (_, hgt) = area.dim_in_pixel();
            let (view, text) = area.split_vertically(hgt - 22);
            small_top_view(&view, &caption, &d.design)?;
            text.draw(&Text::new(variables(&d.design), (14, 2), font(13)))?;
        }
        Ok(())
    })
}

fn letter(k: usize) -> char {
    (b'A' + k as u8) as char
}

/// The six variables in file units, one line.
fn variables(d: &Design) -> String {
    format!(
        "h {:.0}, beta {:.1}, psi {:.1}, l {:.0}, r_b {:.0}, alpha {:.1}",
        d.get(Var::H),
        d.get(Var::Beta),
        d.get(Var::Psi),
        d.get(Var::L),
        d.get(Var::RB),
        d.get(Var::Alpha)
    )
}

//! What maps and the overview share around the cells: the base-design and best-cell markers,
//! the log10 GEAF colour bar and the legend of the infeasibility shadings.

use super::colour::{viridis, Reason, Scale, CLIP_SHARE};
use super::style::{font, DrawResult};
use hsm_jobs::sweep::MapResult;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

pub(super) fn base_marker<DB: DrawingBackend, CT: CoordTranslate>(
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

pub(super) fn best_marker<DB: DrawingBackend, CT: CoordTranslate>(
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
pub(super) fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: &Scale,
) -> DrawResult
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
    draw_bar(&mut bar, scale.lo, scale.hi, decimals, &desc, 15)
}

/// The axis and gradient of a vertical viridis colour bar on a chart built over
/// [0, 1] x [lo, hi]: 8 labels with `decimals` decimals, the description `desc` in
/// `desc_size` px, 200 colour steps. The maps' bar and the workspace sections' bars share it.
pub(super) fn draw_bar<DB: DrawingBackend>(
    bar: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    lo: f64,
    hi: f64,
    decimals: usize,
    desc: &str,
    desc_size: u32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| format!("{v:.decimals$}"))
        .y_desc(desc)
        .label_style(font(13))
        .axis_desc_style(font(desc_size))
        .draw()?;
    let steps = 200;
    let d = (hi - lo) / steps as f64;
    bar.draw_series((0..steps).map(|k| {
        let v0 = lo + d * k as f64;
        Rectangle::new(
            [(0.0, v0), (1.0, v0 + d)],
            viridis((k as f64 + 0.5) / steps as f64).filled(),
        )
    }))?;
    Ok(())
}

/// The legend: the infeasibility shadings that occur, then the two markers.
pub(super) fn legend<DB: DrawingBackend>(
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

pub(super) fn reasons_present<'a>(maps: impl Iterator<Item = &'a MapResult>) -> Vec<Reason> {
    let mut seen = [false; Reason::ALL.len()];
    for m in maps {
        for c in &m.cells {
            if let Some(code) = c.first_violation() {
                let r = Reason::of_code(code);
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

#[cfg(test)]
mod tests {
    use super::*;
    use hsm_jobs::sweep::Cell;
    use hsm_model::constraints::ConstraintKind;
    use hsm_model::design::Var;

    /// A map whose cells violate each constraint in turn (one cell per kind, the collision
    /// rules included) lists every shading once, in legend order.
    #[test]
    fn every_constraint_kind_has_a_legend_entry() {
        let mut cells: Vec<Cell> = ConstraintKind::ALL
            .iter()
            .map(|k| Cell {
                geaf: f64::INFINITY,
                violations: 1 << k.code(),
                first: k.code() as u8,
            })
            .collect();
        cells.push(Cell {
            geaf: 1e-8,
            violations: 0,
            first: Cell::FEASIBLE,
        });
        let n = cells.len();
        let map = MapResult {
            x: Var::H,
            y: Var::Beta,
            xs: (0..n).map(|i| i as f64).collect(),
            ys: vec![0.0],
            cells,
        };
        assert_eq!(reasons_present(std::iter::once(&map)), Reason::ALL.to_vec());
    }
}

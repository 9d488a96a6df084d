//! One sweep map as PNG: a heatmap of log10 GEAF with a colour bar, axes in real units, the
//! infeasible cells tinted and hatched by their first violated constraint (with a legend), the
//! base design and the best feasible cell marked.

use super::colour::{cell_pixel, Scale};
use super::legend::{base_marker, best_marker, colour_bar, legend, reasons_present};
use super::style::{font, render, DrawResult, PlotError};
use hsm_jobs::sweep::MapResult;
use hsm_model::design::{Design, Problem, Var};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// Pixel size of a map image.
pub const MAP_SIZE: (u32, u32) = (960, 700);

pub(super) fn axis_label(v: Var) -> String {
    format!("{} [{}]", v.name(), v.unit())
}

/// A tick label with as many decimals as the axis span needs: "600" on a 600..1400 mm axis,
/// not "600.0".
pub(super) fn tick(v: f64, span: &Range<f64>) -> String {
    let w = (span.end - span.start).abs();
    let decimals = if w >= 20.0 {
        0
    } else if w >= 2.0 {
        1
    } else {
        2
    };
    let text = format!("{v:.decimals$}");
    // "-0" reads as a different number from "0"
    if text
        .trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// Data range of a map axis: the levels with half a cell either side.
pub(super) fn axis_range(levels: &[f64]) -> Range<f64> {
    let n = levels.len();
    let d = (levels[n - 1] - levels[0]) / (n - 1) as f64;
    (levels[0] - d / 2.0)..(levels[n - 1] + d / 2.0)
}

/// Paint the cells of a map into the pixel rectangle of a chart's plotting area.
pub(super) fn paint_cells<DB: DrawingBackend>(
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

/// Draw the base-design and best-cell markers of a map chart on `root`, at the chart's pixel
/// positions: a marker on a border cell is drawn whole, not clipped by the plotting area.
pub(super) fn draw_markers<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &ChartContext<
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
    let (ox, oy) = root.get_base_pixel();
    let px = |x: f64, y: f64| {
        let (u, v) = chart.backend_coord(&(x, y));
        (u - ox, v - oy)
    };
    if in_range(xr, bx) && in_range(yr, by) {
        base_marker(root, px(bx, by), size)?;
    }
    if let Some(b) = map.best() {
        best_marker(root, px(b.x, b.y), size)?;
    }
    Ok(())
}

/// Draw one map as PNG ([`MAP_SIZE`]) on its own colour range.
pub fn map_png(path: &Path, map: &MapResult, base: &Problem) -> Result<(), PlotError> {
    map_png_on(path, map, base, &[])
}

/// Draw one map as PNG ([`MAP_SIZE`]) on the colour range shared by `all` (the sweep's maps;
/// empty: the map's own range). The image states what the range spans, as a GEAF ratio, and
/// what the map itself spans.
pub fn map_png_on(
    path: &Path,
    map: &MapResult,
    base: &Problem,
    all: &[MapResult],
) -> Result<(), PlotError> {
    render(path, MAP_SIZE, |root| {
        let own = Scale::of(std::iter::once(map));
        let scale = if all.len() > 1 {
            Scale::of(all.iter())
        } else {
            own
        };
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
            .x_label_formatter(&|v| tick(*v, &xr))
            .y_label_formatter(&|v| tick(*v, &yr))
            .label_style(font(14))
            .axis_desc_style(font(16))
            .draw()?;
        let px = chart.plotting_area().get_pixel_range();
        paint_cells(root, px, map, &scale)?;
        draw_markers(root, &chart, map, &base.design, &xr, &yr, 7)?;
        let (bar_area, legend_area) = right.split_vertically(400);
        colour_bar(&bar_area.margin(50, 0, 0, 60), &scale)?;
        let note = if all.len() > 1 {
            vec![
                format!("colours shared by {} maps:", all.len()),
                format!("GEAF x{:.2} bottom to top;", scale.ratio()),
                format!("this map spans x{:.2}", own.ratio()),
            ]
        } else {
            vec![
                "this map's own colour range:".to_string(),
                format!("GEAF x{:.2} bottom to top", scale.ratio()),
            ]
        };
        for (k, line) in note.iter().enumerate() {
            bar_area.draw(&Text::new(line.as_str(), (12, 2 + 15 * k as i32), font(12)))?;
        }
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

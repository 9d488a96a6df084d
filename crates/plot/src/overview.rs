//! The overview of a map sweep: every map as one corner plot on one colour scale, with the
//! colour bar and the legend beside it.

use super::colour::{ColourScale, Scale};
use super::legend::{colour_bar, legend, reasons_present};
use super::map::{axis_label, axis_range, draw_markers, paint_cells, tick};
use super::style::{font, render, PlotError};
use hsm_jobs::sweep::MapResult;
use hsm_model::design::{Problem, Var};
use plotters::prelude::*;
use std::path::Path;

/// Width of the colour bar and legend column of the overview.
const OVERVIEW_SIDE: u32 = 260;
/// Height of the overview's title strip.
const OVERVIEW_TOP: u32 = 50;

/// The variables of a set of maps, in file order.
fn map_vars(maps: &[MapResult]) -> Vec<Var> {
    let mut v: Vec<Var> = maps.iter().flat_map(|m| [m.x, m.y]).collect();
    v.sort();
    v.dedup();
    v
}

fn overview_panel(k: usize) -> u32 {
    if k <= 3 {
        300
    } else {
        220
    }
}

/// Pixel size of the overview of maps over `k` variables (a (k-1) x (k-1) corner plot).
pub fn overview_size(k: usize) -> (u32, u32) {
    let p = overview_panel(k);
    let cells = (k.max(2) - 1) as u32;
    (
        cells * p + OVERVIEW_SIDE,
        (cells * p + OVERVIEW_TOP).max(520),
    )
}

/// Pixel size of the overview of these maps.
pub fn overview_size_of(maps: &[MapResult]) -> (u32, u32) {
    overview_size(map_vars(maps).len())
}

/// Draw every map as one corner plot: the map of (`vars[i]`, `vars[j]`), i < j, in row j - 1 and
/// column i, on one colour scale.
pub fn overview_png(path: &Path, maps: &[MapResult], base: &Problem) -> Result<(), PlotError> {
    overview_png_on(path, maps, base, ColourScale::Shared)
}

/// [`overview_png`] with the colour range `colours`: shared (one colour bar, its GEAF ratio
/// printed) or per map (each panel on its own range, its ratio in the panel title).
pub fn overview_png_on(
    path: &Path,
    maps: &[MapResult],
    base: &Problem,
    colours: ColourScale,
) -> Result<(), PlotError> {
    let vars = map_vars(maps);
    let size = overview_size(vars.len());
    let p = overview_panel(vars.len()) as i32;
    render(path, size, |root| {
        let shared = Scale::of(maps.iter());
        let n = maps.first().map_or(0, |m| m.n());
        let colour_note = match colours {
            ColourScale::Shared => format!(
                "one colour range: GEAF x{:.2} bottom to top",
                shared.ratio()
            ),
            ColourScale::PerMap => "each panel on its own colour range (ratio in its title)".into(),
        };
        root.draw(&Text::new(
            format!(
                "GEAF maps ({n} x {n} each; other variables at the base design); {colour_note}"
            ),
            (16, 14),
            font(18),
        ))?;
        for m in maps {
            let col = vars.iter().position(|v| *v == m.x).unwrap_or(0) as i32;
            let row = vars.iter().position(|v| *v == m.y).unwrap_or(1) as i32 - 1;
            let x0 = col * p;
            let y0 = OVERVIEW_TOP as i32 + row * p;
            let area = root.clone().shrink((x0, y0), (p as u32, p as u32));
            let xr = axis_range(&m.xs);
            let yr = axis_range(&m.ys);
            let own = Scale::of(std::iter::once(m));
            let (scale, title) = match colours {
                ColourScale::Shared => (
                    shared,
                    format!("{} over {} (x{:.2})", m.y.name(), m.x.name(), own.ratio()),
                ),
                ColourScale::PerMap => (
                    own,
                    format!(
                        "{} over {}, own range x{:.2}",
                        m.y.name(),
                        m.x.name(),
                        own.ratio()
                    ),
                ),
            };
            let mut chart = ChartBuilder::on(&area)
                .caption(title, font(13))
                .margin(6)
                .x_label_area_size(36)
                .y_label_area_size(50)
                .build_cartesian_2d(xr.clone(), yr.clone())?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc(axis_label(m.x))
                .y_desc(axis_label(m.y))
                .x_labels(5)
                .y_labels(5)
                .x_label_formatter(&|v| tick(*v, &xr))
                .y_label_formatter(&|v| tick(*v, &yr))
                .label_style(font(11))
                .axis_desc_style(font(12))
                .draw()?;
            let px = chart.plotting_area().get_pixel_range();
            paint_cells(root, px, m, &scale)?;
            draw_markers(root, &chart, m, &base.design, &xr, &yr, 4)?;
        }
        let side_x = size.0 as i32 - OVERVIEW_SIDE as i32;
        let side = root.clone().shrink(
            (side_x, OVERVIEW_TOP as i32),
            (OVERVIEW_SIDE, size.1 - OVERVIEW_TOP),
        );
        let (bar_area, legend_area) = side.split_vertically(300);
        if colours == ColourScale::Shared {
            colour_bar(&bar_area.margin(10, 0, 20, 80), &shared)?;
        }
        let reasons = reasons_present(maps.iter());
        legend(
            &legend_area,
            (16, 10),
            &reasons,
            maps.iter().any(|m| m.best().is_some()),
        )?;
        Ok(())
    })
}

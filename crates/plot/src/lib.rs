//! hsm-plot: the figures of the jobs, drawn as PNG files.
//!
//! PNG plots (plotters, bitmap backend, the bundled DejaVu Sans font: no system libraries).
//!
//! * [`map_png`] ([`map`]): heatmap of log10 GEAF over one sweep map, with a colour bar, axes in
//!   real units, the infeasible cells tinted and hatched by their first violated constraint
//!   (with a legend), the base design and the best feasible cell marked;
//! * [`overview_png`] ([`overview`]): all maps of a sweep as a corner plot on one colour scale;
//! * [`convergence_png`] ([`convergence`]): best GEAF against evaluations (log scales, restarts
//!   marked), for the optimiser;
//! * [`designs_png`] ([`designs`]): top and side views of HexaSlide designs at their
//!   region-centre pose;
//! * [`front_png`] ([`front`]): the accuracy-room front with marked and drawn designs and
//!   its hypervolume against evaluations.
//!
//! [`colour`] holds viridis, the colour scale and the infeasibility shadings; `legend` the
//! colour bar, legend and markers the maps share; [`style`] the font, rendering, PNG encoding
//! and [`PlotError`]; `text` the backend that draws text with correct glyph spacing. [`PngMaps`] is the sweep's [`MapRenderer`]: the map sweep job draws
//! through that trait and does not import this layer.
//!
//! Images are drawn into memory and written atomically.

pub mod calibration;
pub mod colour;
pub mod convergence;
pub mod designs;
pub mod front;
mod legend;
pub mod map;
pub mod overview;
pub mod style;
mod text;
pub mod tolerance;
pub mod workspace;

pub use colour::{viridis, ColourScale, CLIP_SHARE};
pub use convergence::{convergence_png, convergence_restarts_png, CONVERGENCE_SIZE};
pub use designs::{designs_png, designs_size, DESIGN_PANEL, DESIGN_SIDE};
pub use front::{front_png, FrontMarker, FRONT_SIZE};
pub use map::{map_png, map_png_on, MAP_SIZE};
pub use overview::{overview_png, overview_png_on, overview_size, overview_size_of};
pub use style::{encode_png, PlotError};

use hsm_jobs::sweep::{MapRenderer, MapResult, RenderError};
use hsm_model::design::Problem;
use std::path::Path;

/// The sweep's images drawn with plotters ([`map_png`] and [`overview_png`]) on one colour
/// range shared by every map: [`PngMapsWith`] with [`ColourScale::Shared`].
#[derive(Debug, Clone, Copy, Default)]
pub struct PngMaps;

impl MapRenderer for PngMaps {
    fn map_png(&self, path: &Path, map: &MapResult, base: &Problem) -> Result<(), RenderError> {
        PngMapsWith(ColourScale::Shared).map_png(path, map, base)
    }

    fn overview_png(
        &self,
        path: &Path,
        maps: &[MapResult],
        base: &Problem,
    ) -> Result<(), RenderError> {
        PngMapsWith(ColourScale::Shared).overview_png(path, maps, base)
    }
}

/// The sweep's images on the colour range of a [`ColourScale`]. Each map is drawn on its own
/// range as it completes; with [`ColourScale::Shared`], once every map is known (when the
/// overview is drawn), every map image of the sweep is drawn again on the shared range.
#[derive(Debug, Clone, Copy, Default)]
pub struct PngMapsWith(pub ColourScale);

impl MapRenderer for PngMapsWith {
    fn map_png(&self, path: &Path, map: &MapResult, base: &Problem) -> Result<(), RenderError> {
        map_png(path, map, base).map_err(RenderError::new)
    }

    fn overview_png(
        &self,
        path: &Path,
        maps: &[MapResult],
        base: &Problem,
    ) -> Result<(), RenderError> {
        if self.0 == ColourScale::Shared && maps.len() > 1 {
            let dir = path.parent().unwrap_or_else(|| Path::new("."));
            for m in maps {
                let file = dir.join(format!("{}.png", hsm_jobs::sweep::map_stem(m.x, m.y)));
                map_png_on(&file, m, base, maps).map_err(RenderError::new)?;
            }
        }
        overview_png_on(path, maps, base, self.0).map_err(RenderError::new)
    }
}

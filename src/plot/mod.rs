//! PNG plots (plotters, bitmap backend, the bundled DejaVu Sans font: no system libraries).
//!
//! * [`map_png`] ([`map`]): heatmap of log10 GEAF over one sweep map, with a colour bar, axes in
//!   real units, the infeasible cells tinted and hatched by their first violated constraint
//!   (with a legend), the base design and the best feasible cell marked;
//! * [`overview_png`] ([`overview`]): all maps of a sweep as a corner plot on one colour scale;
//! * [`convergence_png`] ([`convergence`]): best GEAF (log scale) against evaluations, for the
//!   optimiser;
//! * [`designs_png`] ([`designs`]): top and side views of HexaSlide designs at their
//!   region-centre pose.
//!
//! [`colour`] holds viridis, the colour scale and the infeasibility shadings; `legend` the
//! colour bar, legend and markers the maps share; [`style`] the font, rendering, PNG encoding
//! and [`PlotError`]. [`PngMaps`] is the sweep's [`MapRenderer`]: the map sweep job draws
//! through that trait and does not import this layer.
//!
//! Images are drawn into memory and written atomically.

pub mod colour;
pub mod convergence;
pub mod designs;
mod legend;
pub mod map;
pub mod overview;
pub mod style;
pub mod tolerance;
pub mod workspace;

pub use colour::{viridis, CLIP_SHARE};
pub use convergence::{convergence_png, CONVERGENCE_SIZE};
pub use designs::{designs_png, designs_size, DESIGN_PANEL, DESIGN_SIDE};
pub use map::{map_png, MAP_SIZE};
pub use overview::{overview_png, overview_size, overview_size_of};
pub use style::{encode_png, PlotError};

use crate::design::Problem;
use crate::sweep::{MapRenderer, MapResult, RenderError};
use std::path::Path;

/// The sweep's images drawn with plotters: [`map_png`] and [`overview_png`].
#[derive(Debug, Clone, Copy, Default)]
pub struct PngMaps;

impl MapRenderer for PngMaps {
    fn map_png(&self, path: &Path, map: &MapResult, base: &Problem) -> Result<(), RenderError> {
        map_png(path, map, base).map_err(RenderError::new)
    }

    fn overview_png(
        &self,
        path: &Path,
        maps: &[MapResult],
        base: &Problem,
    ) -> Result<(), RenderError> {
        overview_png(path, maps, base).map_err(RenderError::new)
    }
}

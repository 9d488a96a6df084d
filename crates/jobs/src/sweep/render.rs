//! How the map sweep draws its images: a small trait that the rendering layer (`crate::plot`)
//! implements, so that the sweep job does not import the layer above it. The CLI hands the
//! plotters implementation to [`super::run_maps`], or [`NoPlots`] for `--no-plots`.

use super::map::MapResult;
use hsm_model::design::Problem;
use std::error::Error;
use std::fmt;
use std::path::Path;

/// Draws the images of a map sweep.
pub trait MapRenderer {
    /// Whether this renderer writes images at all (false: the sweep writes CSV and JSON only,
    /// and its summaries name no images).
    fn draws(&self) -> bool {
        true
    }

    /// Draw one map as an image at `path`.
    fn map_png(&self, path: &Path, map: &MapResult, base: &Problem) -> Result<(), RenderError>;

    /// Draw every map of a sweep as one overview image at `path`.
    fn overview_png(
        &self,
        path: &Path,
        maps: &[MapResult],
        base: &Problem,
    ) -> Result<(), RenderError>;
}

/// Draws nothing (`--no-plots`).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoPlots;

impl MapRenderer for NoPlots {
    fn draws(&self) -> bool {
        false
    }

    fn map_png(&self, _: &Path, _: &MapResult, _: &Problem) -> Result<(), RenderError> {
        Ok(())
    }

    fn overview_png(&self, _: &Path, _: &[MapResult], _: &Problem) -> Result<(), RenderError> {
        Ok(())
    }
}

/// A renderer's error, whatever its type (the plotters renderer's is `crate::plot::PlotError`,
/// which [`RenderError::downcast_ref`] recovers). It displays and chains as the error it holds.
#[derive(Debug)]
pub struct RenderError(Box<dyn Error + Send + Sync + 'static>);

impl RenderError {
    /// Wrap a renderer's error.
    pub fn new(e: impl Error + Send + Sync + 'static) -> RenderError {
        RenderError(Box::new(e))
    }

    /// The renderer's error, if it is an `E`.
    pub fn downcast_ref<E: Error + 'static>(&self) -> Option<&E> {
        self.0.downcast_ref()
    }
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl Error for RenderError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        self.0.source()
    }
}

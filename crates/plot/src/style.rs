//! What every plot shares: the bundled font and text styles, rendering into memory, PNG
//! encoding and the atomic write, and the plots' error type.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::error::Error;
use std::path::{Path, PathBuf};
use thiserror::Error;

use super::text::{GlyphText, FONT};

/// The backend every plot draws on: the bitmap, with [`GlyphText`]'s text.
pub(super) type Backend<'a> = GlyphText<BitMapBackend<'a>>;

const SANS: &str = "sans-serif";

/// What can go wrong drawing a plot. Each variant displays its context (the file); the cause
/// follows as its source.
#[derive(Debug, Error)]
pub enum PlotError {
    /// plotters could not draw the image.
    #[error("drawing {}", path.display())]
    Draw {
        path: PathBuf,
        #[source]
        source: Box<dyn Error + Send + Sync>,
    },
    /// The image could not be encoded as PNG.
    #[error("drawing {}", path.display())]
    Encode {
        path: PathBuf,
        #[source]
        source: png::EncodingError,
    },
    /// The PNG file could not be written.
    #[error("{}", path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// The result of the drawing code (plotters' errors, whatever the backend).
pub(super) type DrawResult<T = ()> = Result<T, Box<dyn Error + Send + Sync>>;

pub(super) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(SANS, FontStyle::Normal, FONT).is_err() {
            panic!("the bundled DejaVu Sans font is not a valid TrueType font");
        }
    });
}

/// The bundled font at `size` px, black.
pub(super) fn font(size: u32) -> TextStyle<'static> {
    (SANS, size).into_font().color(&BLACK)
}

/// Render `draw` into an RGB buffer of `size` and write it as PNG to `path`, atomically.
pub(super) fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<Backend<'_>, Shift>) -> DrawResult,
) -> Result<(), PlotError> {
    register_font();
    let fail = |source: Box<dyn Error + Send + Sync>| PlotError::Draw {
        path: path.to_path_buf(),
        source,
    };
    let mut buf = vec![255u8; size.0 as usize * size.1 as usize * 3];
    {
        let root = GlyphText::new(BitMapBackend::with_buffer(&mut buf, size)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.into()))?;
        draw(&root).map_err(fail)?;
        root.present().map_err(|e| fail(e.into()))?;
    }
    let png = encode_png(&buf, size).map_err(|source| PlotError::Encode {
        path: path.to_path_buf(),
        source,
    })?;
    hsm_model::io::write_atomic(path, &png).map_err(|source| PlotError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Encode an RGB8 buffer as PNG.
pub fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Fast);
        let mut wr = enc.write_header()?;
        wr.write_image_data(rgb)?;
    }
    Ok(out)
}

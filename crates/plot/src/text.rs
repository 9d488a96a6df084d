//! Text with correct glyph spacing: a drawing backend that wraps another (the bitmap) and
//! draws every string itself with ab_glyph, everything else passing through.
//!
//! plotters 0.3.7's ab_glyph font places each glyph's rasterised outline at the pen position,
//! dropping the glyph's left side bearing (`px_bounds().min.x`), so narrow glyphs with a wide
//! bearing are drawn too far left: "188.9" read as "1 88.9", "12951" as "1 2951". Here each
//! glyph is positioned at the pen (advance plus kerning, as plotters' own layout measures the
//! string) and drawn at its outline's real bounds. Anchors, rotations and colours follow
//! plotters' default `draw_text`, so layouts do not move.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::prelude::DrawingBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// The bundled font (DejaVu Sans; licence in data/fonts/).
pub(super) static FONT: &[u8] = include_bytes!("../../../data/fonts/DejaVuSans.ttf");

/// `B` with its text drawn by [`draw_string`].
pub struct GlyphText<B> {
    inner: B,
    font: FontRef<'static>,
}

impl<B> GlyphText<B> {
    pub fn new(inner: B) -> Self {
        let font = FontRef::try_from_slice(FONT)
            .expect("the bundled DejaVu Sans font is a valid TrueType font");
        Self { inner, font }
    }
}

/// Draw `text` at `size` px with its layout box's top left at (0, 0): `pixel(x, y, coverage)`
/// for every covered pixel. The baseline lies at `size / 2` below the top, as in plotters.
pub fn draw_string(
    font: &FontRef<'_>,
    size: f32,
    text: &str,
    mut pixel: impl FnMut(i32, i32, f32),
) {
    let scaled = font.as_scaled(size);
    let mut pen = 0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(size, point(pen, 0.0));
        if let Some(outline) = scaled.outline_glyph(glyph) {
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, (size / 2.0 + b.min.y) as i32);
            outline.draw(|x, y, c| pixel(x0 + x as i32, y0 + y as i32, c));
        }
        pen += scaled.h_advance(id);
    }
}

impl<B: DrawingBackend> DrawingBackend for GlyphText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let mut pixels = Vec::new();
        draw_string(&self.font, style.size() as f32, text, |x, y, c| {
            pixels.push((x, y, c))
        });
        for (x, y, c) in pixels {
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let coverage = BackendColor {
                    alpha: color.alpha * c as f64,
                    rgb: color.rgb,
                };
                self.inner.draw_pixel((x, y), coverage)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Columns with ink of a string drawn at `size`.
    fn ink_columns(text: &str, size: f32) -> Vec<bool> {
        let font = FontRef::try_from_slice(FONT).unwrap();
        let mut cols = vec![false; 400];
        draw_string(&font, size, text, |x, _, c| {
            if c > 0.3 {
                cols[x as usize] = true;
            }
        });
        cols
    }

    #[test]
    fn glyphs_keep_their_side_bearings() {
        let font = FontRef::try_from_slice(FONT).unwrap();
        let size = 20.0;
        let scaled = font.as_scaled(size);
        let one = scaled.glyph_id('1');
        let (advance, bearing) = (scaled.h_advance(one), scaled.h_side_bearing(one));
        assert!(
            bearing > 1.5,
            "DejaVu's '1' has a wide left bearing: {bearing} px"
        );
        let first =
            |cols: &[bool], from: usize| from + cols[from..].iter().position(|&c| c).unwrap();
        let cols = ink_columns("11", size);
        // The first '1' starts after its bearing (plotters 0.3.7 drew it at 0), the second one
        // exactly one advance later.
        let a = first(&cols, 0);
        assert!(
            (a as f32 - bearing).abs() <= 1.0,
            "first '1' inked at {a} px, its bearing is {bearing} px"
        );
        let gap_start = a + cols[a..].iter().position(|&c| !c).unwrap();
        let b = first(&cols, gap_start);
        assert!(
            (b as f32 - (advance + bearing)).abs() <= 1.0,
            "second '1' at {b} px, expected {} px",
            advance + bearing
        );
    }
}

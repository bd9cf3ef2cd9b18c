//! Text in the PNG plots, placed glyph by glyph where the font says.
//!
//! plotters 0.3.7 draws text on its bitmap backend by rasterising each glyph at the
//! origin and blitting the coverage at the pen position truncated to a whole pixel, without
//! the glyph's left side bearing (`plotters/src/style/font/ab_glyph.rs`: the bitmap of
//! `px_bounds()` is drawn at `x_shift as i32`, its `min.x` dropped). Every glyph therefore
//! lands between its left bearing and one pixel too far left, by a different amount for
//! each letter: "heave" reads "he ave" and "clipped" "dipped" at small sizes. The SVG
//! output is not affected (the viewer lays the text out).
//!
//! [`TextFix`] wraps a backend and draws text itself: each glyph is outlined at its
//! fractional pen position x = Σ (advance + kerning) of the glyphs before it, so its
//! coverage starts at pen + left bearing with the sub-pixel offset in the anti-aliasing,
//! as a text renderer lays out a line. The vertical placement, the anchor and the rotation
//! are plotters' own (its default `draw_text`), so only the horizontal error changes.
//! Everything else is passed to the wrapped backend.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::prelude::DrawingBackend;
use plotters_backend::{
    text_anchor::{HPos, VPos},
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// Calls `put(x, y, coverage)` for every covered pixel of `text` at `size` px, x from the
/// start of the line and y from the top of plotters' layout box (the baseline at size/2,
/// as plotters places it).
pub fn rasterise(font: &FontRef<'_>, size: f64, text: &str, mut put: impl FnMut(i32, i32, f32)) {
    let scaled = font.as_scaled(size as f32);
    let mut pen = 0.0f32;
    let mut prev = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = prev {
            pen += scaled.kern(p, id);
        }
        prev = Some(id);
        let glyph = id.with_scale_and_position(scaled.scale(), point(pen, 0.0));
        if let Some(outline) = font.outline_glyph(glyph) {
            let b = outline.px_bounds();
            let (x0, y0) = (b.min.x as i32, (size as f32 / 2.0 + b.min.y) as i32);
            outline.draw(|x, y, c| put(x0 + x as i32, y0 + y as i32, c));
        }
        pen += scaled.h_advance(id);
    }
}

/// A drawing backend whose text is laid out by [`rasterise`] (module documentation).
pub struct TextFix<'f, B> {
    pub inner: B,
    pub font: &'f FontRef<'f>,
}

impl<B: DrawingBackend> DrawingBackend for TextFix<'_, B> {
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

    /// plotters' default `draw_text` (layout box, anchor, rotation, clipping to the
    /// canvas) with [`rasterise`] in place of the font's own glyph drawing.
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
        let mut result = Ok(());
        rasterise(self.font, style.size(), text, |x, y, a| {
            if result.is_err() {
                return;
            }
            let (x, y) = trans.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                let c = BackendColor {
                    alpha: color.alpha * f64::from(a.clamp(0.0, 1.0)),
                    rgb: color.rgb,
                };
                result = self.inner.draw_pixel((x, y), c);
            }
        });
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn font() -> &'static FontRef<'static> {
        super::super::plot::font_ref().expect("embedded font")
    }

    /// Coverage of `text` at `size` px as columns: Σ over rows, per x.
    fn columns(text: &str, draw: impl Fn(&str, &mut dyn FnMut(i32, i32, f32))) -> Vec<f64> {
        let mut cols = vec![0.0; 400];
        draw(text, &mut |x, _y, a| {
            if (0..400).contains(&x) {
                cols[x as usize] += f64::from(a);
            }
        });
        cols
    }

    /// The coverage-weighted centre of each ink run (columns separated by blank ones).
    fn stem_centres(cols: &[f64]) -> Vec<f64> {
        let mut out = Vec::new();
        let (mut m, mut mx) = (0.0, 0.0);
        for (x, &c) in cols.iter().enumerate() {
            if c > 1e-3 {
                m += c;
                mx += c * x as f64;
            } else if m > 0.0 {
                out.push(mx / m);
                m = 0.0;
                mx = 0.0;
            }
        }
        out
    }

    /// plotters' own placement (module documentation), for comparison: each glyph's
    /// coverage at the truncated pen position, its bearing dropped.
    fn plotters_placement(
        f: &FontRef<'_>,
        size: f64,
        text: &str,
        put: &mut dyn FnMut(i32, i32, f32),
    ) {
        let scaled = f.as_scaled(size as f32);
        let mut pen = 0.0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            if let Some(q) = f.outline_glyph(scaled.scaled_glyph(c)) {
                let b = q.px_bounds();
                let y0 = (size as f32 / 2.0 + b.min.y) as i32;
                let x0 = pen as i32;
                q.draw(|x, y, a| put(x0 + x as i32, y0 + y as i32, a));
            }
            pen += scaled.h_advance(id);
        }
    }

    /// The stems of "lil" (three vertical bars, one per glyph) land where the font's
    /// metrics put them: stem centre = pen + bounds centre, with the pen advanced by the
    /// font's advances and kerning; within 0.1 px at 13 px (the tick size). plotters'
    /// own placement misses by more than 0.3 px on the same string.
    #[test]
    fn glyphs_land_where_the_font_metrics_put_them() {
        let f = font();
        let size = 13.0;
        let text = "lil";
        let scaled = f.as_scaled(size as f32);
        let mut expected = Vec::new();
        let mut pen = 0.0f32;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                pen += scaled.kern(p, id);
            }
            prev = Some(id);
            let b = f.glyph_bounds(&id.with_scale_and_position(scaled.scale(), point(pen, 0.0)));
            expected.push(f64::from((b.min.x + b.max.x) / 2.0));
            pen += scaled.h_advance(id);
        }
        let ours = stem_centres(&columns(text, |t, put| rasterise(f, size, t, put)));
        let theirs = stem_centres(&columns(text, |t, put| plotters_placement(f, size, t, put)));
        assert_eq!(ours.len(), 3, "{ours:?}");
        let worst = |got: &[f64]| {
            got.iter()
                .zip(&expected)
                .map(|(g, e)| (g - e).abs())
                .fold(0.0, f64::max)
        };
        assert!(worst(&ours) < 0.1, "ours {ours:?} vs {expected:?}");
        assert!(worst(&theirs) > 0.3, "plotters {theirs:?} vs {expected:?}");
    }
}

//! Text on bitmaps, placed glyph by glyph at their own bearings.
//!
//! plotters 0.3.7 draws a bitmap's text through ab_glyph, but places each
//! glyph's coverage at the pen position without the glyph's left bearing
//! (`px_bounds().min.x`), and truncates the pen to whole pixels at every
//! glyph. Narrow glyphs with a wide bearing (`i`, `l`, `.`, `(`) then sit
//! to the left of where they belong, and words read "disturb ance",
//! "dampin g". [`Glyphs`] wraps a backend and draws its text itself: the same
//! layout box as plotters (advances and kerning, so alignment and the space
//! plotters reserves for labels do not move), each glyph at its fractional
//! pen position plus its bearing. SVG is not affected: its text is written
//! as text and shaped by the viewer.

use ab_glyph::{point, Font, FontRef, ScaleFont};
use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
    FontStyle as BackendFontStyle,
};

/// A backend whose text is drawn glyph by glyph at the glyphs' bearings
/// (see the module docs); everything else is the wrapped backend's.
pub struct Glyphs<B> {
    inner: B,
    regular: FontRef<'static>,
    bold: FontRef<'static>,
}

impl<B> Glyphs<B> {
    /// Wraps `inner`, drawing text in the shipped DejaVu Sans (the fonts
    /// [`super::register_fonts`] registers for plotters' layout).
    ///
    /// # Panics
    /// Never: the shipped fonts parse (a test draws with them).
    pub fn new(inner: B) -> Self {
        let parse = |b: &'static [u8]| FontRef::try_from_slice(b).expect("the shipped DejaVu font parses");
        Self {
            inner,
            regular: parse(dejavu::sans::regular()),
            bold: parse(dejavu::sans::bold()),
        }
    }
}

impl<B: DrawingBackend> DrawingBackend for Glyphs<B> {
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
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        // plotters' layout box for the vertical placement (the room it
        // reserves for labels); the width is the drawn face's (below).
        let ((min_x, min_y), (_, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let font = match style.style() {
            BackendFontStyle::Bold => &self.bold,
            _ => &self.regular,
        };
        let size = style.size() as f32;
        let scaled = font.as_scaled(size);
        // The width of the font drawn, not of plotters' box: plotters keeps
        // the regular face's metrics for a `FontDesc` made bold with
        // `.style(FontStyle::Bold)`, and DejaVu Sans Bold is about 13 %
        // wider, so a centred bold title sat right of the centre and ran
        // off the image. The advances and kerning are plotters' sum.
        let width = advance_width(&scaled, text) as i32;
        let height = max_y - min_y;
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
        let (w, h) = self.inner.get_size();
        // The baseline where plotters puts it (half the size below the top
        // of the box), the pen fractional.
        let baseline = size / 2.0;
        for (id, pen) in pens(&scaled, text) {
            let glyph = id.with_scale_and_position(size, point(pen, baseline));
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let (gx, gy) = (bounds.min.x as i32, bounds.min.y as i32);
            let mut result = Ok(());
            outline.draw(|x, y, coverage| {
                if result.is_err() || coverage <= 0.0 {
                    return;
                }
                let (x, y) = trans.transform(gx + x as i32 + dx - min_x, gy + y as i32 + dy - min_y);
                let (x, y) = (pos.0 + x, pos.1 + y);
                if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                    let c = BackendColor {
                        alpha: color.alpha * f64::from(coverage.min(1.0)),
                        rgb: color.rgb,
                    };
                    result = self.inner.draw_pixel((x, y), c);
                }
            });
            result?;
        }
        Ok(())
    }
}

/// Each glyph of `text` in `font` with its pen position: the advances and
/// the kerning between glyphs, as plotters lays a line out.
fn pens<'a, F: Font>(
    font: &'a ab_glyph::PxScaleFont<&F>,
    text: &'a str,
) -> impl Iterator<Item = (ab_glyph::GlyphId, f32)> + 'a {
    let mut prev = None;
    let mut pen = 0f32;
    text.chars().map(move |c| {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            pen += font.kern(p, id);
        }
        prev = Some(id);
        let at = pen;
        pen += font.h_advance(id);
        (id, at)
    })
}

/// The width of `text` in `font`: the last glyph's pen plus its advance.
fn advance_width<F: Font>(font: &ab_glyph::PxScaleFont<&F>, text: &str) -> f32 {
    pens(font, text)
        .last()
        .map_or(0.0, |(id, pen)| pen + font.h_advance(id))
}

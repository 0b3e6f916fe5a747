//! Text from the embedded Noto Sans Mono bitmaps (no system fonts): measuring, rasterising,
//! and drawing horizontally or rotated for a y-axis label. ASCII only; other characters are
//! drawn as '?'.

use noto_sans_mono_bitmap::{get_raster, get_raster_width, FontWeight, RasterHeight};

use super::canvas::{Canvas, Mask};
use super::figure::Rgb;

/// Stroke weight of a font.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Weight {
    /// Normal text.
    Regular,
    /// Titles.
    Bold,
}

/// Horizontal anchor of a text box.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HAlign {
    /// The box starts at x.
    Left,
    /// The box is centred on x.
    Center,
    /// The box ends at x.
    Right,
}

/// Vertical anchor of a text box (the box is the font's full line height).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// The box starts at y.
    Top,
    /// The box is centred on y.
    Middle,
    /// The box ends at y.
    Bottom,
}

/// A font: one of the embedded raster heights (16, 20 or 24 px), scaled up smoothly
/// (bilinear) for line heights above 24 px.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Font {
    weight: Weight,
    raster: RasterHeight,
    scale: f32,
}

impl Font {
    /// The font whose line height is closest to `line_height` pixels from below (at least
    /// 16 px, the smallest embedded size).
    pub fn new(weight: Weight, line_height: f32) -> Font {
        let h = if line_height.is_finite() {
            line_height
        } else {
            16.0
        };
        let (raster, scale) = if h >= 28.0 {
            (RasterHeight::Size24, h / 24.0)
        } else if h >= 24.0 {
            (RasterHeight::Size24, 1.0)
        } else if h >= 20.0 {
            (RasterHeight::Size20, 1.0)
        } else {
            (RasterHeight::Size16, 1.0)
        };
        Font {
            weight,
            raster,
            scale,
        }
    }

    fn noto_weight(&self) -> FontWeight {
        match self.weight {
            Weight::Regular => FontWeight::Regular,
            Weight::Bold => FontWeight::Bold,
        }
    }

    /// Height of a line of text in pixels.
    pub fn line_height(&self) -> f32 {
        (self.raster.val() as f32 * self.scale).round()
    }

    /// Width of `text` in pixels (every character advances by the same amount).
    pub fn text_width(&self, text: &str) -> f32 {
        let advance = get_raster_width(self.noto_weight(), self.raster) as f32 * self.scale;
        (text.chars().count() as f32 * advance).round()
    }

    /// `text` as a coverage mask of `text_width` x `line_height` pixels.
    pub fn rasterize(&self, text: &str) -> Mask {
        let weight = self.noto_weight();
        let gw = get_raster_width(weight, self.raster);
        let gh = self.raster.val();
        let chars: Vec<char> = text.chars().map(printable).collect();
        let mut base = Mask::new(gw * chars.len(), gh);
        for (i, &ch) in chars.iter().enumerate() {
            let Some(glyph) = get_raster(ch, weight, self.raster)
                .or_else(|| get_raster('?', weight, self.raster))
            else {
                continue;
            };
            for (y, row) in glyph.rows().enumerate() {
                for (x, &v) in row.iter().enumerate() {
                    base.coverage[y * base.width + i * gw + x] = v as f32 / 255.0;
                }
            }
        }
        if self.scale == 1.0 {
            base
        } else {
            let w = self.text_width(text) as usize;
            resample(&base, w, self.line_height() as usize)
        }
    }

    /// Draws `text` horizontally, anchored at (x, y).
    pub fn draw(
        &self,
        canvas: &mut Canvas,
        text: &str,
        x: f32,
        y: f32,
        anchor: (HAlign, VAlign),
        color: Rgb,
    ) {
        let mask = self.rasterize(text);
        let (w, h) = (mask.width as f32, mask.height as f32);
        let left = match anchor.0 {
            HAlign::Left => x,
            HAlign::Center => x - w / 2.0,
            HAlign::Right => x - w,
        };
        let top = match anchor.1 {
            VAlign::Top => y,
            VAlign::Middle => y - h / 2.0,
            VAlign::Bottom => y - h,
        };
        canvas.blit(&mask, left.round() as i64, top.round() as i64, color, 1.0);
    }

    /// Draws `text` rotated 90 degrees counter-clockwise (reading bottom to top), its
    /// reading direction centred on y and its line box centred on x.
    pub fn draw_vertical(&self, canvas: &mut Canvas, text: &str, x: f32, y: f32, color: Rgb) {
        let mask = self.rasterize(text).rotated_ccw();
        let left = x - mask.width as f32 / 2.0;
        let top = y - mask.height as f32 / 2.0;
        canvas.blit(&mask, left.round() as i64, top.round() as i64, color, 1.0);
    }
}

/// The character itself if the font has it (printable ASCII), else '?'.
fn printable(c: char) -> char {
    if c.is_ascii_graphic() || c == ' ' {
        c
    } else {
        '?'
    }
}

/// Bilinear resampling of `src` to `w` x `h` pixels (pixel centres mapped onto each other).
fn resample(src: &Mask, w: usize, h: usize) -> Mask {
    let mut out = Mask::new(w, h);
    if src.width == 0 || src.height == 0 {
        return out;
    }
    let sx = src.width as f32 / w.max(1) as f32;
    let sy = src.height as f32 / h.max(1) as f32;
    let at = |x: i64, y: i64| {
        let xc = x.clamp(0, src.width as i64 - 1) as usize;
        let yc = y.clamp(0, src.height as i64 - 1) as usize;
        src.coverage[yc * src.width + xc]
    };
    for y in 0..h {
        let fy = (y as f32 + 0.5) * sy - 0.5;
        let (y0, ty) = (fy.floor() as i64, fy - fy.floor());
        for x in 0..w {
            let fx = (x as f32 + 0.5) * sx - 0.5;
            let (x0, tx) = (fx.floor() as i64, fx - fx.floor());
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1, y0) * tx;
            let bottom = at(x0, y0 + 1) * (1.0 - tx) + at(x0 + 1, y0 + 1) * tx;
            out.coverage[y * w + x] = top * (1.0 - ty) + bottom * ty;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the crate's own raster width for the chosen size (mono font: n advances).
    #[test]
    fn width_is_chars_times_advance_and_sizes_are_picked() {
        let f = Font::new(Weight::Regular, 20.0);
        let adv = get_raster_width(FontWeight::Regular, RasterHeight::Size20) as f32;
        assert_eq!(f.line_height(), 20.0);
        assert_eq!(f.text_width("abc"), 3.0 * adv);
        assert_eq!(Font::new(Weight::Bold, 10.0).line_height(), 16.0);
        assert_eq!(Font::new(Weight::Bold, 48.0).line_height(), 48.0);
    }

    /// Oracle: '?' is drawn for non-ASCII input, so both strings give the same pixels.
    #[test]
    fn non_ascii_is_drawn_as_question_mark() {
        let f = Font::new(Weight::Regular, 16.0);
        assert_eq!(f.rasterize("a\u{3bb}b"), f.rasterize("a?b"));
        assert_eq!(f.text_width("\u{3bb}"), f.text_width("?"));
    }

    /// Oracle: a glyph has ink (a space has none), and scaling keeps the mask size stated by
    /// `text_width` x `line_height`.
    #[test]
    fn rasterized_text_has_ink_and_the_measured_size() {
        for h in [16.0, 20.0, 24.0, 36.0] {
            let f = Font::new(Weight::Regular, h);
            let m = f.rasterize("Hx");
            assert_eq!(
                (m.width as f32, m.height as f32),
                (f.text_width("Hx"), f.line_height())
            );
            assert!(m.coverage.iter().any(|&v| v > 0.9));
            assert!(f.rasterize("  ").coverage.iter().all(|&v| v == 0.0));
        }
    }
}

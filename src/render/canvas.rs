//! `Canvas`: an RGBA8 pixel buffer with anti-aliased drawing primitives and a clip rectangle.
//!
//! Coordinates are in pixels, x to the right and y down; pixel (i, j) covers the square
//! [i, i+1) x [j, j+1), so its centre is (i + 0.5, j + 0.5). Colours are blended in sRGB
//! space with straight (non-premultiplied) alpha.

use super::figure::Rgb;

/// A line segment between two points.
type Segment = ((f64, f64), (f64, f64));

/// An integer pixel rectangle `[x0, x1) x [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelRect {
    /// Left edge (inclusive).
    pub x0: i64,
    /// Top edge (inclusive).
    pub y0: i64,
    /// Right edge (exclusive).
    pub x1: i64,
    /// Bottom edge (exclusive).
    pub y1: i64,
}

/// A coverage mask (0 = transparent, 1 = opaque), e.g. rasterised text, blitted with a
/// colour by [`Canvas::blit`].
#[derive(Debug, Clone, PartialEq)]
pub struct Mask {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Row-major coverage, top row first.
    pub coverage: Vec<f32>,
}

impl Mask {
    /// An empty (fully transparent) mask.
    pub fn new(width: usize, height: usize) -> Mask {
        Mask {
            width,
            height,
            coverage: vec![0.0; width * height],
        }
    }

    /// The mask turned 90 degrees counter-clockwise (text then reads bottom to top).
    pub fn rotated_ccw(&self) -> Mask {
        let mut out = Mask::new(self.height, self.width);
        for y in 0..self.height {
            for x in 0..self.width {
                // Source (x, y) goes to column y, row (width - 1 - x).
                out.coverage[(self.width - 1 - x) * out.width + y] =
                    self.coverage[y * self.width + x];
            }
        }
        out
    }
}

/// An RGBA8 image with drawing primitives; everything drawn is limited to the clip rectangle.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    width: u32,
    height: u32,
    pixels: Vec<u8>,
    clip: PixelRect,
}

impl Canvas {
    /// An opaque canvas filled with `background`; a zero width or height is raised to 1.
    pub fn new(width: u32, height: u32, background: Rgb) -> Canvas {
        let (width, height) = (width.max(1), height.max(1));
        let pixels = [background.0, background.1, background.2, 255]
            .repeat(width as usize * height as usize);
        let clip = PixelRect {
            x0: 0,
            y0: 0,
            x1: width as i64,
            y1: height as i64,
        };
        Canvas {
            width,
            height,
            pixels,
            clip,
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGBA8 bytes, row-major, top row first.
    pub fn pixels(&self) -> &[u8] {
        &self.pixels
    }

    /// The RGBA value of pixel (x, y), or `None` outside the canvas.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        Some([
            self.pixels[i],
            self.pixels[i + 1],
            self.pixels[i + 2],
            self.pixels[i + 3],
        ])
    }

    /// Limits all later drawing to `clip` (intersected with the canvas); `None` = whole canvas.
    pub fn set_clip(&mut self, clip: Option<PixelRect>) {
        let full = PixelRect {
            x0: 0,
            y0: 0,
            x1: self.width as i64,
            y1: self.height as i64,
        };
        self.clip = match clip {
            Some(c) => PixelRect {
                x0: c.x0.clamp(0, full.x1),
                y0: c.y0.clamp(0, full.y1),
                x1: c.x1.clamp(0, full.x1),
                y1: c.y1.clamp(0, full.y1),
            },
            None => full,
        };
    }

    /// Blends `color` with opacity `alpha` (0..=1) over pixel (x, y) if it is inside the clip.
    pub fn blend(&mut self, x: i64, y: i64, color: Rgb, alpha: f32) {
        let c = self.clip;
        if x < c.x0 || x >= c.x1 || y < c.y0 || y >= c.y1 || alpha.is_nan() || alpha <= 0.0 {
            return;
        }
        let a = alpha.min(1.0);
        let i = 4 * (y as usize * self.width as usize + x as usize);
        let p = &mut self.pixels[i..i + 4];
        let da = p[3] as f32 / 255.0;
        let out_a = a + da * (1.0 - a);
        let mix = |s: u8, d: u8| {
            let v = (s as f32 * a + d as f32 * da * (1.0 - a)) / out_a;
            v.round().clamp(0.0, 255.0) as u8
        };
        p[0] = mix(color.0, p[0]);
        p[1] = mix(color.1, p[1]);
        p[2] = mix(color.2, p[2]);
        p[3] = (out_a * 255.0).round() as u8;
    }

    /// Fills the rectangle [x0, x1) x [y0, y1) (any corner order); partly covered edge
    /// pixels get fractional coverage, so integer coordinates give crisp edges.
    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, color: Rgb, alpha: f32) {
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        let c = self.clip;
        let xs = (xa.floor() as i64).max(c.x0);
        let xe = (xb.ceil() as i64).min(c.x1);
        let ys = (ya.floor() as i64).max(c.y0);
        let ye = (yb.ceil() as i64).min(c.y1);
        for py in ys..ye {
            let fy = overlap(ya, yb, py as f64);
            for px in xs..xe {
                let fx = overlap(xa, xb, px as f64);
                self.blend(px, py, color, alpha * (fx * fy) as f32);
            }
        }
    }

    /// A filled, anti-aliased disc of the given diameter centred at (cx, cy); discs smaller
    /// than one pixel are drawn as one-pixel discs with proportionally less opacity.
    pub fn dot(&mut self, cx: f64, cy: f64, diameter: f64, color: Rgb, alpha: f32) {
        if !(cx.is_finite() && cy.is_finite() && diameter > 0.0) {
            return;
        }
        let (r, fade) = if diameter < 1.0 {
            (0.5, diameter)
        } else {
            (diameter / 2.0, 1.0)
        };
        let c = self.clip;
        let xs = ((cx - r - 1.0).floor() as i64).max(c.x0);
        let xe = ((cx + r + 1.0).ceil() as i64).min(c.x1);
        let ys = ((cy - r - 1.0).floor() as i64).max(c.y0);
        let ye = ((cy + r + 1.0).ceil() as i64).min(c.y1);
        for py in ys..ye {
            for px in xs..xe {
                let d = ((px as f64 + 0.5 - cx).powi(2) + (py as f64 + 0.5 - cy).powi(2)).sqrt();
                let cov = (r + 0.5 - d).clamp(0.0, 1.0) * fade;
                self.blend(px, py, color, alpha * cov as f32);
            }
        }
    }

    /// An anti-aliased polyline of the given width through finite points, with round joins
    /// and caps; `dash = Some((on, off))` dashes it with that pattern (pixels along the line,
    /// continuing across vertices). Overlapping parts of one call are not blended twice.
    pub fn polyline(
        &mut self,
        points: &[(f64, f64)],
        width: f64,
        color: Rgb,
        alpha: f32,
        dash: Option<(f64, f64)>,
    ) {
        if points.len() < 2 || width.is_nan() || width <= 0.0 {
            return;
        }
        let (hw, fade) = if width < 1.0 {
            (0.5, width)
        } else {
            (width / 2.0, 1.0)
        };
        let pad = hw + 1.0;
        let c = self.clip;
        let view = (
            c.x0 as f64 - pad,
            c.y0 as f64 - pad,
            c.x1 as f64 + pad,
            c.y1 as f64 + pad,
        );
        let mut pieces = Vec::new();
        let mut phase = 0.0;
        for w in points.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
            if !len.is_finite() {
                continue;
            }
            match dash {
                None => pieces.push((a, b)),
                Some((on, off)) => dash_segment(a, b, len, on, off, &mut phase, &mut pieces),
            }
        }
        // Clip every piece to the visible window first: far-away coordinates then never
        // reach the per-pixel loops.
        let visible: Vec<_> = pieces
            .iter()
            .filter_map(|&(a, b)| clip_segment(a, b, view))
            .collect();
        if visible.is_empty() {
            return;
        }
        let bx0 = visible
            .iter()
            .map(|s| s.0 .0.min(s.1 .0))
            .fold(f64::INFINITY, f64::min);
        let by0 = visible
            .iter()
            .map(|s| s.0 .1.min(s.1 .1))
            .fold(f64::INFINITY, f64::min);
        let bx1 = visible
            .iter()
            .map(|s| s.0 .0.max(s.1 .0))
            .fold(f64::NEG_INFINITY, f64::max);
        let by1 = visible
            .iter()
            .map(|s| s.0 .1.max(s.1 .1))
            .fold(f64::NEG_INFINITY, f64::max);
        let mx0 = ((bx0 - pad).floor() as i64).max(c.x0);
        let my0 = ((by0 - pad).floor() as i64).max(c.y0);
        let mx1 = ((bx1 + pad).ceil() as i64).min(c.x1);
        let my1 = ((by1 + pad).ceil() as i64).min(c.y1);
        if mx1 <= mx0 || my1 <= my0 {
            return;
        }
        let mut mask = Mask::new((mx1 - mx0) as usize, (my1 - my0) as usize);
        for &(a, b) in &visible {
            stamp_capsule(&mut mask, (mx0, my0), a, b, hw);
        }
        for v in &mut mask.coverage {
            *v *= fade as f32;
        }
        self.blit(&mask, mx0, my0, color, alpha);
    }

    /// Blends `color` through `mask` with its top-left corner at pixel (x, y).
    pub fn blit(&mut self, mask: &Mask, x: i64, y: i64, color: Rgb, alpha: f32) {
        for my in 0..mask.height {
            for mx in 0..mask.width {
                let cov = mask.coverage[my * mask.width + mx];
                if cov > 0.0 {
                    self.blend(x + mx as i64, y + my as i64, color, alpha * cov);
                }
            }
        }
    }
}

/// Length of the overlap of [lo, hi) with the unit pixel [p, p + 1).
fn overlap(lo: f64, hi: f64, p: f64) -> f64 {
    (hi.min(p + 1.0) - lo.max(p)).clamp(0.0, 1.0)
}

/// Appends the "on" parts of segment a-b (length `len`) to `out`; `phase` is the position
/// in the on+off pattern at a and is advanced to b.
fn dash_segment(
    a: (f64, f64),
    b: (f64, f64),
    len: f64,
    on: f64,
    off: f64,
    phase: &mut f64,
    out: &mut Vec<Segment>,
) {
    let period = on + off;
    if !(on > 0.0 && off >= 0.0 && period.is_finite()) || len == 0.0 {
        out.push((a, b));
        return;
    }
    let at = |s: f64| (a.0 + (b.0 - a.0) * s / len, a.1 + (b.1 - a.1) * s / len);
    let mut s = 0.0;
    while s < len {
        let p = *phase % period;
        let step = if p < on { on - p } else { period - p }.min(len - s);
        if p < on {
            out.push((at(s), at(s + step)));
        }
        s += step;
        *phase = p + step;
    }
}

/// Liang-Barsky clipping of segment a-b to the window (x0, y0, x1, y1).
fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, y0, x1, y1): (f64, f64, f64, f64),
) -> Option<Segment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Raises `mask` (whose pixel (0, 0) is canvas pixel `origin`) to the coverage of the capsule
/// of half-width `hw` around segment a-b.
fn stamp_capsule(mask: &mut Mask, origin: (i64, i64), a: (f64, f64), b: (f64, f64), hw: f64) {
    let pad = hw + 1.0;
    let x0 = ((a.0.min(b.0) - pad).floor() as i64 - origin.0).max(0) as usize;
    let y0 = ((a.1.min(b.1) - pad).floor() as i64 - origin.1).max(0) as usize;
    let x1 = ((a.0.max(b.0) + pad).ceil() as i64 - origin.0).clamp(0, mask.width as i64) as usize;
    let y1 = ((a.1.max(b.1) + pad).ceil() as i64 - origin.1).clamp(0, mask.height as i64) as usize;
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    for my in y0..y1 {
        let py = (my as i64 + origin.1) as f64 + 0.5;
        for mx in x0..x1 {
            let px = (mx as i64 + origin.0) as f64 + 0.5;
            let t = if len2 > 0.0 {
                (((px - a.0) * dx + (py - a.1) * dy) / len2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let d = ((px - a.0 - t * dx).powi(2) + (py - a.1 - t * dy).powi(2)).sqrt();
            let cov = (hw + 0.5 - d).clamp(0.0, 1.0) as f32;
            let m = &mut mask.coverage[my * mask.width + mx];
            *m = m.max(cov);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: Rgb = Rgb(255, 255, 255);
    const BLACK: Rgb = Rgb(0, 0, 0);

    /// Oracle: straight-alpha "over" by hand: 0.5 * 0 + 0.5 * 255 = 127.5 -> 128.
    #[test]
    fn half_alpha_black_over_white_is_mid_grey() {
        let mut c = Canvas::new(2, 2, WHITE);
        c.blend(1, 0, BLACK, 0.5);
        assert_eq!(c.pixel(1, 0), Some([128, 128, 128, 255]));
        assert_eq!(c.pixel(0, 0), Some([255, 255, 255, 255]));
    }

    /// Oracle: geometry; a rectangle on integer edges covers exactly its pixels.
    #[test]
    fn integer_rect_is_crisp_and_clipped() {
        let mut c = Canvas::new(6, 6, WHITE);
        c.set_clip(Some(PixelRect {
            x0: 0,
            y0: 0,
            x1: 6,
            y1: 3,
        }));
        c.fill_rect(1.0, 1.0, 4.0, 5.0, BLACK, 1.0);
        for y in 0..6 {
            for x in 0..6 {
                let inside = (1..4).contains(&x) && (1..3).contains(&y);
                let v = c.pixel(x, y).unwrap()[0];
                assert_eq!(v, if inside { 0 } else { 255 }, "pixel ({x}, {y})");
            }
        }
    }

    /// Oracle: geometry; a 2 px horizontal line on y = 5 covers rows 4 and 5 fully and
    /// leaves rows 3 and 6 untouched; a dashed one has gaps.
    #[test]
    fn polyline_width_and_dashes() {
        let mut c = Canvas::new(40, 10, WHITE);
        c.polyline(&[(2.0, 5.0), (38.0, 5.0)], 2.0, BLACK, 1.0, None);
        assert_eq!(c.pixel(20, 4).unwrap()[0], 0);
        assert_eq!(c.pixel(20, 5).unwrap()[0], 0);
        assert_eq!(c.pixel(20, 3).unwrap()[0], 255);
        assert_eq!(c.pixel(20, 6).unwrap()[0], 255);
        let mut d = Canvas::new(40, 10, WHITE);
        d.polyline(
            &[(2.0, 5.0), (38.0, 5.0)],
            2.0,
            BLACK,
            1.0,
            Some((6.0, 6.0)),
        );
        let row: Vec<u8> = (0..40).map(|x| d.pixel(x, 5).unwrap()[0]).collect();
        // On [2, 8) and [14, 20) (plus 1 px round caps), off around x = 10.5.
        assert_eq!(row[4], 0);
        assert_eq!(row[16], 0);
        assert_eq!(row[11], 255);
    }

    /// Oracle: a point far outside the canvas must not hang or panic and the visible part
    /// of the line is still drawn (a 1 px line through pixel centres y = 5.5 fills row 5).
    #[test]
    fn polyline_with_far_away_points_is_clipped() {
        let mut c = Canvas::new(10, 10, WHITE);
        c.polyline(&[(-1e15, 5.5), (1e15, 5.5)], 1.0, BLACK, 1.0, None);
        assert_eq!(c.pixel(5, 5).unwrap()[0], 0);
        assert_eq!(c.pixel(5, 2).unwrap()[0], 255);
    }

    /// Oracle: rotating the 2x1 mask [a b] counter-clockwise gives the column [b; a].
    #[test]
    fn mask_rotation() {
        let m = Mask {
            width: 2,
            height: 1,
            coverage: vec![0.25, 0.75],
        };
        let r = m.rotated_ccw();
        assert_eq!((r.width, r.height), (1, 2));
        assert_eq!(r.coverage, vec![0.75, 0.25]);
    }
}

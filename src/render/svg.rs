//! `Svg`: the writer that every drawing step emits into. Coordinates are in pixels of the
//! PNG (x right, y down); the document's physical size comes from the page's dpi. Shapes,
//! text and gradients stay vectors; rasters are embedded PNGs drawn pixelated.

use std::fmt::Write;

use base64::Engine;

use super::figure::Rgb;
use super::font::{Font, HAlign, VAlign, Weight, FAMILY, SCRIPT_SCALE};
use super::markup::{spans, Script};

/// The pixel rectangle `[x0, x1) x [y0, y1)` that later drawing is clipped to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClipRect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

/// An SVG document being written.
#[derive(Debug, Clone)]
pub struct Svg {
    width: u32,
    height: u32,
    defs: String,
    body: String,
    ids: usize,
    clipped: bool,
}

/// `v` with at most two decimals and no trailing zeros (SVG numbers stay short).
fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// `text` with the XML special characters escaped.
pub fn escape(text: &str) -> String {
    let mut s = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => s.push_str("&amp;"),
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '"' => s.push_str("&quot;"),
            c if (c as u32) < 0x20 && c != '\t' => s.push(' '),
            c => s.push(c),
        }
    }
    s
}

/// ` fill-opacity="a"` (or nothing for opaque) with the given attribute name.
fn opacity(name: &str, alpha: f32) -> String {
    if alpha >= 1.0 {
        String::new()
    } else {
        format!(" {name}=\"{}\"", num(alpha.max(0.0) as f64))
    }
}

impl Svg {
    /// An empty `width` x `height` pixel document on a white background.
    pub fn new(width: u32, height: u32, background: Rgb) -> Svg {
        let mut s = Svg {
            width,
            height,
            defs: String::new(),
            body: String::new(),
            ids: 0,
            clipped: false,
        };
        s.fill_rect(0.0, 0.0, width as f64, height as f64, background, 1.0);
        s
    }

    fn id(&mut self, prefix: &str) -> String {
        self.ids += 1;
        format!("{prefix}{}", self.ids)
    }

    /// Clips later drawing to `clip` (`None`: no clip).
    pub fn set_clip(&mut self, clip: Option<ClipRect>) {
        if self.clipped {
            self.body.push_str("</g>\n");
            self.clipped = false;
        }
        if let Some(c) = clip {
            let id = self.id("clip");
            let _ = writeln!(
                self.defs,
                "<clipPath id=\"{id}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>",
                num(c.x0),
                num(c.y0),
                num((c.x1 - c.x0).max(0.0)),
                num((c.y1 - c.y0).max(0.0))
            );
            let _ = writeln!(self.body, "<g clip-path=\"url(#{id})\">");
            self.clipped = true;
        }
    }

    /// Fills the rectangle between the corners (x0, y0) and (x1, y1), in any order.
    pub fn fill_rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, color: Rgb, alpha: f32) {
        let (xa, xb) = (x0.min(x1), x0.max(x1));
        let (ya, yb) = (y0.min(y1), y0.max(y1));
        if !(xb - xa > 0.0 && yb - ya > 0.0 && (xb - xa).is_finite() && (yb - ya).is_finite()) {
            return;
        }
        let _ = writeln!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"{}/>",
            num(xa),
            num(ya),
            num(xb - xa),
            num(yb - ya),
            hex(color),
            opacity("fill-opacity", alpha)
        );
    }

    /// One dot of the given diameter centred at (cx, cy).
    pub fn dot(&mut self, cx: f64, cy: f64, diameter: f64, color: Rgb, alpha: f32) {
        self.dots(&[(cx, cy)], diameter, color, alpha);
    }

    /// Dots of the given diameter centred at `points` (non-finite points skipped), as one
    /// group.
    pub fn dots(&mut self, points: &[(f64, f64)], diameter: f64, color: Rgb, alpha: f32) {
        if !(diameter > 0.0 && diameter.is_finite()) {
            return;
        }
        let _ = write!(
            self.body,
            "<g fill=\"{}\"{}>",
            hex(color),
            opacity("fill-opacity", alpha)
        );
        let r = num(diameter / 2.0);
        for &(x, y) in points {
            if x.is_finite() && y.is_finite() && x.abs() < 1e7 && y.abs() < 1e7 {
                let _ = write!(
                    self.body,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"{r}\"/>",
                    num(x),
                    num(y)
                );
            }
        }
        self.body.push_str("</g>\n");
    }

    /// A polyline of the given width with round joins and caps; `dash = Some((on, off))`
    /// dashes it. Coordinates far outside the page are clamped (the plot clip hides them).
    pub fn polyline(
        &mut self,
        points: &[(f64, f64)],
        width: f64,
        color: Rgb,
        alpha: f32,
        dash: Option<(f64, f64)>,
    ) {
        if points.len() < 2 || !(width > 0.0 && width.is_finite()) {
            return;
        }
        let lim = 4.0 * (self.width.max(self.height) as f64 + 100.0);
        let mut d = String::with_capacity(points.len() * 14);
        for (i, &(x, y)) in points.iter().enumerate() {
            let (x, y) = (x.clamp(-lim, lim), y.clamp(-lim, lim));
            let _ = write!(d, "{}{} {}", if i == 0 { 'M' } else { 'L' }, num(x), num(y));
        }
        let dash = dash
            .filter(|(on, off)| *on > 0.0 && *off > 0.0)
            .map(|(on, off)| format!(" stroke-dasharray=\"{} {}\"", num(on), num(off)))
            .unwrap_or_default();
        let _ = writeln!(
            self.body,
            "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" \
             stroke-linejoin=\"round\" stroke-linecap=\"round\"{dash}{}/>",
            hex(color),
            num(width),
            opacity("stroke-opacity", alpha)
        );
    }

    /// `text` (with its markup) anchored at (x, y).
    pub fn text(
        &mut self,
        font: &Font,
        text: &str,
        x: f64,
        y: f64,
        anchor: (HAlign, VAlign),
        c: Rgb,
    ) {
        let base = font.baseline(y, anchor.1);
        self.text_element(font, text, x, base, anchor.0, c, "");
    }

    /// `text` rotated 90 degrees counter-clockwise (reading bottom to top), its reading
    /// direction centred on y and its line box centred on x.
    pub fn text_vertical(&mut self, font: &Font, text: &str, x: f64, y: f64, c: Rgb) {
        // Before the rotation about (x, y) the text runs along y, its line box centred there.
        let baseline = y + (font.ascent() - font.descent()) / 2.0;
        let rotate = format!(" transform=\"rotate(-90 {} {})\"", num(x), num(y));
        self.text_element(font, text, x, baseline, HAlign::Center, c, &rotate);
    }

    /// Writes one `<text>` with its spans (nothing for blank text).
    #[allow(clippy::too_many_arguments)]
    fn text_element(
        &mut self,
        font: &Font,
        text: &str,
        x: f64,
        baseline: f64,
        h: HAlign,
        c: Rgb,
        extra: &str,
    ) {
        let spans = spans(text);
        if spans.iter().all(|s| s.text.trim().is_empty()) || !x.is_finite() || !baseline.is_finite()
        {
            return;
        }
        let anchor = match h {
            HAlign::Left => "start",
            HAlign::Center => "middle",
            HAlign::Right => "end",
        };
        let weight = match font.weight {
            Weight::Regular => "",
            Weight::Bold => " font-weight=\"bold\"",
        };
        let _ = write!(
            self.body,
            "<text x=\"{}\" y=\"{}\" font-family=\"{FAMILY}\" font-size=\"{}\"{weight} \
             text-anchor=\"{anchor}\" fill=\"{}\" xml:space=\"preserve\"{extra}>",
            num(x),
            num(baseline),
            num(font.size),
            hex(c)
        );
        // Scripts move with dy, which every SVG reader supports; the last shift is undone
        // by the next span.
        let mut shift = 0.0;
        for s in &spans {
            let target = font.script_shift(s.script);
            let mut attrs = String::new();
            if target != shift {
                let _ = write!(attrs, " dy=\"{}\"", num(target - shift));
                shift = target;
            }
            if s.script != Script::Base {
                let _ = write!(attrs, " font-size=\"{}\"", num(font.size * SCRIPT_SCALE));
            }
            if s.italic {
                attrs.push_str(" font-style=\"italic\"");
            }
            if attrs.is_empty() {
                self.body.push_str(&escape(&s.text));
            } else {
                let _ = write!(self.body, "<tspan{attrs}>{}</tspan>", escape(&s.text));
            }
        }
        self.body.push_str("</text>\n");
    }

    /// An RGBA image of `w` x `h` pixels (row-major, top row first) stretched over the
    /// rectangle, drawn with nearest-neighbour sampling (one pixel per cell, no blur).
    #[allow(clippy::too_many_arguments)]
    pub fn image(&mut self, x: f64, y: f64, width: f64, height: f64, w: u32, h: u32, rgba: &[u8]) {
        if w == 0 || h == 0 || !(width > 0.0 && height > 0.0) {
            return;
        }
        let png = super::png_rgba(w, h, rgba, None, &[]);
        let data = base64::engine::general_purpose::STANDARD.encode(png);
        let _ = writeln!(
            self.body,
            "<image x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" preserveAspectRatio=\"none\" \
             image-rendering=\"optimizeSpeed\" style=\"image-rendering:pixelated\" \
             xlink:href=\"data:image/png;base64,{data}\"/>",
            num(x),
            num(y),
            num(width),
            num(height)
        );
    }

    /// A rectangle filled with a vertical gradient through `stops` ((position from the
    /// bottom in [0, 1], colour)).
    pub fn vertical_gradient(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, stops: &[(f64, Rgb)]) {
        let id = self.id("grad");
        let _ = write!(
            self.defs,
            "<linearGradient id=\"{id}\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">"
        );
        for &(t, c) in stops {
            let _ = write!(
                self.defs,
                "<stop offset=\"{}\" stop-color=\"{}\"/>",
                num(t.clamp(0.0, 1.0)),
                hex(c)
            );
        }
        self.defs.push_str("</linearGradient>\n");
        let _ = writeln!(
            self.body,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"url(#{id})\"/>",
            num(x0),
            num(y0),
            num(x1 - x0),
            num(y1 - y0)
        );
    }

    /// The document, `width_mm` x `height_mm` on paper with the pixel grid as its view box.
    pub fn finish(mut self, width_mm: f64, height_mm: f64, title: &str) -> String {
        self.set_clip(None);
        let mut out = String::with_capacity(self.body.len() + self.defs.len() + 512);
        let _ = writeln!(
            out,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" xmlns:xlink=\"http://www.w3.org/1999/xlink\" \
             version=\"1.1\" width=\"{}mm\" height=\"{}mm\" viewBox=\"0 0 {} {}\">",
            num_fine(width_mm),
            num_fine(height_mm),
            self.width,
            self.height
        );
        if !title.trim().is_empty() {
            let _ = writeln!(out, "<title>{}</title>", escape(title));
        }
        if !self.defs.is_empty() {
            let _ = write!(out, "<defs>\n{}</defs>\n", self.defs);
        }
        out.push_str(&self.body);
        out.push_str("</svg>\n");
        out
    }
}

/// `v` with four decimals (physical sizes must give back the exact pixel count).
fn num_fine(v: f64) -> String {
    let s = format!("{v:.4}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the XML escaping rules and the number format by hand.
    #[test]
    fn numbers_are_short_and_text_is_escaped() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(2.345), "2.35");
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}

//! Sizes that scale with the image ([`Style`]), pixel rectangles ([`Rect`]) and text cut to
//! a width ([`fit`]): what the layout and every drawn part (axes, layers, colour bars,
//! legends) share.

use super::figure::Rgb;
use super::font::{Font, Weight};
use super::svg::ClipRect;

/// A rectangle in pixel coordinates, `[x0, x1) x [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left.
    pub x0: f64,
    /// Top.
    pub y0: f64,
    /// Right.
    pub x1: f64,
    /// Bottom.
    pub y1: f64,
}

impl Rect {
    /// Width.
    pub fn w(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height.
    pub fn h(&self) -> f64 {
        self.y1 - self.y0
    }

    /// The rectangle as a clip region.
    pub fn clip(&self) -> ClipRect {
        ClipRect {
            x0: self.x0,
            y0: self.y0,
            x1: self.x1,
            y1: self.y1,
        }
    }
}

/// Sizes and colours for one image: text of the page's size, or about 2 % of the image's
/// geometric-mean side (at least 8 px), everything else in proportion to the text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Tick labels, legends.
    pub text: Font,
    /// Axis and colour-bar labels.
    pub label: Font,
    /// Panel titles.
    pub panel_title: Font,
    /// The figure title.
    pub title: Font,
    /// Line height of `text` in pixels: the unit of all spacing.
    pub em: f64,
    /// Size multiplier for line widths and dot sizes (1 for a ~1000 x 700 image).
    pub k: f64,
    /// Tick length.
    pub tick: f64,
    /// Frame and tick line width (whole pixels, for crisp axes).
    pub line: f64,
    /// Text colour.
    pub ink: Rgb,
    /// Frame and tick colour.
    pub axis: Rgb,
}

impl Style {
    /// The style for a `width` x `height` image with text of `font_px` pixels per em
    /// (`None`: scaled with the image).
    pub fn new(width: u32, height: u32, font_px: Option<f64>) -> Style {
        let auto = 0.017 * (width as f64 * height as f64).sqrt();
        let base = font_px
            .filter(|s| s.is_finite() && *s > 0.0)
            .unwrap_or(auto)
            .max(8.0);
        let text = Font::new(Weight::Regular, base);
        let em = text.line_height();
        let k = (em / 20.0).max(0.8);
        Style {
            text,
            label: Font::new(Weight::Regular, base * 1.1),
            panel_title: Font::new(Weight::Bold, base * 1.1),
            title: Font::new(Weight::Bold, base * 1.3),
            em,
            k,
            tick: (0.3 * em).round(),
            line: k.round().max(1.0),
            ink: Rgb(34, 34, 34),
            axis: Rgb(64, 64, 64),
        }
    }
}

/// `text` shortened with "..." so that it is at most `max_w` pixels wide in `font` (a math
/// span cut open is closed).
pub fn fit(font: &Font, text: &str, max_w: f64) -> String {
    if font.text_width(text) <= max_w {
        return text.to_string();
    }
    let chars: Vec<char> = text.chars().collect();
    let mut keep = chars.len();
    loop {
        let mut s: String = chars[..keep].iter().collect();
        // Close a math span that the cut left open, so the rest stays plain text.
        if s.matches('$').count() % 2 == 1 {
            s.push('$');
        }
        s.push_str("...");
        if keep == 0 || font.text_width(&s) <= max_w {
            return s;
        }
        keep -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: widths measured by the font itself; a cut inside "$...$" is closed, so the
    /// markup parser sees a complete math span and no literal "$" is drawn.
    #[test]
    fn fit_shortens_and_keeps_math_spans_closed() {
        let f = Font::new(Weight::Regular, 20.0);
        let text = "forcing frequency $Ω = ω/ω_0$ [-]";
        assert_eq!(fit(&f, text, 1e4), text);
        let max = f.text_width("forcing frequency $Ω$...");
        let cut = fit(&f, text, max);
        assert!(f.text_width(&cut) <= max, "{cut}");
        assert!(
            cut.ends_with("...") && cut.matches('$').count().is_multiple_of(2),
            "{cut}"
        );
    }
}

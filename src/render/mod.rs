//! Rendering: a [`Figure`] (what to draw, in data coordinates) becomes one SVG document
//! ([`svg`]), which is the single description of every output format: [`png`] rasterises it
//! (resvg, anti-aliased) and [`pdf`] converts it (svg2pdf, text kept as text), both with the
//! embedded font family only, so every machine draws the same figure; [`png_bytes`] encodes
//! the pixels as a PNG file with its resolution and text chunks.

mod axes;
mod colorbar;
pub mod colormap;
mod encode;
mod export;
mod figure;
pub mod font;
mod layers;
mod layout;
mod legend;
pub mod markup;
mod range;
mod style;
mod svg;
pub mod ticks;

pub use encode::{png_bytes, png_rgba};
pub use export::{pdf, png, Bitmap};
pub use figure::*;

use font::{HAlign, VAlign};
use layout::Side;
use legend::Legend;
use svg::Svg;

/// Background of every image.
pub const BACKGROUND: Rgb = Rgb(255, 255, 255);

/// Millimetres per inch.
pub const MM_PER_INCH: f64 = 25.4;

/// The output size of a figure: pixels (of the PNG, and the SVG's coordinate grid), the
/// resolution that gives them a physical size, and the text size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Page {
    /// Width in pixels (at least 1).
    pub width: u32,
    /// Height in pixels (at least 1).
    pub height: u32,
    /// Pixels per inch: the physical size is `width / dpi` inches.
    pub dpi: f64,
    /// Text size in points (1/72 inch); `None` scales it with the image (about 2 % of its
    /// geometric-mean side, for screen figures).
    pub font_pt: Option<f64>,
}

impl Page {
    /// A page of `width` x `height` pixels at 100 dpi with text scaled to the image.
    pub fn pixels(width: u32, height: u32) -> Page {
        Page {
            width,
            height,
            dpi: 100.0,
            font_pt: None,
        }
    }

    /// Width and height in millimetres.
    pub fn size_mm(&self) -> (f64, f64) {
        let mm = |px: u32| px.max(1) as f64 / self.dpi * MM_PER_INCH;
        (mm(self.width), mm(self.height))
    }

    /// Text size in pixels per em.
    pub fn font_px(&self) -> Option<f64> {
        self.font_pt.map(|pt| pt * self.dpi / 72.0)
    }
}

/// How rasters are embedded: at their own resolution (SVG and PDF), or averaged down to the
/// pixels they cover where they have more cells than that (PNG), so that no thin branch of
/// a fine histogram falls between the sampled pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rasters {
    /// One image pixel per cell.
    Native,
    /// At most one image pixel per output pixel, cells area-averaged.
    Device,
}

/// The figure as an SVG document: the title across the top (no band when it is empty),
/// then the panels on a grid of `fig.columns` columns, each with its frame, ticks, labels,
/// layers, legend and colour bar or category list. Text, line widths and dot sizes scale
/// with the text size (series sizes are pixels at about 1000 x 700 on screen). Never fails:
/// empty or non-finite data leave the plot empty, degenerate ranges are widened.
pub fn svg(fig: &Figure, page: &Page, rasters: Rasters) -> String {
    let (w, h) = (page.width.max(1), page.height.max(1));
    let mut doc = Svg::new(w, h, BACKGROUND);
    let plan = layout::plan(fig, w, h, page.font_px());
    let style = &plan.style;
    if let Some((x, y)) = plan.title_at {
        let text = style::fit(&style.title, &fig.title, w as f64 - 2.0 * style.em);
        let anchor = (HAlign::Center, VAlign::Middle);
        doc.text(&style.title, &text, x, y, anchor, style.ink);
    }
    for p in &plan.panels {
        layers::draw_layers(&mut doc, style, p, rasters);
        axes::draw_axes(&mut doc, style, p);
        if let Some(legend) = Legend::new(p.panel, style) {
            legend.draw(&mut doc, style, &p.plot, p.panel, (&p.tx, &p.ty));
        }
        match &p.side {
            Side::Bar(bar) => bar.draw(&mut doc, style, &p.plot),
            Side::Keys(keys) => keys.draw(&mut doc, style, &p.plot),
            Side::None => {}
        }
    }
    let (wmm, hmm) = page.size_mm();
    doc.finish(wmm, hmm, &markup::plain(&fig.title))
}

/// The figure drawn into pixels (the PNG's content).
///
/// # Errors
/// [`crate::Error::Render`] if the SVG could not be read back (a bug, not bad input).
pub fn draw(fig: &Figure, page: &Page) -> crate::Result<Bitmap> {
    png(&svg(fig, page, Rasters::Device), page)
}

//! The SVG of a figure read back (usvg, with the embedded fonts only) and turned into
//! pixels (resvg/tiny-skia) or a PDF page (svg2pdf, fonts embedded as subsets and text
//! kept as text).

use super::font;
use super::Page;
use crate::{Error, Result};

/// usvg's CSS pixels per inch: the SVG's millimetre size is read at this resolution.
const SVG_DPI: f32 = 96.0;

/// RGBA8 pixels, row-major, top row first (opaque: figures have a white background).
#[derive(Debug, Clone, PartialEq)]
pub struct Bitmap {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Bitmap {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The RGBA8 bytes.
    pub fn pixels(&self) -> &[u8] {
        &self.rgba
    }

    /// The RGBA value of pixel (x, y), or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        self.rgba[i..i + 4].try_into().ok()
    }
}

/// The SVG text parsed into a usvg tree with the embedded font family.
fn tree(svg: &str) -> Result<usvg::Tree> {
    let options = usvg::Options {
        dpi: SVG_DPI,
        font_family: font::FAMILY.to_string(),
        fontdb: font::database(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &options).map_err(|e| Error::Render(format!("SVG: {e}")))
}

/// The SVG drawn at the page's pixel size.
///
/// # Errors
/// [`Error::Render`] if the SVG does not parse (the renderer wrote a bad document).
pub fn png(svg: &str, page: &Page) -> Result<Bitmap> {
    let (w, h) = (page.width.max(1), page.height.max(1));
    let tree = tree(svg)?;
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| Error::Render(format!("no {w} x {h} pixel buffer")))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    let size = tree.size();
    let scale =
        resvg::tiny_skia::Transform::from_scale(w as f32 / size.width(), h as f32 / size.height());
    resvg::render(&tree, scale, &mut pixmap.as_mut());
    // The white fill makes every pixel opaque, where premultiplied equals straight alpha.
    Ok(Bitmap {
        width: w,
        height: h,
        rgba: pixmap.take(),
    })
}

/// The SVG as a one-page PDF of its physical size.
///
/// # Errors
/// [`Error::Render`] if the SVG does not parse or svg2pdf fails.
pub fn pdf(svg: &str) -> Result<Vec<u8>> {
    let tree = tree(svg)?;
    let page = svg2pdf::PageOptions { dpi: SVG_DPI };
    svg2pdf::to_pdf(&tree, svg2pdf::ConversionOptions::default(), page)
        .map_err(|e| Error::Render(format!("PDF: {e}")))
}

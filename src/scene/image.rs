//! The `[image]` table: output formats, size in pixels or on paper, resolution, text size,
//! a journal style preset and the colour map, resolved into the [`Page`] a figure is
//! drawn on.

use crate::error::{Error, Result};
use crate::model::check_range;
use crate::render::{Colormap, Page, MM_PER_INCH};
use serde::{Deserialize, Serialize};

/// An output file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// Anti-aliased raster image with its resolution (pHYs) and the scene as text chunks.
    Png,
    /// Vector image (text as text, dense layers as embedded pixel-exact rasters).
    Svg,
    /// One-page vector PDF of the figure's physical size (text as text).
    Pdf,
}

impl Format {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
            Format::Pdf => "pdf",
        }
    }
}

/// A preset of size, resolution and text size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Style {
    /// 1600 x 1000 pixels at 100 dpi, text scaled with the image.
    #[default]
    Screen,
    /// A one-column journal figure: 85 x 60 mm at 600 dpi, 8 pt text.
    OneColumn,
    /// A two-column (full-width) journal figure: 174 x 100 mm at 600 dpi, 8 pt text.
    TwoColumn,
}

/// (width mm, height mm, dpi, font pt) of a journal preset.
type Paper = (f64, f64, f64, f64);

impl Style {
    fn paper(self) -> Option<Paper> {
        match self {
            Style::Screen => None,
            Style::OneColumn => Some((85.0, 60.0, 600.0, 8.0)),
            Style::TwoColumn => Some((174.0, 100.0, 600.0, 8.0)),
        }
    }
}

/// The colour map of a figure's continuous rasters (densities, exponents, margins).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ColormapName {
    /// White to black, denser is darker (the default of bifurcation diagrams).
    Greys,
    /// Dark blue to yellow.
    Viridis,
    /// Black through red to pale yellow.
    Inferno,
    /// Blue-white-red, for signed values centred on zero.
    Diverging,
}

impl ColormapName {
    /// The map it names.
    pub fn map(self) -> Colormap {
        match self {
            ColormapName::Greys => Colormap::Greys,
            ColormapName::Viridis => Colormap::Viridis,
            ColormapName::Inferno => Colormap::Inferno,
            ColormapName::Diverging => Colormap::Diverging,
        }
    }
}

/// `[image]` as written: every field optional.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageFile {
    /// Files to write (default `["png"]`).
    pub formats: Option<Vec<Format>>,
    /// Preset of size, dpi and text size (default "screen").
    pub style: Option<Style>,
    /// Width in pixels.
    pub width: Option<u32>,
    /// Height in pixels.
    pub height: Option<u32>,
    /// Width on paper in millimetres (pixels = width_mm / 25.4 * dpi).
    pub width_mm: Option<f64>,
    /// Height on paper in millimetres.
    pub height_mm: Option<f64>,
    /// Width on paper in inches.
    pub width_in: Option<f64>,
    /// Height on paper in inches.
    pub height_in: Option<f64>,
    /// Pixels per inch.
    pub dpi: Option<f64>,
    /// Text size in points.
    pub font_size: Option<f64>,
    /// Colour map of continuous rasters (default: each kind's own).
    pub colormap: Option<ColormapName>,
}

/// `[image]` resolved: the pixel size, resolution, text size, formats and colour map.
/// Serialised into resolved scenes, where it reads back to the same page.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Image {
    /// Files to write, without repeats.
    pub formats: Vec<Format>,
    /// The preset the other values started from.
    pub style: Style,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels per inch.
    pub dpi: f64,
    /// Text size in points (`None`: scaled with the image).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub font_size: Option<f64>,
    /// Colour map of continuous rasters (`None`: each kind's own).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub colormap: Option<ColormapName>,
}

impl Default for Image {
    fn default() -> Self {
        ImageFile::default()
            .resolve()
            .expect("the default image is valid")
    }
}

/// Pixels for a side given in pixels, millimetres or inches (at most one of them), else the
/// preset's millimetres, else `screen` pixels. Errors name the field.
fn side(
    name: &str,
    px: Option<u32>,
    mm: Option<f64>,
    inch: Option<f64>,
    preset_mm: Option<f64>,
    screen: u32,
    dpi: f64,
) -> Result<u32> {
    let (lo, hi) = if name == "width" {
        (160.0, 8000.0)
    } else {
        (120.0, 8000.0)
    };
    let given = [px.is_some(), mm.is_some(), inch.is_some()];
    if given.iter().filter(|&&g| g).count() > 1 {
        return Err(Error::invalid(
            format!("image.{name}"),
            format!("give one of image.{name} (pixels), image.{name}_mm or image.{name}_in"),
        ));
    }
    let from_paper = |field: String, inches: f64| -> Result<u32> {
        let pixels = (inches * dpi).round();
        if !(lo..=hi).contains(&pixels) {
            return Err(Error::OutOfRange {
                field,
                value: crate::number::shortest(
                    (inches * MM_PER_INCH * 1e3).round() / 1e3,
                    1e-3..1e6,
                ) + " mm",
                allowed: format!(
                    "{lo} to {hi} pixels at image.dpi = {} (here {pixels} pixels)",
                    crate::number::shortest(dpi, 1e-3..1e6)
                ),
            });
        }
        Ok(pixels as u32)
    };
    if let Some(px) = px {
        check_range(&format!("image.{name}"), px as f64, lo, hi)?;
        return Ok(px);
    }
    if let Some(mm) = mm {
        check_range(&format!("image.{name}_mm"), mm, 10.0, 2000.0)?;
        return from_paper(format!("image.{name}_mm"), mm / MM_PER_INCH);
    }
    if let Some(inch) = inch {
        check_range(&format!("image.{name}_in"), inch, 0.4, 80.0)?;
        return from_paper(format!("image.{name}_in"), inch);
    }
    match preset_mm {
        Some(mm) => from_paper(format!("image.{name}_mm"), mm / MM_PER_INCH),
        None => Ok(screen),
    }
}

impl ImageFile {
    /// The resolved image; errors name the field and its allowed range.
    pub fn resolve(&self) -> Result<Image> {
        let style = self.style.unwrap_or_default();
        let paper = style.paper();
        let dpi = self.dpi.or(paper.map(|p| p.2)).unwrap_or(100.0);
        check_range("image.dpi", dpi, 30.0, 2400.0)?;
        let width = side(
            "width",
            self.width,
            self.width_mm,
            self.width_in,
            paper.map(|p| p.0),
            1600,
            dpi,
        )?;
        let height = side(
            "height",
            self.height,
            self.height_mm,
            self.height_in,
            paper.map(|p| p.1),
            1000,
            dpi,
        )?;
        let font_size = self.font_size.or(paper.map(|p| p.3));
        if let Some(pt) = font_size {
            check_range("image.font_size", pt, 4.0, 72.0)?;
        }
        let mut formats: Vec<Format> = Vec::new();
        for f in self.formats.clone().unwrap_or_else(|| vec![Format::Png]) {
            if !formats.contains(&f) {
                formats.push(f);
            }
        }
        if formats.is_empty() {
            return Err(Error::invalid(
                "image.formats",
                "list at least one of \"png\", \"svg\", \"pdf\"",
            ));
        }
        Ok(Image {
            formats,
            style,
            width,
            height,
            dpi,
            font_size,
            colormap: self.colormap,
        })
    }
}

impl Image {
    /// The page the figure is drawn on.
    pub fn page(&self) -> Page {
        Page {
            width: self.width,
            height: self.height,
            dpi: self.dpi,
            font_pt: self.font_size,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn image(text: &str) -> Result<Image> {
        toml::from_str::<ImageFile>(text).unwrap().resolve()
    }

    /// Oracle: 85 mm = 3.3465 in and 60 mm = 2.3622 in; at 600 dpi that is 2007.9 and
    /// 1417.3 pixels, rounded 2008 x 1417.
    #[test]
    fn paper_sizes_give_pixels_at_the_dpi() {
        let i = image("width_mm = 85\nheight_mm = 60\ndpi = 600").unwrap();
        assert_eq!((i.width, i.height), (2008, 1417));
        let p = image("style = 'one-column'").unwrap();
        assert_eq!(
            (p.width, p.height, p.dpi, p.font_size),
            (2008, 1417, 600.0, Some(8.0))
        );
        // Explicit fields win over the preset; pixel sizes are still accepted.
        let q = image("style = 'one-column'\nwidth = 1000\ndpi = 300\nfont_size = 9").unwrap();
        assert_eq!((q.width, q.height, q.font_size), (1000, 709, Some(9.0)));
        let s = image("width_in = 3.5\nheight_in = 2.5\ndpi = 200").unwrap();
        assert_eq!((s.width, s.height), (700, 500));
        assert_eq!(Image::default().formats, vec![Format::Png]);
        assert_eq!(
            (Image::default().width, Image::default().height),
            (1600, 1000)
        );
    }

    /// Oracle: the rules of `side` and the ranges of the fields.
    #[test]
    fn bad_sizes_name_the_field() {
        let e = image("width = 800\nwidth_mm = 80").unwrap_err().to_string();
        assert!(e.starts_with("image.width:"), "{e}");
        let e = image("width_mm = 500\ndpi = 600").unwrap_err().to_string();
        assert!(
            e.starts_with("image.width_mm = 500 mm is out of range"),
            "{e}"
        );
        let e = image("dpi = 0").unwrap_err().to_string();
        assert!(e.starts_with("image.dpi"), "{e}");
        let e = image("formats = []").unwrap_err().to_string();
        assert!(e.starts_with("image.formats"), "{e}");
        let i = image("formats = ['pdf', 'png', 'pdf']").unwrap();
        assert_eq!(i.formats, vec![Format::Pdf, Format::Png]);
    }

    /// Oracle: a resolved image written as TOML reads back to the same image.
    #[test]
    fn resolved_image_reads_back_to_itself() {
        let i = image("style = 'two-column'\nformats = ['svg']\ncolormap = 'viridis'").unwrap();
        let text = toml::to_string(&i).unwrap();
        assert_eq!(image(&text).unwrap(), i);
    }
}

//! The embedded font family (DejaVu Sans regular, oblique and bold, vendored under
//! `src/render/fonts/` with its licence): the font database the SVG is laid out with (no
//! system fonts, so every machine draws the same glyphs), and text measurement for the
//! layout, including the sub- and superscripts of [`markup`](super::markup).

use std::sync::{Arc, OnceLock};

use super::markup::{spans, Script};

/// The family name written into the SVG.
pub const FAMILY: &str = "DejaVu Sans";

const REGULAR: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");
const ITALIC: &[u8] = include_bytes!("fonts/DejaVuSans-Oblique.ttf");
const BOLD: &[u8] = include_bytes!("fonts/DejaVuSans-Bold.ttf");

/// Size of sub- and superscripts relative to the text.
pub const SCRIPT_SCALE: f64 = 0.7;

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

/// Vertical anchor of a text box (the box is the font's line height).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// The box starts at y.
    Top,
    /// The box is centred on y.
    Middle,
    /// The box ends at y.
    Bottom,
}

/// A font of the embedded family at a size in pixels per em.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Font {
    /// Regular or bold.
    pub weight: Weight,
    /// Pixels per em (the SVG `font-size`).
    pub size: f64,
}

/// The three parsed faces: regular, italic, bold.
struct Faces([ttf_parser::Face<'static>; 3]);

fn faces() -> &'static Faces {
    static FACES: OnceLock<Faces> = OnceLock::new();
    FACES.get_or_init(|| {
        let parse = |b: &'static [u8]| ttf_parser::Face::parse(b, 0).expect("embedded font");
        Faces([parse(REGULAR), parse(ITALIC), parse(BOLD)])
    })
}

/// The font database holding exactly the embedded family, for laying out the SVG.
pub fn database() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        for font in [REGULAR, ITALIC, BOLD] {
            db.load_font_data(font.to_vec());
        }
        db.set_sans_serif_family(FAMILY);
        Arc::new(db)
    })
    .clone()
}

impl Font {
    /// The font of `weight` at `size` pixels per em (non-finite or tiny sizes become 1 px).
    pub fn new(weight: Weight, size: f64) -> Font {
        let size = if size.is_finite() { size.max(1.0) } else { 1.0 };
        Font { weight, size }
    }

    fn face(&self, italic: bool) -> &'static ttf_parser::Face<'static> {
        let f = &faces().0;
        match (self.weight, italic) {
            (Weight::Bold, _) => &f[2],
            (Weight::Regular, true) => &f[1],
            (Weight::Regular, false) => &f[0],
        }
    }

    fn em_units(&self) -> f64 {
        self.face(false).units_per_em() as f64
    }

    /// Distance from the baseline up to the top of the line box, in pixels.
    pub fn ascent(&self) -> f64 {
        self.face(false).ascender() as f64 / self.em_units() * self.size
    }

    /// Distance from the baseline down to the bottom of the line box, in pixels.
    pub fn descent(&self) -> f64 {
        -(self.face(false).descender() as f64) / self.em_units() * self.size
    }

    /// Height of a line of text in pixels.
    pub fn line_height(&self) -> f64 {
        self.ascent() + self.descent()
    }

    /// Width of `text` (with its markup applied) in pixels: the sum of the glyph advances.
    pub fn text_width(&self, text: &str) -> f64 {
        spans(text)
            .iter()
            .map(|s| {
                let face = self.face(s.italic);
                let scale = match s.script {
                    Script::Base => 1.0,
                    Script::Sub | Script::Super => SCRIPT_SCALE,
                };
                let units: f64 = s
                    .text
                    .chars()
                    .map(|c| {
                        let g = face.glyph_index(c).unwrap_or(ttf_parser::GlyphId(0));
                        face.glyph_hor_advance(g).unwrap_or(0) as f64
                    })
                    .sum();
                units / self.em_units() * self.size * scale
            })
            .sum()
    }

    /// The baseline of a line box anchored at `y` by `v`.
    pub fn baseline(&self, y: f64, v: VAlign) -> f64 {
        match v {
            VAlign::Top => y + self.ascent(),
            VAlign::Middle => y + (self.ascent() - self.descent()) / 2.0,
            VAlign::Bottom => y - self.descent(),
        }
    }

    /// How far sub- (positive, down) and superscripts (negative, up) move from the baseline.
    pub fn script_shift(&self, script: Script) -> f64 {
        match script {
            Script::Base => 0.0,
            Script::Sub => 0.2 * self.size,
            Script::Super => -0.38 * self.size,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: DejaVu Sans metrics from its tables (2048 units per em, advance of 'M' is
    /// 1767 units, hhea ascender 1901 and descender -483); a proportional font makes "iii"
    /// narrower than "MMM"; a subscript is drawn at 70 % size.
    #[test]
    fn widths_follow_the_font_tables() {
        let f = Font::new(Weight::Regular, 20.48);
        assert!((f.text_width("M") - 17.67).abs() < 1e-9);
        assert!((f.line_height() - (1901.0 + 483.0) / 100.0).abs() < 1e-9);
        assert!(f.text_width("iii") < 0.5 * f.text_width("MMM"));
        let sub = f.text_width("$k_p$") - Font::new(Weight::Regular, 20.48).text_width("$k$");
        let plain_p = f.text_width("$p$");
        assert!(
            (sub - SCRIPT_SCALE * plain_p).abs() < 1e-9,
            "{sub} {plain_p}"
        );
    }

    /// Oracle: the family covers the Greek and symbol characters the labels use (a missing
    /// glyph would map to glyph 0, .notdef), in every face.
    #[test]
    fn greek_and_symbols_have_glyphs_in_every_face() {
        for face in &faces().0 {
            for c in "ΩωλκΔ±×·−²³μ°≈≤≥".chars() {
                assert!(face.glyph_index(c).is_some_and(|g| g.0 != 0), "{c}");
            }
        }
    }

    /// Oracle: the database holds the three embedded faces and nothing else.
    #[test]
    fn database_holds_only_the_embedded_family() {
        let db = database();
        assert_eq!(db.len(), 3);
        assert!(db
            .faces()
            .all(|f| f.families.iter().any(|(n, _)| n == FAMILY)));
    }
}

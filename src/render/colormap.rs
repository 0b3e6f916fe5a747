//! Colour maps: greys (even steps of CIE lightness), viridis and inferno (sequential),
//! CET-D1 (diverging blue-white-red), the Okabe-Ito categorical palette (distinct with
//! every common colour-vision deficiency), the no-data colour, and value-to-colour scales.
//!
//! The sequential and diverging maps are tables of 33 anchors taken from the published
//! 256-entry tables (index, sRGB), linearly interpolated in sRGB; the largest deviation from
//! the full table is under 5/255 per channel (measured against the 256 entries).

use super::figure::{Colormap, Rgb, Scale};

/// Colour of "no data" cells (NaN, e.g. diverged runs): light grey, distinct from every map's
/// colours (the diverging map's centre is near-white, lighter than this).
pub const NODATA: Rgb = Rgb(200, 200, 200);

/// Okabe & Ito (2008), "Color Universal Design": blue, vermillion, bluish green, orange,
/// sky blue, reddish purple, yellow, black; the categorical palette.
pub const CATEGORICAL: [Rgb; 8] = [
    Rgb(0, 114, 178),
    Rgb(213, 94, 0),
    Rgb(0, 158, 115),
    Rgb(230, 159, 0),
    Rgb(86, 180, 233),
    Rgb(204, 121, 167),
    Rgb(240, 228, 66),
    Rgb(0, 0, 0),
];

/// CIE L* of the greys map at its two ends (t = 0 and t = 1).
const GREYS_LIGHTNESS: (f64, f64) = (92.0, 5.0);

/// The sRGB grey of CIE lightness `l` (0..100), by the CIE L* and sRGB transfer formulas.
fn grey_of_lightness(l: f64) -> Rgb {
    let f = (l + 16.0) / 116.0;
    let y = if l > 8.0 { f * f * f } else { l / 903.3 };
    let v = if y <= 0.003_130_8 {
        12.92 * y
    } else {
        1.055 * y.powf(1.0 / 2.4) - 0.055
    };
    let g = (v * 255.0).round().clamp(0.0, 255.0) as u8;
    Rgb(g, g, g)
}

/// The i-th colour of the categorical palette (cycling after eight).
pub fn palette(i: usize) -> Rgb {
    CATEGORICAL[i % CATEGORICAL.len()]
}

/// (index in the 256-entry table, sRGB) pairs.
type Anchors = [(u8, [u8; 3]); 33];

impl Colormap {
    /// The colour at `t` in [0, 1] (clamped; NaN gives the no-data colour).
    pub fn sample(self, t: f64) -> Rgb {
        if t.is_nan() {
            return NODATA;
        }
        let table = match self {
            Colormap::Greys => {
                let (a, b) = GREYS_LIGHTNESS;
                return grey_of_lightness(a + (b - a) * t.clamp(0.0, 1.0));
            }
            Colormap::Viridis => &VIRIDIS,
            Colormap::Inferno => &INFERNO,
            Colormap::Diverging => &CET_D1,
        };
        let x = t.clamp(0.0, 1.0) * 255.0;
        let j = table
            .partition_point(|a| (a.0 as f64) <= x)
            .clamp(1, table.len() - 1);
        let ((i0, c0), (i1, c1)) = (table[j - 1], table[j]);
        let f = (x - i0 as f64) / (i1 as f64 - i0 as f64);
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
        Rgb(mix(c0[0], c1[0]), mix(c0[1], c1[1]), mix(c0[2], c1[2]))
    }
}

impl Scale {
    /// Position of `v` on the colour bar in [0, 1] (clamped) for Linear and Log scales;
    /// `None` for values a Log scale cannot show (<= 0), NaN, and categorical scales.
    /// A degenerate scale (lo == hi) puts every value at 0.5.
    pub fn position(&self, v: f64) -> Option<f64> {
        let (a, b, x) = match *self {
            Scale::Linear { lo, hi } => (lo, hi, v),
            Scale::Log { lo, hi } if v > 0.0 && lo > 0.0 && hi > 0.0 => {
                (lo.log10(), hi.log10(), v.log10())
            }
            _ => return None,
        };
        if x.is_nan() {
            return None;
        }
        Some(if b == a {
            0.5
        } else {
            ((x - a) / (b - a)).clamp(0.0, 1.0)
        })
    }

    /// The colour of a raster value: NaN -> the no-data colour; `None` = not drawn
    /// (background), for Log values <= 0 and categories outside 0..labels.len().
    pub fn color(&self, map: Colormap, v: f64) -> Option<Rgb> {
        if v.is_nan() {
            return Some(NODATA);
        }
        match self {
            Scale::Categorical { labels, colors } => {
                let i = v.round();
                (i >= 0.0 && i < labels.len() as f64).then(|| {
                    let i = i as usize;
                    colors.get(i).copied().unwrap_or_else(|| palette(i))
                })
            }
            _ => self.position(v).map(|t| map.sample(t)),
        }
    }
}

/// matplotlib `viridis` (van der Walt & Smith 2015), every 8th of its 256 entries.
const VIRIDIS: Anchors = [
    (0, [68, 1, 84]),
    (8, [71, 13, 96]),
    (16, [72, 24, 106]),
    (24, [72, 35, 116]),
    (32, [71, 45, 123]),
    (40, [69, 55, 129]),
    (48, [66, 64, 134]),
    (56, [62, 73, 137]),
    (64, [59, 82, 139]),
    (72, [55, 91, 141]),
    (80, [51, 99, 141]),
    (88, [47, 107, 142]),
    (96, [44, 114, 142]),
    (104, [41, 122, 142]),
    (112, [38, 130, 142]),
    (120, [35, 137, 142]),
    (128, [33, 145, 140]),
    (135, [31, 151, 139]),
    (143, [31, 159, 136]),
    (151, [33, 166, 133]),
    (159, [39, 173, 129]),
    (167, [49, 181, 123]),
    (175, [61, 188, 116]),
    (183, [76, 194, 108]),
    (191, [92, 200, 99]),
    (199, [110, 206, 88]),
    (207, [129, 211, 77]),
    (215, [149, 216, 64]),
    (223, [170, 220, 50]),
    (231, [192, 223, 37]),
    (239, [213, 226, 26]),
    (247, [234, 229, 26]),
    (255, [253, 231, 37]),
];
/// matplotlib `inferno` (van der Walt & Smith 2015), every 8th of its 256 entries.
const INFERNO: Anchors = [
    (0, [0, 0, 4]),
    (8, [4, 3, 18]),
    (16, [11, 7, 36]),
    (24, [21, 11, 55]),
    (32, [33, 12, 74]),
    (40, [47, 10, 91]),
    (48, [61, 9, 101]),
    (56, [74, 12, 107]),
    (64, [87, 16, 110]),
    (72, [100, 21, 110]),
    (80, [113, 25, 110]),
    (88, [125, 30, 109]),
    (96, [138, 34, 106]),
    (104, [151, 39, 102]),
    (112, [163, 44, 97]),
    (120, [176, 49, 91]),
    (128, [188, 55, 84]),
    (135, [198, 61, 77]),
    (143, [208, 69, 69]),
    (151, [218, 78, 60]),
    (159, [227, 89, 51]),
    (167, [235, 100, 41]),
    (175, [241, 113, 31]),
    (183, [246, 126, 20]),
    (191, [249, 140, 10]),
    (199, [251, 155, 6]),
    (207, [252, 170, 15]),
    (215, [251, 186, 31]),
    (223, [249, 201, 50]),
    (231, [245, 217, 73]),
    (239, [242, 232, 101]),
    (247, [243, 245, 134]),
    (255, [252, 255, 164]),
];
/// CET-D1 `diverging_bwr_40_95_c42` (Kovesi 2015, colorcet), every 8th of its 256 entries.
const CET_D1: Anchors = [
    (0, [32, 80, 218]),
    (8, [61, 89, 220]),
    (16, [81, 98, 222]),
    (24, [97, 107, 224]),
    (32, [112, 117, 225]),
    (40, [125, 126, 227]),
    (48, [137, 136, 228]),
    (56, [149, 146, 230]),
    (64, [160, 156, 231]),
    (72, [171, 166, 232]),
    (80, [181, 176, 234]),
    (88, [191, 186, 235]),
    (96, [201, 197, 236]),
    (104, [211, 207, 237]),
    (112, [221, 218, 238]),
    (120, [230, 227, 238]),
    (128, [237, 231, 233]),
    (135, [240, 226, 223]),
    (143, [241, 214, 208]),
    (151, [241, 202, 192]),
    (159, [240, 190, 177]),
    (167, [238, 177, 162]),
    (175, [236, 165, 147]),
    (183, [234, 152, 133]),
    (191, [231, 140, 118]),
    (199, [227, 127, 104]),
    (207, [223, 114, 90]),
    (215, [219, 101, 76]),
    (223, [214, 87, 63]),
    (231, [209, 73, 49]),
    (239, [203, 57, 36]),
    (247, [198, 37, 21]),
    (255, [191, 2, 5]),
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the first and last entries of the published tables, times 255, rounded:
    /// viridis (0.267004, 0.004874, 0.329415) and (0.993248, 0.906157, 0.143936);
    /// inferno (0.001462, 0.000466, 0.013866) and (0.988362, 0.998364, 0.644924);
    /// CET-D1 as listed in colorcet: first #2050da, last #bf0205.
    #[test]
    fn endpoints_equal_the_published_tables() {
        assert_eq!(Colormap::Viridis.sample(0.0), Rgb(68, 1, 84));
        assert_eq!(Colormap::Viridis.sample(1.0), Rgb(253, 231, 37));
        assert_eq!(Colormap::Inferno.sample(0.0), Rgb(0, 0, 4));
        assert_eq!(Colormap::Inferno.sample(1.0), Rgb(252, 255, 164));
        assert_eq!(Colormap::Diverging.sample(0.0), Rgb(0x20, 0x50, 0xda));
        assert_eq!(Colormap::Diverging.sample(1.0), Rgb(0xbf, 0x02, 0x05));
        assert_eq!(
            Colormap::Viridis.sample(-3.0),
            Colormap::Viridis.sample(0.0)
        );
    }

    /// Oracle: viridis entry 128 of the published table is (0.127568, 0.566949, 0.550556)
    /// = (33, 145, 140); the diverging map is near-white (all channels > 225) at its centre.
    #[test]
    fn interior_values() {
        assert_eq!(Colormap::Viridis.sample(128.0 / 255.0), Rgb(33, 145, 140));
        let Rgb(r, g, b) = Colormap::Diverging.sample(0.5);
        assert!(r > 225 && g > 225 && b > 225, "{r} {g} {b}");
    }

    /// Oracle: CIE L* = 50 is Y = 0.1842, sRGB 119 (the textbook mid grey); the greys map
    /// darkens monotonically from light grey (not white: the sparsest bins stay visible on
    /// the white background) to near black.
    #[test]
    fn greys_are_even_lightness_steps_and_darken() {
        assert_eq!(grey_of_lightness(50.0), Rgb(119, 119, 119));
        assert_eq!(grey_of_lightness(100.0), Rgb(255, 255, 255));
        let v: Vec<u8> = (0..=20)
            .map(|i| Colormap::Greys.sample(i as f64 / 20.0).0)
            .collect();
        assert!(v.windows(2).all(|w| w[1] < w[0]), "{v:?}");
        assert!(v[0] < 240 && v[0] > 200 && v[20] < 40, "{v:?}");
    }

    /// Oracle: the scale definitions (linear and log10 fractions worked out by hand).
    #[test]
    fn scales_map_values_to_positions() {
        let lin = Scale::Linear { lo: -2.0, hi: 2.0 };
        assert_eq!(lin.position(1.0), Some(0.75));
        assert_eq!(lin.position(9.0), Some(1.0));
        let log = Scale::Log { lo: 1.0, hi: 1e4 };
        assert_eq!(log.position(100.0), Some(0.5));
        assert_eq!(log.color(Colormap::Viridis, 0.0), None);
        assert_eq!(log.color(Colormap::Viridis, f64::NAN), Some(NODATA));
        let cat = Scale::Categorical {
            labels: vec!["a".into(), "b".into()],
            colors: vec![],
        };
        assert_eq!(cat.color(Colormap::Viridis, 1.0), Some(CATEGORICAL[1]));
        assert_eq!(cat.color(Colormap::Viridis, 2.0), None);
    }
}

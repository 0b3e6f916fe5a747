//! What to draw: a figure of one or more panels, each with axes and layers in data
//! coordinates. Knows nothing about physics; `render::draw` turns it into pixels.

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// A whole image: a title and panels laid out on a grid of `columns` columns. Text may use
/// the math markup of [`markup`](super::markup) (`"$k_p$ [A/m]"`).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title across the top (empty: none, and no room is kept for it).
    pub title: String,
    /// Panels, filled row by row.
    pub panels: Vec<Panel>,
    /// Panels per row (1 = stacked vertically).
    pub columns: usize,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Optional panel title, e.g. "(a) body".
    pub title: Option<String>,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// Drawn in order (first = bottom).
    pub layers: Vec<Layer>,
    /// Whether to draw a legend of the labelled series and bands.
    pub legend: bool,
}

/// An axis: label with unit, and a range (`None` = fit the data with a small margin).
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Label including the unit, e.g. "kp [A/m]".
    pub label: String,
    /// Fixed range, or `None` to fit the data.
    pub range: Option<(f64, f64)>,
}

/// A layer of a panel.
#[derive(Debug, Clone, PartialEq)]
pub enum Layer {
    /// A filled grid with a colour bar (or a categorical legend).
    Raster(Raster),
    /// A polyline.
    Line(Series),
    /// Dots.
    Points(Series),
    /// A shaded vertical band over `[x0, x1]`, e.g. diverged columns of a sweep.
    Band {
        /// Left edge in data units.
        x0: f64,
        /// Right edge in data units.
        x1: f64,
        /// Fill colour (drawn translucent).
        color: Rgb,
        /// Legend text (only the first band with a given label is listed).
        label: Option<String>,
    },
    /// A vertical marker line at `x` with a text label, e.g. kd_crit.
    VLine {
        /// Position in data units.
        x: f64,
        /// Colour.
        color: Rgb,
        /// Text written beside the line.
        label: Option<String>,
    },
}

/// How raster values map to colour.
#[derive(Debug, Clone, PartialEq)]
pub enum Scale {
    /// Linear from `lo` to `hi` (values outside are clamped).
    Linear {
        /// Value at the bottom of the colour bar.
        lo: f64,
        /// Value at the top.
        hi: f64,
    },
    /// log10 from `lo` to `hi` (both > 0); values <= 0 are drawn as background.
    Log {
        /// Smallest positive value shown.
        lo: f64,
        /// Largest value shown.
        hi: f64,
    },
    /// Integer categories 0..labels.len(), each a colour of the categorical map, listed in a
    /// legend instead of a colour bar.
    Categorical {
        /// Legend text per category.
        labels: Vec<String>,
        /// Colour per category.
        colors: Vec<Rgb>,
    },
}

/// A perceptually uniform colour map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colormap {
    /// Sequential light grey to black at even steps of lightness (densities on white:
    /// denser is darker).
    Greys,
    /// Sequential dark-to-bright (densities, magnitudes).
    Viridis,
    /// Sequential black-red-yellow-white (log densities).
    Inferno,
    /// Diverging blue-white-red centred on the middle of the scale (signed values).
    Diverging,
}

/// A 2-D grid of values over `x` x `y`; `values[row * nx + col]`, row 0 at the bottom
/// (smallest y). NaN cells are "no data" and drawn in the no-data colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Raster {
    /// Range of the grid in x (cell edges).
    pub x: (f64, f64),
    /// Range of the grid in y (cell edges).
    pub y: (f64, f64),
    /// Columns.
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Row-major values, row 0 at the bottom.
    pub values: Vec<f64>,
    /// Colour map (ignored for categorical scales).
    pub colormap: Colormap,
    /// Value-to-colour mapping.
    pub scale: Scale,
    /// Colour-bar label with unit.
    pub label: String,
}

/// Line style.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// Continuous.
    Solid,
    /// Dashed (unstable branches).
    Dashed,
}

/// A sequence of points in data coordinates. Non-finite points break a line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub label: Option<String>,
    /// x values.
    pub xs: Vec<f64>,
    /// y values.
    pub ys: Vec<f64>,
    /// Colour (`None` = next colour of the categorical palette).
    pub color: Option<Rgb>,
    /// Line style (lines only).
    pub stroke: Stroke,
    /// Line width or dot diameter in pixels.
    pub size: f32,
}

impl Figure {
    /// Draws every raster with a continuous scale in `map` (categorical rasters keep their
    /// colours).
    pub fn set_colormap(&mut self, map: Colormap) {
        for p in &mut self.panels {
            for l in &mut p.layers {
                if let Layer::Raster(r) = l {
                    r.colormap = map;
                }
            }
        }
    }
}

impl Series {
    /// A solid, 1.5 px, automatically coloured series.
    pub fn new(label: Option<String>, xs: Vec<f64>, ys: Vec<f64>) -> Series {
        Series {
            label,
            xs,
            ys,
            color: None,
            stroke: Stroke::Solid,
            size: 1.5,
        }
    }
}

impl Axis {
    /// An automatically ranged axis.
    pub fn auto(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            range: None,
        }
    }

    /// An axis with a fixed range.
    pub fn fixed(label: impl Into<String>, lo: f64, hi: f64) -> Axis {
        Axis {
            label: label.into(),
            range: Some((lo, hi)),
        }
    }
}

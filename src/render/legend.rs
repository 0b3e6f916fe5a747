//! Legends: the box of labelled series, bands and markers inside a plot (in the corner that
//! hides the least data), and the list of categories beside a categorical raster.

use super::colormap::palette;
use super::figure::{Layer, Panel, Raster, Rgb, Scale, Stroke};
use super::font::{HAlign, VAlign};
use super::range::Transform;
use super::style::{fit, Rect, Style};
use super::svg::Svg;

/// Opacity of bands, in the plot and in the legend.
pub const BAND_ALPHA: f32 = 0.22;

/// The colour of each layer: the given one, or the next palette colour for series without
/// one (counted over Line and Points layers in order); rasters get none.
pub fn layer_colors(panel: &Panel) -> Vec<Option<Rgb>> {
    let mut next = 0;
    panel
        .layers
        .iter()
        .map(|l| match l {
            Layer::Line(s) | Layer::Points(s) => Some(s.color.unwrap_or_else(|| {
                next += 1;
                palette(next - 1)
            })),
            Layer::Band { color, .. } | Layer::VLine { color, .. } => Some(*color),
            Layer::Raster(_) => None,
        })
        .collect()
}

/// Dash pattern (on, off) in pixels for a line of width `w`.
pub fn dash_pattern(style: &Style, w: f64) -> (f64, f64) {
    (2.5 * w + 5.0 * style.k, 1.5 * w + 3.5 * style.k)
}

/// Line width and dot diameter of a series of nominal `size`, scaled with the image.
pub fn scaled(style: &Style, size: f32) -> f64 {
    let s = if size.is_finite() && size > 0.0 {
        size as f64
    } else {
        1.5
    };
    s * style.k
}

#[derive(Debug, Clone, PartialEq)]
enum Sample {
    Line(Stroke, f64),
    Dot(f64),
    Band,
    Marker,
}

/// The legend box of one panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    entries: Vec<(Sample, Rgb, String)>,
}

impl Legend {
    /// The legend of `panel` if it asks for one and has labelled layers (bands listed once
    /// per label).
    pub fn new(panel: &Panel, style: &Style) -> Option<Legend> {
        if !panel.legend {
            return None;
        }
        let colors = layer_colors(panel);
        let mut entries: Vec<(Sample, Rgb, String)> = Vec::new();
        for (layer, color) in panel.layers.iter().zip(colors) {
            let (sample, label) = match layer {
                Layer::Line(s) => (Sample::Line(s.stroke, scaled(style, s.size)), &s.label),
                Layer::Points(s) => (
                    Sample::Dot(scaled(style, s.size).max(0.4 * style.em)),
                    &s.label,
                ),
                Layer::Band { label, .. } => (Sample::Band, label),
                Layer::VLine { label, .. } => (Sample::Marker, label),
                Layer::Raster(_) => continue,
            };
            let Some(label) = label.as_ref().filter(|l| !l.trim().is_empty()) else {
                continue;
            };
            if sample == Sample::Band
                && entries.iter().any(|e| e.0 == Sample::Band && &e.2 == label)
            {
                continue;
            }
            entries.push((sample, color.unwrap_or(style.ink), label.clone()));
        }
        (!entries.is_empty()).then_some(Legend { entries })
    }

    /// Draws the legend inside `plot`, in the corner covering the fewest data points (not at
    /// all if the plot is too small to hold it readably).
    pub fn draw(
        &self,
        doc: &mut Svg,
        style: &Style,
        plot: &Rect,
        panel: &Panel,
        t: (&Transform, &Transform),
    ) {
        let em = style.em;
        let swatch = 1.8 * em;
        let row = 1.25 * em;
        let max_text = plot.w() - swatch - 2.7 * em;
        let h = (row * self.entries.len() as f64 + 0.5 * em).round();
        let inset = (0.5 * em).round();
        // A plot too small for a readable legend gets none rather than a box of "...".
        if max_text < style.text.text_width("legend..") || h + 2.0 * inset > plot.h() {
            return;
        }
        let texts: Vec<String> = self
            .entries
            .iter()
            .map(|e| fit(&style.text, &e.2, max_text))
            .collect();
        let widest = texts
            .iter()
            .map(|s| style.text.text_width(s))
            .fold(0.0, f64::max);
        let w = (0.5 * em + swatch + 0.6 * em + widest + 0.6 * em).round();
        let corners = [
            (plot.x1 - inset - w, plot.y0 + inset),
            (plot.x0 + inset, plot.y0 + inset),
            (plot.x1 - inset - w, plot.y1 - inset - h),
            (plot.x0 + inset, plot.y1 - inset - h),
        ];
        let (x0, y0) = corners
            .iter()
            .copied()
            .min_by_key(|&(x, y)| {
                covered(
                    panel,
                    t,
                    &Rect {
                        x0: x,
                        y0: y,
                        x1: x + w,
                        y1: y + h,
                    },
                )
            })
            .unwrap_or(corners[0]);
        doc.set_clip(Some(plot.clip()));
        doc.fill_rect(x0, y0, x0 + w, y0 + h, Rgb(255, 255, 255), 0.88);
        let lw = style.line;
        let frame = Rgb(190, 190, 190);
        doc.fill_rect(x0, y0, x0 + w, y0 + lw, frame, 1.0);
        doc.fill_rect(x0, y0 + h - lw, x0 + w, y0 + h, frame, 1.0);
        doc.fill_rect(x0, y0, x0 + lw, y0 + h, frame, 1.0);
        doc.fill_rect(x0 + w - lw, y0, x0 + w, y0 + h, frame, 1.0);
        for (i, ((sample, color, _), text)) in self.entries.iter().zip(&texts).enumerate() {
            let cy = y0 + 0.25 * em + row * (i as f64 + 0.5);
            let (sx0, sx1) = (x0 + 0.5 * em, x0 + 0.5 * em + swatch);
            match sample {
                Sample::Line(stroke, lw) => {
                    let dash = (*stroke == Stroke::Dashed).then(|| dash_pattern(style, *lw));
                    doc.polyline(&[(sx0, cy), (sx1, cy)], lw.max(1.0), *color, 1.0, dash);
                }
                Sample::Dot(d) => doc.dot((sx0 + sx1) / 2.0, cy, *d, *color, 1.0),
                Sample::Band => {
                    doc.fill_rect(
                        sx0,
                        cy - 0.4 * em,
                        sx1,
                        cy + 0.4 * em,
                        *color,
                        BAND_ALPHA * 2.0,
                    );
                }
                Sample::Marker => {
                    let x = ((sx0 + sx1) / 2.0).round();
                    doc.polyline(
                        &[(x, cy - 0.45 * em), (x, cy + 0.45 * em)],
                        1.5 * style.k,
                        *color,
                        1.0,
                        None,
                    );
                }
            }
            let tx = sx1 + 0.6 * em;
            doc.text(
                &style.text,
                text,
                tx,
                cy,
                (HAlign::Left, VAlign::Middle),
                style.ink,
            );
        }
        doc.set_clip(None);
    }
}

/// How many data points of `panel` fall in `r` (series subsampled to ~500 points each).
fn covered(panel: &Panel, (tx, ty): (&Transform, &Transform), r: &Rect) -> usize {
    let mut n = 0;
    for layer in &panel.layers {
        match layer {
            Layer::Line(s) | Layer::Points(s) => {
                let step = (s.xs.len() / 500).max(1);
                for (&x, &y) in s.xs.iter().zip(&s.ys).step_by(step) {
                    let (px, py) = (tx.apply(x), ty.apply(y));
                    if px >= r.x0 && px < r.x1 && py >= r.y0 && py < r.y1 {
                        n += step;
                    }
                }
            }
            Layer::VLine { x, .. } => {
                let px = tx.apply(*x);
                if px >= r.x0 && px < r.x1 {
                    n += 50;
                }
            }
            _ => {}
        }
    }
    n
}

/// The list of categories beside a categorical raster: a heading (the raster's label) and
/// one swatch per category, in as many columns as the plot height needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Categories {
    heading: String,
    entries: Vec<(Rgb, String)>,
}

impl Categories {
    /// The categories of `raster` (empty for a non-categorical scale).
    pub fn new(raster: &Raster) -> Categories {
        let entries = match &raster.scale {
            Scale::Categorical { labels, colors } => labels
                .iter()
                .enumerate()
                .map(|(i, l)| {
                    (
                        colors.get(i).copied().unwrap_or_else(|| palette(i)),
                        l.clone(),
                    )
                })
                .collect(),
            _ => Vec::new(),
        };
        Categories {
            heading: raster.label.clone(),
            entries,
        }
    }

    fn row(style: &Style) -> f64 {
        1.3 * style.em
    }

    fn heading_h(&self, style: &Style) -> f64 {
        if self.heading.trim().is_empty() {
            0.0
        } else {
            style.text.line_height() + 0.4 * style.em
        }
    }

    fn columns(&self, style: &Style, height: f64) -> (usize, usize) {
        let per = (((height - self.heading_h(style)) / Self::row(style)) as usize).max(1);
        let n = self.entries.len();
        (n.div_ceil(per).max(1), per)
    }

    fn column_w(&self, style: &Style) -> f64 {
        let widest = self
            .entries
            .iter()
            .map(|e| style.text.text_width(&e.1))
            .fold(0.0, f64::max);
        style.em + 0.4 * style.em + widest + 0.8 * style.em
    }

    /// Width needed right of a plot `height` pixels tall.
    pub fn width(&self, style: &Style, height: f64) -> f64 {
        let (cols, _) = self.columns(style, height);
        let list = cols as f64 * self.column_w(style);
        style.em + list.max(style.text.text_width(&self.heading))
    }

    /// Draws the list beside `plot`, from its top.
    pub fn draw(&self, doc: &mut Svg, style: &Style, plot: &Rect) {
        let em = style.em;
        let x0 = plot.x1 + em;
        let mut y = plot.y0;
        if !self.heading.trim().is_empty() {
            doc.text(
                &style.text,
                &self.heading,
                x0,
                y,
                (HAlign::Left, VAlign::Top),
                style.ink,
            );
            y += self.heading_h(style);
        }
        let (_, per) = self.columns(style, plot.h());
        let row = Self::row(style);
        for (i, (color, label)) in self.entries.iter().enumerate() {
            let cx = (x0 + (i / per) as f64 * self.column_w(style)).round();
            let cy = (y + (i % per) as f64 * row).round();
            let s = em.round();
            doc.fill_rect(cx, cy, cx + s, cy + s, *color, 1.0);
            let edge = Rgb(120, 120, 120);
            doc.fill_rect(cx, cy, cx + s, cy + 1.0, edge, 0.6);
            doc.fill_rect(cx, cy + s - 1.0, cx + s, cy + s, edge, 0.6);
            doc.fill_rect(cx, cy + 1.0, cx + 1.0, cy + s - 1.0, edge, 0.6);
            doc.fill_rect(cx + s - 1.0, cy + 1.0, cx + s, cy + s - 1.0, edge, 0.6);
            let tx = cx + s + 0.4 * em;
            doc.text(
                &style.text,
                label,
                tx,
                cy + s / 2.0,
                (HAlign::Left, VAlign::Middle),
                style.ink,
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::figure::{Axis, Series};
    use super::*;

    /// Oracle: the palette order (Tableau 10) and the "given colour wins" rule.
    #[test]
    fn automatic_colors_follow_the_palette() {
        let mut red = Series::new(None, vec![], vec![]);
        red.color = Some(Rgb(255, 0, 0));
        let p = Panel {
            title: None,
            x: Axis::auto("x"),
            y: Axis::auto("y"),
            layers: vec![
                Layer::Line(Series::new(None, vec![], vec![])),
                Layer::Points(red),
                Layer::Line(Series::new(None, vec![], vec![])),
            ],
            legend: true,
        };
        assert_eq!(
            layer_colors(&p),
            vec![Some(palette(0)), Some(Rgb(255, 0, 0)), Some(palette(1))]
        );
        // No labels: no legend box.
        assert!(Legend::new(&p, &Style::new(800, 600, None)).is_none());
    }
}

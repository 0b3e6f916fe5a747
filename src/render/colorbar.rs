//! The colour bar beside a raster with a Linear or Log scale: gradient, ticks (decades for
//! Log), labels and the rotated quantity label; and the repair of degenerate scales.

use super::figure::{Colormap, Raster, Scale};
use super::font::{HAlign, VAlign};
use super::style::{fit, Rect, Style};
use super::svg::Svg;
use super::ticks::{format_ticks, format_value, log_ticks, nice_ticks};

/// A colour bar: the (repaired) scale, the map and the label.
#[derive(Debug, Clone, PartialEq)]
pub struct ColorBar {
    /// Value-to-position mapping (never degenerate).
    pub scale: Scale,
    /// Colour map.
    pub map: Colormap,
    /// Label with unit.
    pub label: String,
}

/// `scale` made drawable for `values`: non-finite Linear bounds are replaced by the data
/// extent; Log bounds that are not positive and finite by the positive data extent, and
/// `hi <= lo` by a decade above `lo`. Categorical scales are returned as they are.
pub fn repaired(scale: &Scale, values: &[f64]) -> Scale {
    let finite = values.iter().copied().filter(|v| v.is_finite());
    match *scale {
        Scale::Linear { lo, hi } => {
            let (dlo, dhi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let pick = |v: f64, d: f64, fallback: f64| {
                if v.is_finite() {
                    v
                } else if d.is_finite() {
                    d
                } else {
                    fallback
                }
            };
            Scale::Linear {
                lo: pick(lo, dlo, 0.0),
                hi: pick(hi, dhi, 1.0),
            }
        }
        Scale::Log { lo, hi } => {
            let pos = finite.filter(|&v| v > 0.0);
            let (dlo, dhi) = pos.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
            let ok = |v: f64| v > 0.0 && v.is_finite();
            let lo = if ok(lo) {
                lo
            } else if ok(dlo) {
                dlo
            } else {
                1.0
            };
            let hi = if ok(hi) && hi > lo {
                hi
            } else if dhi > lo {
                dhi
            } else {
                lo * 10.0
            };
            Scale::Log { lo, hi }
        }
        Scale::Categorical { .. } => scale.clone(),
    }
}

impl ColorBar {
    /// The colour bar of `raster`, or `None` for a categorical scale.
    pub fn new(raster: &Raster) -> Option<ColorBar> {
        match raster.scale {
            Scale::Categorical { .. } => None,
            _ => Some(ColorBar {
                scale: repaired(&raster.scale, &raster.values),
                map: raster.colormap,
                label: raster.label.clone(),
            }),
        }
    }

    /// Ticks for a bar `length` pixels tall: (position in [0, 1] from the bottom, label).
    pub fn ticks(&self, style: &Style, length: f64) -> Vec<(f64, String)> {
        let min_gap = 1.6 * style.em;
        let ticks: Vec<(f64, String)> = match self.scale {
            Scale::Linear { lo, hi } => {
                let t = nice_ticks(
                    lo,
                    hi,
                    (length / (3.2 * style.em)).clamp(2.0, 10.0) as usize,
                );
                let labels = format_ticks(&t);
                t.into_iter().zip(labels).collect()
            }
            Scale::Log { lo, hi } => {
                let t = log_ticks(lo, hi);
                // Keep every n-th tick so that labels do not collide on a short bar.
                let spacing = |n: usize| {
                    let p = |v: f64| self.scale.position(v).unwrap_or(0.0);
                    t.windows(2)
                        .map(|w| (p(w[1]) - p(w[0])).abs() * length * n as f64)
                        .fold(f64::INFINITY, f64::min)
                };
                let n = (1..t.len().max(1))
                    .find(|&n| spacing(n) >= min_gap)
                    .unwrap_or(t.len().max(1));
                t.iter().step_by(n).map(|&v| (v, format_value(v))).collect()
            }
            Scale::Categorical { .. } => Vec::new(),
        };
        ticks
            .into_iter()
            .filter_map(|(v, s)| self.scale.position(v).map(|p| (p, s)))
            .collect()
    }

    fn bar_width(style: &Style) -> f64 {
        (0.9 * style.em).round()
    }

    /// Width needed right of the plot: gap, bar, ticks, labels and the rotated label.
    pub fn width(&self, style: &Style, length: f64) -> f64 {
        let widest = self
            .ticks(style, length)
            .iter()
            .map(|t| style.text.text_width(&t.1))
            .fold(0.0, f64::max);
        let label = if self.label.trim().is_empty() {
            0.0
        } else {
            0.5 * style.em + style.label.line_height()
        };
        style.em + Self::bar_width(style) + style.tick + 0.3 * style.em + widest + label
    }

    /// Draws the bar beside `plot`, as tall as the plot.
    pub fn draw(&self, doc: &mut Svg, style: &Style, plot: &Rect) {
        let x0 = (plot.x1 + style.em).round();
        let x1 = x0 + Self::bar_width(style);
        let (y0, y1) = (plot.y0, plot.y1);
        let h = plot.h();
        let stops: Vec<(f64, _)> = (0..=32)
            .map(|i| {
                let t = i as f64 / 32.0;
                (t, self.map.sample(t))
            })
            .collect();
        doc.vertical_gradient(x0, y0, x1, y1, &stops);
        let lw = style.line;
        let a = style.axis;
        doc.fill_rect(x0 - lw, y0 - lw, x1 + lw, y0, a, 1.0);
        doc.fill_rect(x0 - lw, y1, x1 + lw, y1 + lw, a, 1.0);
        doc.fill_rect(x0 - lw, y0, x0, y1, a, 1.0);
        doc.fill_rect(x1, y0, x1 + lw, y1, a, 1.0);
        let mut widest: f64 = 0.0;
        for (p, label) in self.ticks(style, h) {
            let y = (y1 - p * h).round();
            let yt = (y - lw / 2.0).round();
            doc.fill_rect(x1 + lw, yt, x1 + lw + style.tick, yt + lw, a, 1.0);
            let tx = x1 + lw + style.tick + 0.3 * style.em;
            doc.text(
                &style.text,
                &label,
                tx,
                y,
                (HAlign::Left, VAlign::Middle),
                style.ink,
            );
            widest = widest.max(style.text.text_width(&label));
        }
        if !self.label.trim().is_empty() {
            let lh = style.label.line_height();
            let x = x1 + lw + style.tick + 0.3 * style.em + widest + 0.5 * style.em + lh / 2.0;
            let text = fit(&style.label, &self.label, h);
            doc.text_vertical(&style.label, &text, x, (y0 + y1) / 2.0, style.ink);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the repair rules stated in the doc comment, applied by hand.
    #[test]
    fn degenerate_scales_are_repaired() {
        let v = [0.0, 2.0, 50.0, f64::NAN];
        assert_eq!(
            repaired(&Scale::Log { lo: 0.0, hi: 0.0 }, &v),
            Scale::Log { lo: 2.0, hi: 50.0 }
        );
        assert_eq!(
            repaired(&Scale::Log { lo: 1.0, hi: 1e3 }, &v),
            Scale::Log { lo: 1.0, hi: 1e3 }
        );
        assert_eq!(
            repaired(&Scale::Log { lo: -1.0, hi: 0.5 }, &[]),
            Scale::Log { lo: 1.0, hi: 10.0 }
        );
        assert_eq!(
            repaired(
                &Scale::Linear {
                    lo: f64::NAN,
                    hi: 3.0
                },
                &v
            ),
            Scale::Linear { lo: 0.0, hi: 3.0 }
        );
    }

    /// Oracle: decades 1..1e4 on a log bar sit at positions 0, 1/4, ..., 1.
    #[test]
    fn log_bar_ticks_are_decades_at_even_positions() {
        let bar = ColorBar {
            scale: Scale::Log { lo: 1.0, hi: 1e4 },
            map: Colormap::Inferno,
            label: String::new(),
        };
        let style = Style::new(1200, 800, None);
        let t = bar.ticks(&style, 800.0);
        let pos: Vec<f64> = t.iter().map(|t| t.0).collect();
        assert_eq!(pos, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(t[4].1, "10000");
        // A short bar keeps every other decade.
        assert_eq!(bar.ticks(&style, 4.0 * style.em).len(), 3);
    }
}

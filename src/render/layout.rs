//! Where everything goes: the title band, the grid of panels (plot tops and bottoms aligned per row, left edges per column), and each
//! panel's ticks.

use super::colorbar::ColorBar;
use super::figure::{Figure, Layer, Panel};
use super::legend::Categories;
use super::range::{axis_range, Dim, Transform};
use super::style::{Rect, Style};
use super::ticks::{format_ticks, nice_ticks};

/// What is drawn right of a plot for its topmost raster.
#[derive(Debug, Clone, PartialEq)]
pub enum Side {
    /// Nothing.
    None,
    /// A colour bar (Linear and Log scales).
    Bar(ColorBar),
    /// A list of categories (Categorical scale).
    Keys(Categories),
}

impl Side {
    fn of(panel: &Panel) -> Side {
        let raster = panel.layers.iter().rev().find_map(|l| match l {
            Layer::Raster(r) => Some(r),
            _ => None,
        });
        match raster {
            None => Side::None,
            Some(r) => ColorBar::new(r)
                .map(Side::Bar)
                .unwrap_or_else(|| Side::Keys(Categories::new(r))),
        }
    }

    fn width(&self, style: &Style, height: f64) -> f64 {
        match self {
            Side::None => 0.0,
            Side::Bar(b) => b.width(style, height),
            Side::Keys(c) => c.width(style, height),
        }
    }
}

/// One panel placed on the image.
#[derive(Debug, Clone)]
pub struct PanelPlan<'a> {
    /// The panel.
    pub panel: &'a Panel,
    /// The grid cell it owns.
    pub cell: Rect,
    /// The plot area (integer pixel edges); data are clipped to it.
    pub plot: Rect,
    /// Data x to pixel x.
    pub tx: Transform,
    /// Data y to pixel y.
    pub ty: Transform,
    /// x ticks (data value, label).
    pub x_ticks: Vec<(f64, String)>,
    /// y ticks (data value, label).
    pub y_ticks: Vec<(f64, String)>,
    /// Colour bar or category list right of the plot.
    pub side: Side,
}

/// The whole image laid out.
#[derive(Debug, Clone)]
pub struct FigurePlan<'a> {
    /// Sizes for this image.
    pub style: Style,
    /// Centre of the title line (x, y), if there is a title.
    pub title_at: Option<(f64, f64)>,
    /// The panels in figure order.
    pub panels: Vec<PanelPlan<'a>>,
}

/// A panel's ranges, y ticks, side decoration and the margins it needs, before the
/// left margins are aligned down its column.
struct Draft {
    xr: (f64, f64),
    yr: (f64, f64),
    y_ticks: Vec<(f64, String)>,
    side: Side,
    left: f64,
    right: f64,
}

/// Lays out `fig` on a `width` x `height` image with text of `font_px` pixels per em.
pub fn plan(fig: &Figure, width: u32, height: u32, font_px: Option<f64>) -> FigurePlan<'_> {
    let style = Style::new(width, height, font_px);
    let em = style.em;
    let pad = (0.6 * em).round();
    let mut top = pad;
    let title_at = (!fig.title.trim().is_empty()).then(|| {
        let h = style.title.line_height();
        top += h + 0.4 * em;
        (width as f64 / 2.0, pad + h / 2.0)
    });
    let n = fig.panels.len();
    let cols = fig.columns.clamp(1, n.max(1));
    let rows = n.div_ceil(cols);
    let content = Rect {
        x0: pad,
        y0: top,
        x1: width as f64 - pad,
        y1: height as f64 - pad,
    };
    // Gaps between grid cells keep one panel's colour-bar label off the next one's y label.
    let (gx, gy) = (1.5 * em, 0.8 * em);
    let cw = (content.w() - gx * (cols - 1) as f64) / cols as f64;
    let rh = (content.h() - gy * rows.saturating_sub(1) as f64) / rows.max(1) as f64;
    let cell = |i: usize| {
        let (r, c) = ((i / cols) as f64, (i % cols) as f64);
        let (x0, y0) = (content.x0 + c * (cw + gx), content.y0 + r * (rh + gy));
        Rect {
            x0,
            y0,
            x1: x0 + cw,
            y1: y0 + rh,
        }
    };

    // Vertical margins depend only on which texts exist; align them per row.
    let tops: Vec<f64> = fig.panels.iter().map(|p| top_margin(&style, p)).collect();
    let bottoms: Vec<f64> = fig
        .panels
        .iter()
        .map(|p| bottom_margin(&style, p))
        .collect();
    let row_max = |m: &[f64], r: usize| {
        m[r * cols..((r + 1) * cols).min(n)]
            .iter()
            .fold(0.0f64, |a, &b| a.max(b))
    };
    let row_top: Vec<f64> = (0..rows).map(|r| row_max(&tops, r)).collect();
    let row_bottom: Vec<f64> = (0..rows).map(|r| row_max(&bottoms, r)).collect();

    // Horizontal margins need the y ticks, which need the plot height.
    let mut drafts = Vec::with_capacity(n);
    for (i, p) in fig.panels.iter().enumerate() {
        let c = cell(i);
        let r = i / cols;
        let plot_h = (c.h() - row_top[r] - row_bottom[r]).max(em);
        let (xr, yr) = (axis_range(p, Dim::X), axis_range(p, Dim::Y));
        let y_ticks = labelled(nice_ticks(
            yr.0,
            yr.1,
            (plot_h / (3.2 * em)).clamp(2.0, 10.0) as usize,
        ));
        let side = Side::of(p);
        let side_w = side.width(&style, plot_h);
        let widest_y = y_ticks
            .iter()
            .map(|t| style.text.text_width(&t.1))
            .fold(0.0, f64::max);
        let y_label = if p.y.label.trim().is_empty() {
            0.0
        } else {
            style.label.line_height() + 0.5 * em
        };
        let mut left = y_label + widest_y + 0.3 * em + style.tick + style.line;
        // The outer x tick labels overhang the plot by half their width (plus slack).
        let draft_w = (c.w() - left - side_w - em).max(em);
        let x_ticks = x_ticks_for(&style, xr, draft_w);
        let overhang = |t: Option<&(f64, String)>| {
            t.map_or(0.0, |t| {
                (style.text.text_width(&t.1) + style.text.text_width("0")) / 2.0
            })
        };
        left = left.max(overhang(x_ticks.first()));
        let right = side_w.max(overhang(x_ticks.last())) + 0.3 * em;
        drafts.push(Draft {
            xr,
            yr,
            y_ticks,
            side,
            left,
            right,
        });
    }
    // Left edges line up per column; the right margin is each panel's own, so a colour bar
    // in one panel does not narrow the panels above and below it.
    let col_left: Vec<f64> = (0..cols)
        .map(|c| {
            (c..n)
                .step_by(cols)
                .map(|i| drafts[i].left)
                .fold(0.0, f64::max)
        })
        .collect();

    let mut panels = Vec::with_capacity(n);
    for (i, (p, d)) in fig.panels.iter().zip(drafts).enumerate() {
        let (xr, yr) = (d.xr, d.yr);
        let c = cell(i);
        let (r, col) = (i / cols, i % cols);
        let mut plot = Rect {
            x0: (c.x0 + col_left[col]).round(),
            y0: (c.y0 + row_top[r]).round(),
            x1: (c.x1 - d.right).round(),
            y1: (c.y1 - row_bottom[r]).round(),
        };
        plot.x1 = plot.x1.max(plot.x0 + 1.0);
        plot.y1 = plot.y1.max(plot.y0 + 1.0);
        let tx = Transform {
            d0: xr.0,
            d1: xr.1,
            p0: plot.x0,
            p1: plot.x1,
        };
        let ty = Transform {
            d0: yr.0,
            d1: yr.1,
            p0: plot.y1,
            p1: plot.y0,
        };
        let x_ticks = x_ticks_for(&style, xr, plot.w());
        panels.push(PanelPlan {
            panel: p,
            cell: c,
            plot,
            tx,
            ty,
            x_ticks,
            y_ticks: d.y_ticks,
            side: d.side,
        });
    }
    FigurePlan {
        style,
        title_at,
        panels,
    }
}

/// Room above a plot: the panel title, and half a tick label that overhangs the top tick.
fn top_margin(style: &Style, p: &Panel) -> f64 {
    let title = match &p.title {
        Some(t) if !t.trim().is_empty() => style.panel_title.line_height() + 0.3 * style.em,
        _ => 0.0,
    };
    title + 0.6 * style.em
}

/// Room below a plot: ticks, tick labels and the x-axis label.
fn bottom_margin(style: &Style, p: &Panel) -> f64 {
    let label = if p.x.label.trim().is_empty() {
        0.0
    } else {
        style.label.line_height() + 0.2 * style.em
    };
    style.line + style.tick + 0.2 * style.em + style.em + label
}

/// x ticks for a plot `width` pixels wide: as many as fit with a gap of one em between
/// labels; where even two or three collide, only every n-th tick keeps its label.
fn x_ticks_for(style: &Style, range: (f64, f64), width: f64) -> Vec<(f64, String)> {
    let span = (range.1 - range.0).abs();
    let mut target = (width / (3.5 * style.em)).clamp(2.0, 12.0) as usize;
    loop {
        let mut ticks = labelled(nice_ticks(range.0, range.1, target));
        let widest = ticks
            .iter()
            .map(|t| style.text.text_width(&t.1))
            .fold(0.0, f64::max);
        let spacing = match ticks.as_slice() {
            [a, b, ..] => (b.0 - a.0).abs() / span * width,
            _ => f64::INFINITY,
        };
        let need = widest + style.em;
        if need <= spacing {
            return ticks;
        }
        if target <= 2 {
            let every = (need / spacing).ceil().max(1.0) as usize;
            for (i, t) in ticks.iter_mut().enumerate() {
                if i % every != 0 {
                    t.1.clear();
                }
            }
            return ticks;
        }
        target -= 1;
    }
}

fn labelled(ticks: Vec<f64>) -> Vec<(f64, String)> {
    let labels = format_ticks(&ticks);
    ticks.into_iter().zip(labels).collect()
}

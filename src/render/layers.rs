//! Drawing a panel's layers inside its plot area: rasters (embedded images, one pixel per
//! cell or area-averaged to the output pixels), bands, marker lines with their labels,
//! polylines and dots, all clipped to the plot.

use super::colorbar::repaired;
use super::figure::{Layer, Raster, Rgb, Stroke};
use super::font::{HAlign, VAlign};
use super::layout::PanelPlan;
use super::legend::{dash_pattern, layer_colors, scaled, BAND_ALPHA};
use super::range::Transform;
use super::style::{fit, Rect, Style};
use super::svg::Svg;
use super::Rasters;

/// Most raster cells averaged per image pixel and axis; beyond that cells are sampled evenly.
const MAX_CELLS_PER_PIXEL: usize = 8;

/// Draws all layers of the panel, in order, clipped to its plot area.
pub fn draw_layers(doc: &mut Svg, style: &Style, plan: &PanelPlan, rasters: Rasters) {
    let (plot, tx, ty) = (&plan.plot, &plan.tx, &plan.ty);
    doc.set_clip(Some(plot.clip()));
    let colors = layer_colors(plan.panel);
    let mut markers = Vec::new();
    for (layer, color) in plan.panel.layers.iter().zip(colors) {
        let color = color.unwrap_or(style.ink);
        match layer {
            Layer::Raster(r) => draw_raster(doc, r, tx, ty, rasters),
            Layer::Band { x0, x1, .. } => {
                let (a, b) = (tx.apply(*x0), tx.apply(*x1));
                if a.is_finite() && b.is_finite() {
                    let (a, b) = (
                        a.clamp(plot.x0 - 1.0, plot.x1 + 1.0),
                        b.clamp(plot.x0 - 1.0, plot.x1 + 1.0),
                    );
                    doc.fill_rect(a, plot.y0, b, plot.y1, color, BAND_ALPHA);
                }
            }
            Layer::VLine { x, label, .. } => {
                let px = tx.apply(*x);
                if px.is_finite() {
                    doc.polyline(
                        &[(px, plot.y0), (px, plot.y1)],
                        1.5 * style.k,
                        color,
                        1.0,
                        None,
                    );
                    if let Some(l) = label.as_ref().filter(|l| !l.trim().is_empty()) {
                        markers.push((px, color, l.clone()));
                    }
                }
            }
            Layer::Line(s) => {
                let w = scaled(style, s.size);
                let dash = (s.stroke == Stroke::Dashed).then(|| dash_pattern(style, w));
                let mut run: Vec<(f64, f64)> = Vec::new();
                for (&x, &y) in s.xs.iter().zip(&s.ys) {
                    let p = (tx.apply(x), ty.apply(y));
                    if x.is_finite() && y.is_finite() && p.0.is_finite() && p.1.is_finite() {
                        run.push(p);
                    } else {
                        doc.polyline(&run, w, color, 1.0, dash);
                        run.clear();
                    }
                }
                doc.polyline(&run, w, color, 1.0, dash);
            }
            Layer::Points(s) => {
                let d = scaled(style, s.size);
                let points: Vec<(f64, f64)> = (s.xs.iter().zip(&s.ys))
                    .map(|(&x, &y)| (tx.apply(x), ty.apply(y)))
                    .collect();
                doc.dots(&points, d, color, 1.0);
            }
        }
    }
    draw_marker_labels(doc, style, plot, &markers);
    doc.set_clip(None);
}

/// Labels beside marker lines, near the top of the plot, moved down where they would
/// overlap an earlier label, each on a translucent white box.
fn draw_marker_labels(doc: &mut Svg, style: &Style, plot: &Rect, markers: &[(f64, Rgb, String)]) {
    let em = style.em;
    let mut placed: Vec<Rect> = Vec::new();
    for (px, color, label) in markers {
        let text = fit(&style.text, label, plot.w() / 2.0);
        let w = style.text.text_width(&text);
        let h = style.text.line_height();
        let right_side = px + 0.3 * em + w <= plot.x1 - 0.2 * em;
        let x0 = if right_side {
            px + 0.3 * em
        } else {
            px - 0.3 * em - w
        };
        let mut y0 = plot.y0 + 0.3 * em;
        let mut r = Rect {
            x0: x0 - 0.15 * em,
            y0,
            x1: x0 + w + 0.15 * em,
            y1: y0 + h,
        };
        while placed
            .iter()
            .any(|p| p.x0 < r.x1 && r.x0 < p.x1 && p.y0 < r.y1 && r.y0 < p.y1)
        {
            y0 += h;
            r = Rect {
                y0,
                y1: y0 + h,
                ..r
            };
        }
        doc.fill_rect(r.x0, r.y0, r.x1, r.y1, Rgb(255, 255, 255), 0.75);
        doc.text(
            &style.text,
            &text,
            x0,
            y0,
            (HAlign::Left, VAlign::Top),
            *color,
        );
        placed.push(r);
    }
}

/// Fractional cells covered by the pixel interval [a, b) in cell units: (cell, weight)
/// with weights summing to the covered fraction of the pixel (cells outside 0..n dropped).
fn cell_weights(a: f64, b: f64, n: usize) -> Vec<(usize, f32)> {
    let (a, b) = (a.min(b), a.max(b));
    let span = b - a;
    if span.is_nan() || span <= 0.0 || span.is_infinite() {
        return Vec::new();
    }
    let inside = |c: f64| c >= 0.0 && c < n as f64;
    if span > MAX_CELLS_PER_PIXEL as f64 {
        let m = MAX_CELLS_PER_PIXEL;
        return (0..m)
            .map(|i| (a + span * (i as f64 + 0.5) / m as f64).floor())
            .filter(|&c| inside(c))
            .map(|c| (c as usize, 1.0 / m as f32))
            .collect();
    }
    let mut out = Vec::new();
    let mut c = a.floor();
    while c < b {
        let w = (b.min(c + 1.0) - a.max(c)) / span;
        if inside(c) && w > 0.0 {
            out.push((c as usize, w as f32));
        }
        c += 1.0;
    }
    out
}

/// Draws `r` as an image over its cells' extent: one image pixel per cell (`Native`), or
/// for `Device` at most one per output pixel, each the area-weighted mix of the cells it
/// covers. Cells whose value has no colour (Log values <= 0, categories out of range) are
/// transparent.
fn draw_raster(doc: &mut Svg, r: &Raster, tx: &Transform, ty: &Transform, rasters: Rasters) {
    let (nx, ny) = (r.nx, r.ny);
    let (xa, xb) = (tx.apply(r.x.0), tx.apply(r.x.1));
    let (ya, yb) = (ty.apply(r.y.0), ty.apply(r.y.1));
    let (w, h) = ((xb - xa).abs(), (yb - ya).abs());
    let finite = [xa, xb, ya, yb].iter().all(|v| v.is_finite());
    if nx == 0 || ny == 0 || !finite || w == 0.0 || h == 0.0 || r.values.len() < nx * ny {
        return;
    }
    let scale = repaired(&r.scale, &r.values);
    let colors: Vec<[f32; 4]> = r.values[..nx * ny]
        .iter()
        .map(|&v| match scale.color(r.colormap, v) {
            Some(Rgb(a, b, c)) => [a as f32, b as f32, c as f32, 1.0],
            None => [0.0; 4],
        })
        .collect();
    let (iw, ih) = match rasters {
        Rasters::Native => (nx, ny),
        Rasters::Device => (nx.min(w.ceil() as usize), ny.min(h.ceil() as usize)),
    };
    // Image pixel i spans [i, i + 1) * n / size cells, counted from the image's left or top
    // edge; which cell end that is depends on the direction of the axis.
    let spans = |size: usize, n: usize, from_low: bool| -> Vec<Vec<(usize, f32)>> {
        let k = n as f64 / size as f64;
        (0..size)
            .map(|i| {
                let (a, b) = (i as f64 * k, (i + 1) as f64 * k);
                if from_low {
                    cell_weights(a, b, n)
                } else {
                    cell_weights(n as f64 - b, n as f64 - a, n)
                }
            })
            .collect()
    };
    let cols = spans(iw, nx, xa <= xb);
    // The image's top row holds the cells of y.0 only where the y axis is flipped.
    let rows = spans(ih, ny, ya < yb);
    let mut rgba = Vec::with_capacity(4 * iw * ih);
    for rw in &rows {
        for cw in &cols {
            let mut acc = [0.0f32; 4];
            for &(row, wr) in rw {
                for &(col, wc) in cw {
                    let c = colors[row * nx + col];
                    let wt = wr * wc * c[3];
                    acc[0] += wt * c[0];
                    acc[1] += wt * c[1];
                    acc[2] += wt * c[2];
                    acc[3] += wt;
                }
            }
            if acc[3] > 0.0 {
                let ch = |v: f32| (v / acc[3]).round().clamp(0.0, 255.0) as u8;
                let a = (acc[3].min(1.0) * 255.0).round() as u8;
                rgba.extend([ch(acc[0]), ch(acc[1]), ch(acc[2]), a]);
            } else {
                rgba.extend([0, 0, 0, 0]);
            }
        }
    }
    doc.image(xa.min(xb), ya.min(yb), w, h, iw as u32, ih as u32, &rgba);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: interval overlap by hand: [0.5, 2.5) covers half of cell 0, all of cell 1
    /// and half of cell 2, i.e. weights 1/4, 1/2, 1/4; cells outside 0..n are dropped.
    #[test]
    fn cell_weights_are_area_fractions() {
        assert_eq!(
            cell_weights(0.5, 2.5, 3),
            vec![(0, 0.25), (1, 0.5), (2, 0.25)]
        );
        assert_eq!(
            cell_weights(2.5, 0.5, 3),
            vec![(0, 0.25), (1, 0.5), (2, 0.25)]
        );
        assert_eq!(cell_weights(-1.0, 1.0, 3), vec![(0, 0.5)]);
        assert_eq!(cell_weights(0.25, 0.75, 3), vec![(0, 1.0)]);
        let many = cell_weights(0.0, 80.0, 100);
        assert_eq!(many.len(), MAX_CELLS_PER_PIXEL);
        assert!((many.iter().map(|c| c.1).sum::<f32>() - 1.0).abs() < 1e-6);
    }
}

//! Drawing a panel's layers inside its plot area: rasters (area-weighted cells), bands,
//! marker lines with their labels, polylines and dots, all clipped to the plot.

use super::canvas::Canvas;
use super::colorbar::repaired;
use super::figure::{Layer, Raster, Rgb, Stroke};
use super::font::{HAlign, VAlign};
use super::layout::{fit, PanelPlan, Rect, Style};
use super::legend::{dash_pattern, layer_colors, scaled, BAND_ALPHA};
use super::range::Transform;

/// Most raster cells averaged per pixel and axis; beyond that cells are sampled evenly.
const MAX_CELLS_PER_PIXEL: usize = 8;

/// Draws all layers of the panel, in order, clipped to its plot area.
pub fn draw_layers(canvas: &mut Canvas, style: &Style, plan: &PanelPlan) {
    let (plot, tx, ty) = (&plan.plot, &plan.tx, &plan.ty);
    canvas.set_clip(Some(plot.pixels()));
    let colors = layer_colors(plan.panel);
    let mut markers = Vec::new();
    for (layer, color) in plan.panel.layers.iter().zip(colors) {
        let color = color.unwrap_or(style.ink);
        match layer {
            Layer::Raster(r) => draw_raster(canvas, r, plot, tx, ty),
            Layer::Band { x0, x1, .. } => {
                let (a, b) = (tx.apply(*x0), tx.apply(*x1));
                if a.is_finite() && b.is_finite() {
                    let (a, b) = (
                        a.clamp(plot.x0 - 1.0, plot.x1 + 1.0),
                        b.clamp(plot.x0 - 1.0, plot.x1 + 1.0),
                    );
                    canvas.fill_rect(a, plot.y0, b, plot.y1, color, BAND_ALPHA);
                }
            }
            Layer::VLine { x, label, .. } => {
                let px = tx.apply(*x);
                if px.is_finite() {
                    canvas.polyline(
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
                        canvas.polyline(&run, w, color, 1.0, dash);
                        run.clear();
                    }
                }
                canvas.polyline(&run, w, color, 1.0, dash);
            }
            Layer::Points(s) => {
                let d = scaled(style, s.size);
                for (&x, &y) in s.xs.iter().zip(&s.ys) {
                    canvas.dot(tx.apply(x), ty.apply(y), d, color, 1.0);
                }
            }
        }
    }
    draw_marker_labels(canvas, style, plot, &markers);
    canvas.set_clip(None);
}

/// Labels beside marker lines, near the top of the plot, moved down where they would
/// overlap an earlier label, each on a translucent white box.
fn draw_marker_labels(
    canvas: &mut Canvas,
    style: &Style,
    plot: &Rect,
    markers: &[(f64, Rgb, String)],
) {
    let em = style.em;
    let mut placed: Vec<Rect> = Vec::new();
    for (px, color, label) in markers {
        let text = fit(&style.text, label, plot.w() / 2.0);
        let w = style.text.text_width(&text) as f64;
        let h = style.text.line_height() as f64;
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
        canvas.fill_rect(r.x0, r.y0, r.x1, r.y1, Rgb(255, 255, 255), 0.75);
        style.text.draw(
            canvas,
            &text,
            x0 as f32,
            y0 as f32,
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

/// Draws `r` into `plot`: each pixel is the area-weighted mix of the cells it covers (pure
/// nearest-cell colours where cells are larger than pixels), with background where a Log
/// value is <= 0 or a category is out of range.
fn draw_raster(canvas: &mut Canvas, r: &Raster, plot: &Rect, tx: &Transform, ty: &Transform) {
    let (nx, ny) = (r.nx, r.ny);
    let (wx, wy) = (r.x.1 - r.x.0, r.y.1 - r.y.0);
    if nx == 0 || ny == 0 || !(wx.is_finite() && wy.is_finite()) || wx == 0.0 || wy == 0.0 {
        return;
    }
    let scale = repaired(&r.scale, &r.values);
    let colors: Vec<[f32; 4]> = (0..nx * ny)
        .map(
            |i| match scale.color(r.colormap, r.values.get(i).copied().unwrap_or(f64::NAN)) {
                Some(Rgb(a, b, c)) => [a as f32, b as f32, c as f32, 1.0],
                None => [0.0; 4],
            },
        )
        .collect();
    let px = plot.pixels();
    let to_cells =
        |p: f64, t: &Transform, lo: f64, w: f64, n: usize| (t.invert(p) - lo) / w * n as f64;
    let cols: Vec<Vec<(usize, f32)>> = (px.x0..px.x1)
        .map(|x| {
            let (a, b) = (
                to_cells(x as f64, tx, r.x.0, wx, nx),
                to_cells(x as f64 + 1.0, tx, r.x.0, wx, nx),
            );
            cell_weights(a, b, nx)
        })
        .collect();
    for y in px.y0..px.y1 {
        let (a, b) = (
            to_cells(y as f64, ty, r.y.0, wy, ny),
            to_cells(y as f64 + 1.0, ty, r.y.0, wy, ny),
        );
        let rows = cell_weights(a, b, ny);
        if rows.is_empty() {
            continue;
        }
        for (x, cw) in (px.x0..px.x1).zip(&cols) {
            let mut acc = [0.0f32; 4];
            for &(row, wr) in &rows {
                for &(col, wc) in cw {
                    let c = colors[row * nx + col];
                    let w = wr * wc * c[3];
                    acc[0] += w * c[0];
                    acc[1] += w * c[1];
                    acc[2] += w * c[2];
                    acc[3] += w;
                }
            }
            if acc[3] > 0.0 {
                let ch = |v: f32| (v / acc[3]).round().clamp(0.0, 255.0) as u8;
                canvas.blend(
                    x,
                    y,
                    Rgb(ch(acc[0]), ch(acc[1]), ch(acc[2])),
                    acc[3].min(1.0),
                );
            }
        }
    }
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

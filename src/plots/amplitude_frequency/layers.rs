//! The layers of one amplitude-frequency panel: per curve a solid stable and a dashed
//! unstable line in the curve's palette colour, the sweep dots and the fold markers in the
//! same colour; the legend says which line style means unstable.

use super::Curve;
use crate::analysis::harmonic_balance::HbSolution;
use crate::render::colormap::palette;
use crate::render::{Layer, Rgb, Series, Stroke};

/// Colour of the legend entries that explain styles rather than name a curve.
const NEUTRAL: Rgb = Rgb(80, 80, 80);

/// Stable and unstable polylines of one curve: a segment is stable when both ends are;
/// non-finite points break each line between its runs.
fn split_by_stability(xs: &[f64], ys: &[f64], stable: &[bool]) -> [(Vec<f64>, Vec<f64>); 2] {
    let mut out: [(Vec<f64>, Vec<f64>, Option<usize>); 2] =
        [(vec![], vec![], None), (vec![], vec![], None)];
    for i in 0..xs.len().saturating_sub(1) {
        let k = usize::from(!(stable[i] && stable[i + 1]));
        let line = &mut out[k];
        if line.2 != Some(i) {
            if line.2.is_some() {
                line.0.push(f64::NAN);
                line.1.push(f64::NAN);
            }
            line.0.push(xs[i]);
            line.1.push(ys[i]);
        }
        line.0.push(xs[i + 1]);
        line.1.push(ys[i + 1]);
        line.2 = Some(i + 1);
    }
    out.map(|(x, y, _)| (x, y))
}

/// The layers of the panel of the amplitude of state `state`.
pub(super) fn layers(curves: &[Curve], state: usize) -> Vec<Layer> {
    let amp = |s: &HbSolution| s.amplitudes[state];
    let mut out = vec![];
    let mut folds = vec![];
    let mut any_unstable = false;
    for (ci, c) in curves.iter().enumerate() {
        let color = palette(ci);
        let pts = &c.branch.points;
        let xs: Vec<f64> = pts.iter().map(|s| s.omega * c.factor).collect();
        let ys: Vec<f64> = pts.iter().map(amp).collect();
        let stable: Vec<bool> = pts.iter().map(|s| s.stable).collect();
        let [st, un] = split_by_stability(&xs, &ys, &stable);
        let label = c.legend.clone().or_else(|| Some("harmonic balance".into()));
        any_unstable |= !un.0.is_empty();
        for ((x, y), (stroke, label)) in [st, un]
            .into_iter()
            .zip([(Stroke::Solid, label), (Stroke::Dashed, None)])
        {
            if !x.is_empty() {
                let mut s = Series::new(label, x, y);
                s.color = Some(color);
                s.stroke = stroke;
                s.size = 2.0;
                out.push(Layer::Line(s));
            }
        }
        let (mut fx, mut fy) = (vec![], vec![]);
        for f in &c.branch.folds {
            let (a, b) = (&pts[f.index], &pts[f.index + 1]);
            let near = if (a.omega - f.omega).abs() < (b.omega - f.omega).abs() {
                a
            } else {
                b
            };
            fx.push(f.omega * c.factor);
            fy.push(amp(near));
        }
        if !fx.is_empty() {
            let mut s = Series::new(None, fx, fy);
            s.color = Some(color);
            s.size = 8.0;
            folds.push(s);
        }
        if let Some(sw) = &c.sweep {
            for (dir, pts, size, col) in [
                ("up", &sw.up, 6.0, color),
                ("down", &sw.down, 3.0, Rgb(20, 20, 20)),
            ] {
                let label = (ci == 0).then(|| format!("RK4 sweep {dir}"));
                let xs = pts.iter().map(|p| p.omega * c.factor).collect();
                let ys = pts.iter().map(|p| p.amplitudes[state]).collect();
                let mut s = Series::new(label, xs, ys);
                s.color = Some(col);
                s.size = size;
                out.push(Layer::Points(s));
            }
        }
    }
    // The legend names the line style and the markers once, in a neutral colour.
    if any_unstable {
        let mut s = Series::new(Some("dashed: unstable (Floquet)".into()), vec![], vec![]);
        s.color = Some(NEUTRAL);
        s.stroke = Stroke::Dashed;
        s.size = 2.0;
        out.push(Layer::Line(s));
    }
    if !folds.is_empty() {
        let mut s = Series::new(
            Some("fold (saddle-node), curve colour".into()),
            vec![],
            vec![],
        );
        s.color = Some(NEUTRAL);
        s.size = 8.0;
        out.push(Layer::Points(s));
    }
    out.extend(folds.into_iter().map(Layer::Points));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the segments worked out by hand (stable, stable, unstable, stable points).
    #[test]
    fn stability_split_keeps_lines_connected() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [0.0; 5];
        let [st, un] = split_by_stability(&xs, &ys, &[true, true, false, true, true]);
        assert_eq!(st.0[..2], [0.0, 1.0]);
        assert!(st.0[2].is_nan());
        assert_eq!(st.0[3..], [3.0, 4.0]);
        assert_eq!(un.0, vec![1.0, 2.0, 3.0]);
    }
}

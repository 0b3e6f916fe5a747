//! Trigonometric polynomials `[a0, a1..aH, b1..bH]` (DC, cosines, sines): value, derivatives
//! and half range (max - min)/2, as used for the harmonic-balance amplitudes.

use std::f64::consts::PI;

/// Value and derivatives of a trigonometric polynomial `[a0, a1..aH, b1..bH]` at theta:
/// ((g, g''), g').
pub fn trig_eval(c: &[f64], th: f64) -> ((f64, f64), f64) {
    let h = (c.len() - 1) / 2;
    let (mut g, mut d1, mut d2) = (c[0], 0.0, 0.0);
    for k in 1..=h {
        let kf = k as f64;
        let (s, co) = (kf * th).sin_cos();
        let (a, b) = (c[k], c[h + k]);
        g += a * co + b * s;
        d1 += kf * (b * co - a * s);
        d2 -= kf * kf * (a * co + b * s);
    }
    ((g, d2), d1)
}

/// (max - min)/2 of a trigonometric polynomial: best points of a `grid`-point theta grid,
/// each polished by Newton on g' = 0 within one grid spacing.
pub fn half_range(c: &[f64], grid: usize) -> f64 {
    let dth = 2.0 * PI / grid as f64;
    let vals: Vec<f64> = (0..grid)
        .map(|j| trig_eval(c, j as f64 * dth).0 .0)
        .collect();
    let arg = |better: fn(f64, f64) -> bool| {
        (0..grid).fold(0, |b, j| if better(vals[j], vals[b]) { j } else { b })
    };
    let polish = |j: usize, sign: f64| {
        let (th0, g0) = (j as f64 * dth, vals[j]);
        let mut th = th0;
        for _ in 0..8 {
            let ((_, d2), d1) = trig_eval(c, th);
            if sign * d2 >= 0.0 {
                break;
            }
            th = (th - d1 / d2).clamp(th0 - dth, th0 + dth);
        }
        let g = trig_eval(c, th).0 .0;
        if sign * g > sign * g0 {
            g
        } else {
            g0
        }
    };
    let max = polish(arg(|a, b| a > b), 1.0);
    let min = polish(arg(|a, b| a < b), -1.0);
    0.5 * (max - min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: closed forms of a pure cosine (amplitude exactly |a|, even off the grid).
    #[test]
    fn half_range_is_exact_for_a_shifted_cosine() {
        // 3 + 2 cos(th - 0.123) + 0 * second harmonic
        let c = [3.0, 2.0 * 0.123f64.cos(), 0.0, 2.0 * 0.123f64.sin(), 0.0];
        assert!((half_range(&c, 16) - 2.0).abs() < 1e-14);
        let ((g, d2), d1) = trig_eval(&c, 0.123);
        assert!((g - 5.0).abs() < 1e-14 && d1.abs() < 1e-14 && (d2 + 2.0).abs() < 1e-14);
    }
}

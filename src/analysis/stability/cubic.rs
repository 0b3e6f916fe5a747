//! Largest real root of a cubic (the D3(De) = 0 of MODEL.md §5), robust to close roots.

/// Largest real root of q0 x^3 + q1 x^2 + q2 x + q3 with q0 > 0: safeguarded Newton on the
/// rightmost interval between critical points in which the cubic changes sign.
pub(super) fn largest_real_root(q: [f64; 4]) -> f64 {
    let f = |x: f64| ((q[0] * x + q[1]) * x + q[2]) * x + q[3];
    let df = |x: f64| (3.0 * q[0] * x + 2.0 * q[1]) * x + q[2];
    // Fujiwara's bound: every root has |x| <= bound.
    let bound = 2.0
        * (q[1] / q[0])
            .abs()
            .max((q[2] / q[0]).abs().sqrt())
            .max((q[3] / (2.0 * q[0])).abs().cbrt());
    if bound == 0.0 {
        return 0.0;
    }
    // Critical points (stable quadratic formula): local max x_max <= local min x_min.
    let disc = q[1] * q[1] - 3.0 * q[0] * q[2];
    let (mut lo, mut hi) = if disc > 0.0 {
        let t = -(q[1] + q[1].signum() * disc.sqrt());
        let (r1, r2) = (t / (3.0 * q[0]), if t != 0.0 { q[2] / t } else { 0.0 });
        let (x_max, x_min) = (r1.min(r2), r1.max(r2));
        if f(x_min) <= 0.0 {
            (x_min, bound)
        } else {
            (-bound, x_max)
        }
    } else {
        (-bound, bound)
    };
    // f increases on [lo, hi] from <= 0 to >= 0; Newton from the right, bisection if it
    // leaves the bracket.
    let mut x = hi;
    for _ in 0..200 {
        let fx = f(x);
        if fx == 0.0 {
            return x;
        }
        if fx < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - fx / df(x);
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if next == x || hi - lo <= 2.0 * f64::EPSILON * x.abs() {
            break;
        }
        x = next;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::largest_real_root;

    /// Coefficients of q0 (x - r1)(x - r2)(x - r3).
    fn from_roots(q0: f64, r: [f64; 3]) -> [f64; 4] {
        [
            q0,
            -q0 * (r[0] + r[1] + r[2]),
            q0 * (r[0] * r[1] + r[1] * r[2] + r[0] * r[2]),
            -q0 * r[0] * r[1] * r[2],
        ]
    }

    /// Oracle: cubics built from known roots (distinct, double, clustered, far apart) and
    /// one with a complex pair.
    #[test]
    fn finds_the_largest_real_root_of_constructed_cubics() {
        let cases = [
            ([1.0, 2.0, 3.0], 3.0, 1e-14),
            ([-5.0, 2.0, 2.0], 2.0, 1e-7),
            ([-4.0, 1.0, 1.0 + 1e-6], 1.0 + 1e-6, 1e-9),
            ([-8e5, -2e5, -6.2e4], -6.2e4, 1e-13),
            ([-7.0, -3.0, -3.0], -3.0, 1e-7),
        ];
        for (roots, want, tol) in cases {
            let x = largest_real_root(from_roots(2.5e15, roots));
            assert!((x - want).abs() <= tol * want.abs(), "{roots:?}: {x}");
        }
        // (x + 1)(x^2 + 1): the only real root is -1.
        let x = largest_real_root([1.0, 1.0, 1.0, 1.0]);
        assert!((x + 1.0).abs() < 1e-15, "{x}");
    }
}

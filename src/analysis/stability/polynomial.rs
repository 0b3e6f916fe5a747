//! The characteristic polynomial of a matrix (La Budde's recursion on its Hessenberg form)
//! and the Hurwitz determinants of a polynomial.

use nalgebra::linalg::balancing::balance_parlett_reinsch;
use nalgebra::{DMatrix, Hessenberg};

/// Coefficients [1, c1, ..., cn] of det(sI - A) = s^n + c1 s^(n-1) + ... + cn.
///
/// Method: balancing (a diagonal similarity by powers of two), an orthogonal reduction to
/// upper Hessenberg form H (same polynomial), then La
/// Budde's recursion over the leading principal submatrices of H,
/// p_i = (s - h_ii) p_(i-1) - sum_m h_(i-m,i) h_(i,i-1) ... h_(i-m+1,i-m) p_(i-m-1),
/// which is backward stable where Faddeev-LeVerrier is not.
///
/// # References
/// R. Rehman and I. C. F. Ipsen, La Budde's method for computing characteristic
/// polynomials, arXiv:1104.3769 (2011).
pub fn characteristic_polynomial(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "a square matrix");
    let mut a = a.clone();
    balance_parlett_reinsch(&mut a);
    let h = Hessenberg::new(a).h();
    // p[i]: ascending coefficients of the polynomial of the leading i x i block.
    let mut p: Vec<Vec<f64>> = vec![vec![1.0]];
    for i in 0..n {
        let mut next = vec![0.0; i + 2];
        for (k, &c) in p[i].iter().enumerate() {
            next[k + 1] += c;
            next[k] -= h[(i, i)] * c;
        }
        let mut beta = 1.0;
        for m in 1..=i {
            beta *= h[(i - m + 1, i - m)];
            let coef = h[(i - m, i)] * beta;
            for (k, &c) in p[i - m].iter().enumerate() {
                next[k] -= coef * c;
            }
        }
        p.push(next);
    }
    p[n].iter().rev().copied().collect()
}

/// Hurwitz determinants Delta_1..Delta_n of a0 s^n + a1 s^(n-1) + ... + an (`a` in that
/// order, a0 != 0): the leading minors of the Hurwitz matrix H_ij = a_(2j-i) (1-based,
/// a_k = 0 outside 0..=n). With a0 > 0 every root has a negative real part iff all
/// Delta_k > 0 (Routh-Hurwitz); Delta_(n-1) = 0 where a pair of roots sums to zero (a Hopf
/// pair +-i w), Delta_n = an Delta_(n-1).
pub fn hurwitz(a: &[f64]) -> Vec<f64> {
    let n = a.len() - 1;
    let coef = |k: isize| {
        if (0..=n as isize).contains(&k) {
            a[k as usize]
        } else {
            0.0
        }
    };
    let m = DMatrix::from_fn(n, n, |i, j| coef(2 * (j as isize + 1) - (i as isize + 1)));
    (1..=n)
        .map(|k| m.view((0, 0), (k, k)).clone_owned().determinant())
        .collect()
}

/// The first Routh-Hurwitz condition that a0 s^n + ... + an fails (`a3 <= 0`,
/// `Delta2 <= 0`), `None` when every root has a negative real part: all a_k > 0 and all
/// Delta_k > 0 (`delta` from [`hurwitz`]), for a0 > 0; for a0 < 0 the same of -p.
pub fn routh_hurwitz(a: &[f64], delta: &[f64]) -> Option<String> {
    let s = a[0].signum();
    if let Some(k) = (1..a.len()).find(|&k| s * a[k] <= 0.0) {
        return Some(format!("a{k} <= 0"));
    }
    delta
        .iter()
        .enumerate()
        .position(|(k, &d)| s.powi(k as i32 + 1) * d <= 0.0)
        .map(|k| format!("Delta{} <= 0", k + 1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: matrices with known characteristic polynomials: a companion matrix (its
    /// last row is the polynomial), a triangular one (the product of (s - diagonal)), and a
    /// similarity transform of the companion (same polynomial).
    #[test]
    fn characteristic_polynomial_of_known_matrices() {
        // s^4 + 2 s^3 - 13 s^2 - 14 s + 24 = (s - 1)(s + 2)(s - 3)(s + 4)
        let want = [1.0, 2.0, -13.0, -14.0, 24.0];
        #[rustfmt::skip]
        let c = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            -24.0, 14.0, 13.0, -2.0,
        ]);
        let t = DMatrix::from_fn(4, 4, |i, j| 1.0 / (1.0 + i as f64 + 2.0 * j as f64));
        let similar = &t * &c * t.clone().try_inverse().unwrap();
        for m in [c, similar] {
            let got = characteristic_polynomial(&m);
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-9 * 24.0, "{got:?}");
            }
        }
        #[rustfmt::skip]
        let tri = DMatrix::from_row_slice(3, 3, &[
            2.0, 5.0, -1.0,
            0.0, -3.0, 7.0,
            0.0, 0.0, 0.5,
        ]);
        // (s - 2)(s + 3)(s - 0.5) = s^3 + 0.5 s^2 - 6.5 s + 3
        let got = characteristic_polynomial(&tri);
        for (g, w) in got.iter().zip([1.0, 0.5, -6.5, 3.0]) {
            assert!((g - w).abs() < 1e-13, "{got:?}");
        }
    }

    /// Oracle: the determinants written out by hand for n = 4 (MODEL.md §5):
    /// D2 = a1 a2 - a0 a3, D3 = a1 a2 a3 - a0 a3^2 - a1^2 a4, D4 = a4 D3.
    #[test]
    fn hurwitz_determinants_by_hand() {
        let d = hurwitz(&[1.0, 2.0, 3.0, 4.0, 5.0]);
        for (g, w) in d.iter().zip([2.0, 2.0, -12.0, -60.0]) {
            assert!((g - w).abs() < 1e-12, "{d:?}");
        }
        assert_eq!(
            routh_hurwitz(&[1.0, 2.0, 3.0, 4.0, 5.0], &d).unwrap(),
            "Delta3 <= 0"
        );
        // (s + 1)^3: all positive.
        let a = [1.0, 3.0, 3.0, 1.0];
        assert_eq!(routh_hurwitz(&a, &hurwitz(&a)), None);
        assert_eq!(
            routh_hurwitz(&[1.0, 3.0, -3.0, 1.0], &[3.0, -10.0, -10.0]).unwrap(),
            "a2 <= 0"
        );
    }
}

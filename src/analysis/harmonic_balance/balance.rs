//! The discretised balance R(A, Omega) = L(Omega) A + N(A) - F of one model (AFT for the
//! cubic spring), its Jacobians, Newton at fixed Omega and the finishing of a solution.

use super::{HbOptions, HbSolution, MAX_FLOQUET_STEPS};
use crate::analysis::floquet;
use crate::analysis::trig::half_range;
use crate::error::{Error, Result};
use crate::model::{Maglev, Variant};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// The discretised balance of one model: residual R(A, Omega) and its derivatives.
#[derive(Debug, Clone)]
pub(crate) struct Balance {
    m: Maglev,
    opts: HbOptions,
    /// Basis functions per coefficient (2H + 1).
    nb: usize,
    /// Basis sampled at the AFT points, time_samples x nb.
    basis: DMatrix<f64>,
    /// DFT projection onto the basis coefficients, nb x time_samples.
    proj: DMatrix<f64>,
}

impl Balance {
    /// Checks the model and options and precomputes the AFT matrices.
    pub(crate) fn new(m: &Maglev, opts: &HbOptions) -> Result<Balance> {
        opts.validate()?;
        if m.variant != Variant::Linearized {
            return Err(Error::invalid(
                "variant",
                format!(
                    "\"{}\" is not supported: harmonic balance is implemented for the \
                     linearized model only (its only nonlinearity is the cubic spring); allowed: \
                     \"linearized\"",
                    m.variant.name()
                ),
            ));
        }
        let (h, ns) = (opts.harmonics, opts.time_samples);
        let nb = 2 * h + 1;
        let mut basis = DMatrix::zeros(ns, nb);
        let mut proj = DMatrix::zeros(nb, ns);
        for j in 0..ns {
            let th = 2.0 * PI * j as f64 / ns as f64;
            basis[(j, 0)] = 1.0;
            proj[(0, j)] = 1.0 / ns as f64;
            for k in 1..=h {
                let (s, c) = (k as f64 * th).sin_cos();
                basis[(j, k)] = c;
                basis[(j, h + k)] = s;
                proj[(k, j)] = 2.0 * c / ns as f64;
                proj[(h + k, j)] = 2.0 * s / ns as f64;
            }
        }
        Ok(Balance {
            m: *m,
            opts: *opts,
            nb,
            basis,
            proj,
        })
    }

    /// Number of unknown coefficients 2 (2H + 1).
    pub(crate) fn size(&self) -> usize {
        2 * self.nb
    }

    /// Residual scale 1 + f of the convergence test.
    pub(crate) fn tolerance(&self) -> f64 {
        self.opts.tol * (1.0 + self.m.c.f.abs())
    }

    /// Newton iterations allowed per solve.
    pub(crate) fn max_iter(&self) -> usize {
        self.opts.max_iter
    }

    /// (M, C, K) of MODEL.md §3.1 as 2 x 2 arrays.
    fn mck(&self) -> [[[f64; 2]; 2]; 3] {
        let c = &self.m.c;
        [
            [[c.gam, 0.0], [c.mu, c.mu]],
            [[c.dl, -c.ze], [0.0, c.ze]],
            [[c.kap, -1.0], [0.0, 1.0]],
        ]
    }

    /// The linear operator of the balance at `omega` and its derivative in omega.
    fn linear(&self, omega: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let [mm, cc, kk] = self.mck();
        let (nb, h) = (self.nb, self.opts.harmonics);
        let n = self.size();
        let (mut l, mut dl) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        for e in 0..2 {
            for d in 0..2 {
                let (r, c) = (e * nb, d * nb);
                l[(r, c)] = kk[e][d];
                for k in 1..=h {
                    let kf = k as f64;
                    let diag = kk[e][d] - omega * omega * kf * kf * mm[e][d];
                    let cross = omega * kf * cc[e][d];
                    let (ck, sk) = (k, h + k);
                    l[(r + ck, c + ck)] = diag;
                    l[(r + sk, c + sk)] = diag;
                    l[(r + ck, c + sk)] = cross;
                    l[(r + sk, c + ck)] = -cross;
                    let ddiag = -2.0 * omega * kf * kf * mm[e][d];
                    dl[(r + ck, c + ck)] = ddiag;
                    dl[(r + sk, c + sk)] = ddiag;
                    dl[(r + ck, c + sk)] = kf * cc[e][d];
                    dl[(r + sk, c + ck)] = -kf * cc[e][d];
                }
            }
        }
        (l, dl)
    }

    /// v at the AFT points.
    fn v_samples(&self, a: &DVector<f64>) -> DVector<f64> {
        &self.basis * a.rows(self.nb, self.nb)
    }

    /// Residual R = L(omega) A + N(A) - F.
    pub(crate) fn residual(&self, a: &DVector<f64>, omega: f64) -> DVector<f64> {
        let al = self.m.c.al;
        let nl = &self.proj * self.v_samples(a).map(|v| al * v * v * v);
        let mut r = self.linear(omega).0 * a;
        let nb = self.nb;
        for b in 0..nb {
            r[b] -= nl[b];
            r[nb + b] += nl[b];
        }
        r[1] -= self.m.c.f;
        r
    }

    /// dR/dA and dR/domega at (A, omega).
    pub(crate) fn jacobian(&self, a: &DVector<f64>, omega: f64) -> (DMatrix<f64>, DVector<f64>) {
        let (l, dl) = self.linear(omega);
        let v = self.v_samples(a);
        let mut w = self.basis.clone();
        for (j, vj) in v.iter().enumerate() {
            w.row_mut(j).scale_mut(3.0 * self.m.c.al * vj * vj);
        }
        let kn = &self.proj * w;
        let nb = self.nb;
        let mut j = l;
        for r in 0..nb {
            for c in 0..nb {
                j[(r, nb + c)] -= kn[(r, c)];
                j[(nb + r, nb + c)] += kn[(r, c)];
            }
        }
        (j, dl * a)
    }

    /// Newton at fixed omega from `a`; returns the coefficients or a convergence error.
    pub(crate) fn newton(&self, mut a: DVector<f64>, omega: f64) -> Result<DVector<f64>> {
        let fail = |hint: &str| Error::NoConvergence {
            what: format!("harmonic balance Newton (H = {})", self.opts.harmonics),
            omega,
            hint: hint.to_string(),
        };
        for _ in 0..=self.opts.max_iter {
            let r = self.residual(&a, omega);
            let rn = r.amax();
            if !rn.is_finite() {
                return Err(fail(
                    "the iterate became non-finite; start from a closer guess",
                ));
            }
            if rn <= self.tolerance() {
                return Ok(a);
            }
            let (j, _) = self.jacobian(&a, omega);
            let da = j
                .lu()
                .solve(&r)
                .ok_or_else(|| fail("singular Jacobian (fold?); use continue_branch"))?;
            a -= da;
        }
        Err(fail(
            "raise hb.max_iter or start from a closer guess (continuation)",
        ))
    }

    /// RK4 steps per period of the Floquet check at `omega`: enough for steps of at most
    /// `floquet_max_step`, at least `floquet_steps`, at most [`MAX_FLOQUET_STEPS`].
    fn floquet_steps(&self, omega: f64) -> Result<u32> {
        let h = self.opts.floquet_max_step;
        let need = (2.0 * PI / (omega * h)).ceil();
        if need > MAX_FLOQUET_STEPS as f64 {
            let min = 2.0 * PI / (h * MAX_FLOQUET_STEPS as f64);
            return Err(Error::OutOfRange {
                field: "omega".into(),
                value: omega.to_string(),
                allowed: format!(
                    ">= {min:.4} for the Floquet check with hb.floquet_max_step = {h} (at most \
                     {MAX_FLOQUET_STEPS} RK4 steps per period)"
                ),
            });
        }
        Ok((need as u32).max(self.opts.floquet_steps))
    }

    /// Amplitudes and Floquet stability of the converged coefficients `a` at `omega`.
    pub(crate) fn finish(&self, a: DVector<f64>, omega: f64) -> Result<HbSolution> {
        let nb = self.nb;
        let grid = self.opts.amplitude_grid;
        let amplitude_u = half_range(&a.as_slice()[..nb], grid);
        let amplitude_v = half_range(&a.as_slice()[nb..], grid);
        let mut m = self.m;
        m.c.omega = omega;
        let steps = self.floquet_steps(omega)?;
        let mut sol = HbSolution {
            omega,
            coeffs: a,
            amplitude_u,
            amplitude_v,
            multipliers: vec![],
            multiplier_max: 0.0,
            stable: false,
        };
        let s0 = sol.initial_state();
        sol.multipliers =
            floquet::floquet_multipliers(&m, &s0, steps).map_err(|e| Error::NoConvergence {
                what: format!(
                    "the Floquet check of the harmonic-balance solution (H = {})",
                    self.opts.harmonics
                ),
                omega,
                hint: format!(
                    "{e}; the truncated balance is far from a true orbit here: raise the number \
                     of harmonics"
                ),
            })?;
        sol.multiplier_max = floquet::max_modulus(&sol.multipliers);
        sol.stable = floquet::is_stable(&sol.multipliers, self.opts.stability_tol);
        Ok(sol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the closed-form count ceil(2 pi / (Omega h)) within [floquet_steps, MAX].
    #[test]
    fn floquet_step_count_is_bounded() {
        let m = Maglev::new(Variant::Linearized, &crate::model::Params::default());
        let bal = Balance::new(&m, &HbOptions::default()).unwrap();
        assert_eq!(bal.floquet_steps(1.0).unwrap(), 629);
        assert_eq!(bal.floquet_steps(100.0).unwrap(), 400);
        assert_eq!(bal.floquet_steps(0.0315).unwrap(), 19_947);
        match bal.floquet_steps(1e-3) {
            Err(Error::OutOfRange { field, .. }) => assert_eq!(field, "omega"),
            other => panic!("expected OutOfRange, got {other:?}"),
        }
    }

    /// Oracle: central finite differences of the residual.
    #[test]
    fn jacobian_matches_finite_differences() {
        let p = crate::model::Params::default();
        let m = Maglev::new(Variant::Linearized, &p);
        let opts = HbOptions {
            harmonics: 3,
            time_samples: 16,
            ..HbOptions::default()
        };
        let bal = Balance::new(&m, &opts).unwrap();
        let a = DVector::from_fn(bal.size(), |i, _| 0.3 + (i as f64 * 1.7).sin() * 4.0);
        let om = 1.3;
        let (j, dom) = bal.jacobian(&a, om);
        let d = 1e-6;
        for c in 0..bal.size() {
            let (mut ap, mut am) = (a.clone(), a.clone());
            ap[c] += d;
            am[c] -= d;
            let fd = (bal.residual(&ap, om) - bal.residual(&am, om)) / (2.0 * d);
            assert!((fd - j.column(c)).amax() < 1e-6 * j.amax(), "column {c}");
        }
        let fd = (bal.residual(&a, om + d) - bal.residual(&a, om - d)) / (2.0 * d);
        assert!((fd - &dom).amax() < 1e-6 * dom.amax());
        assert!(Balance::new(
            &m,
            &HbOptions {
                time_samples: 12,
                ..opts
            }
        )
        .is_err());
    }
}

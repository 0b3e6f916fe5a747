//! Incremental harmonic balance (Lau-Cheung, MODEL.md §4) for the periodic response of the
//! linearised model (3) to the sinusoidal force f cos(Omega tau).
//!
//! With theta = Omega tau, u and v are truncated Fourier series with H harmonics and the DC
//! term, coefficients ordered `[a0, a1..aH, b1..bH]` (u first, then v) like MODEL.md's
//! Cs = [1, cos th, ..., cos H th, sin th, ..., sin H th]. The Galerkin equations of §4.4 are
//! imposed as balances of Fourier coefficients (the same equations with rows divided by pi,
//! or 2 pi for DC). The linear part is exact in the frequency domain; the cubic spring and
//! its Jacobian are evaluated by alternating frequency/time (AFT) on `time_samples` points,
//! exact for more than 4H samples. Only the sinusoid drives the balance: shock and bump
//! inputs are ignored, as in the sweep kernel `rk4_step_table`.

use crate::analysis::floquet;
use crate::analysis::trig::{half_range, trig_eval};
use crate::error::{Error, Result};
use crate::model::{Maglev, State, Variant};
use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::PI;

/// Most RK4 steps per period for one monodromy matrix. With the default step 0.01 this
/// admits Omega >= 2 pi / 200 ~ 0.031 (the Jacobian's fastest eigenvalues have |lambda| ~ 5
/// for the paper's parameter sets, so h = 0.01 resolves them with |lambda h| ~ 0.05).
pub const MAX_FLOQUET_STEPS: u32 = 20_000;

/// Settings of the balance and of the stability check of each solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HbOptions {
    /// Harmonics H besides the DC term (MODEL.md §9.10: the paper's H is unknown).
    pub harmonics: usize,
    /// AFT time samples per period; must exceed 4H.
    pub time_samples: usize,
    /// Theta points on which the amplitude (max - min)/2 is read before polishing.
    pub amplitude_grid: usize,
    /// Newton stops when max |residual| <= tol (1 + f).
    pub tol: f64,
    /// Newton iterations allowed per solve.
    pub max_iter: usize,
    /// Smallest number of RK4 steps per period for the monodromy matrix.
    pub floquet_steps: u32,
    /// Largest RK4 step (normalised time) for the monodromy matrix. The step count
    /// max(floquet_steps, T / floquet_max_step) grows as 1/Omega; beyond
    /// [`MAX_FLOQUET_STEPS`] the solution is refused (an error naming the smallest Omega).
    pub floquet_max_step: f64,
    /// A solution is stable when every Floquet multiplier has |mu| < 1 + stability_tol.
    pub stability_tol: f64,
}

impl Default for HbOptions {
    fn default() -> Self {
        HbOptions {
            harmonics: 5,
            time_samples: 64,
            amplitude_grid: 512,
            tol: 1e-10,
            max_iter: 20,
            floquet_steps: 400,
            floquet_max_step: 0.01,
            stability_tol: 1e-6,
        }
    }
}

impl HbOptions {
    /// Checks every field; errors name `hb.<field>`.
    pub fn validate(&self) -> Result<()> {
        let range = |field: &str, value: String, allowed: String| Error::OutOfRange {
            field: format!("hb.{field}"),
            value,
            allowed,
        };
        let h = self.harmonics;
        if !(1..=64).contains(&h) {
            return Err(range("harmonics", h.to_string(), "1..=64".into()));
        }
        if self.time_samples <= 4 * h || self.time_samples > 8192 {
            let allowed = format!("{}..=8192 (more than 4 * harmonics)", 4 * h + 1);
            return Err(range(
                "time_samples",
                self.time_samples.to_string(),
                allowed,
            ));
        }
        if !(16..=65536).contains(&self.amplitude_grid) {
            let v = self.amplitude_grid.to_string();
            return Err(range("amplitude_grid", v, "16..=65536".into()));
        }
        if !(self.tol > 0.0 && self.tol < 1e-2) {
            return Err(range("tol", self.tol.to_string(), "(0, 1e-2)".into()));
        }
        if !(1..=200).contains(&self.max_iter) {
            return Err(range(
                "max_iter",
                self.max_iter.to_string(),
                "1..=200".into(),
            ));
        }
        if self.floquet_steps < floquet::MIN_STEPS {
            let allowed = format!(">= {}", floquet::MIN_STEPS);
            return Err(range(
                "floquet_steps",
                self.floquet_steps.to_string(),
                allowed,
            ));
        }
        if !(self.floquet_max_step > 0.0 && self.floquet_max_step <= 1.0) {
            let v = self.floquet_max_step.to_string();
            return Err(range("floquet_max_step", v, "(0, 1]".into()));
        }
        if !(self.stability_tol >= 0.0 && self.stability_tol < 0.1) {
            let v = self.stability_tol.to_string();
            return Err(range("stability_tol", v, "[0, 0.1)".into()));
        }
        Ok(())
    }
}

/// One periodic solution of the balance.
#[derive(Debug, Clone, PartialEq)]
pub struct HbSolution {
    /// Normalised forcing frequency.
    pub omega: f64,
    /// Fourier coefficients, u then v, each `[a0, a1..aH, b1..bH]`.
    pub coeffs: DVector<f64>,
    /// (max - min)/2 of u(theta) (frame), read on the fine grid and polished by Newton.
    pub amplitude_u: f64,
    /// (max - min)/2 of v(theta) (relative spring displacement).
    pub amplitude_v: f64,
    /// Floquet multipliers from the reconstructed state at theta = 0, largest first.
    pub multipliers: Vec<Complex<f64>>,
    /// Largest multiplier modulus.
    pub multiplier_max: f64,
    /// Whether every multiplier lies inside the unit circle (up to `stability_tol`).
    pub stable: bool,
}

impl HbSolution {
    /// Coefficients of u (`dof` 0) or v (`dof` 1).
    pub fn dof_coeffs(&self, dof: usize) -> &[f64] {
        let nb = self.coeffs.len() / 2;
        &self.coeffs.as_slice()[dof * nb..(dof + 1) * nb]
    }

    /// The state (u, u', v, v') at theta = 0 (tau = 0, forcing phase 0).
    pub fn initial_state(&self) -> State {
        let (u, v) = (self.dof_coeffs(0), self.dof_coeffs(1));
        let (u0, du) = trig_eval(u, 0.0);
        let (v0, dv) = trig_eval(v, 0.0);
        State::new(u0.0, self.omega * du, v0.0, self.omega * dv)
    }
}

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
                "harmonic balance is implemented for the linearized model only (its only \
                 nonlinearity is the cubic spring); use variant = \"linearized\"",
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
        sol.multipliers = floquet::floquet_multipliers(&m, &sol.initial_state(), steps)?;
        sol.multiplier_max = floquet::max_modulus(&sol.multipliers);
        sol.stable = floquet::is_stable(&sol.multipliers, self.opts.stability_tol);
        Ok(sol)
    }
}

/// The periodic solution at normalised frequency `omega` by Newton from `guess` (the
/// coefficients of a nearby solution, e.g. [`HbSolution::coeffs`]; `None` starts from zero,
/// whose first step is the linear response). `m.c.omega` is ignored.
pub fn solve_at(
    m: &Maglev,
    omega: f64,
    guess: Option<&DVector<f64>>,
    opts: &HbOptions,
) -> Result<HbSolution> {
    if !(omega.is_finite() && omega > 0.0) {
        return Err(Error::OutOfRange {
            field: "omega".into(),
            value: omega.to_string(),
            allowed: "> 0".into(),
        });
    }
    let bal = Balance::new(m, opts)?;
    let a = match guess {
        Some(g) if g.len() != bal.size() => {
            return Err(Error::invalid(
                "guess",
                format!(
                    "{} coefficients given, {} needed for {} harmonics",
                    g.len(),
                    bal.size(),
                    opts.harmonics
                ),
            ))
        }
        Some(g) => g.clone(),
        None => DVector::zeros(bal.size()),
    };
    let a = bal.newton(a, omega)?;
    bal.finish(a, omega)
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

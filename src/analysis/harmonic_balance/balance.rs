//! The discretised balance R(A, w) = w D A - P f(B A, theta) of one model at one parameter
//! point (AFT: B samples the series, P projects samples on the basis), its Jacobians,
//! Newton at fixed w and the finishing of a solution (amplitudes, Floquet stability).

use super::{HbOptions, HbSolution, MAX_FLOQUET_STEPS};
use crate::analysis::floquet;
use crate::analysis::trig::half_range;
use crate::error::{Error, Result};
use crate::model::{Evaluator, Model};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// The discretised balance of one model: residual R(A, w) and its derivatives.
#[derive(Debug, Clone)]
pub(crate) struct Balance<'m> {
    model: &'m Model,
    /// The parameter point; the forcing frequency (entry `freq`) is replaced per solve.
    values: Vec<f64>,
    /// Index of the parameter that is the forcing frequency.
    freq: usize,
    opts: HbOptions,
    /// Number of states n.
    n: usize,
    /// Basis functions per state (2H + 1).
    nb: usize,
    /// Basis sampled at the AFT points, time_samples x nb.
    basis: DMatrix<f64>,
    /// DFT projection onto the basis coefficients, nb x time_samples.
    proj: DMatrix<f64>,
    /// Residual scale of the convergence test, 1 + max |f(0, theta_j)|.
    scale: f64,
}

/// The index of the parameter that `model`'s forcing frequency is, or an error saying why
/// the model cannot be balanced.
pub(crate) fn frequency_parameter(model: &Model) -> Result<usize> {
    let Some(forcing) = &model.definition().forcing else {
        return Err(Error::invalid(
            "model",
            format!(
                "model {} has no periodic forcing; harmonic balance needs one (a [forcing] \
                 table whose frequency is a parameter)",
                model.name()
            ),
        ));
    };
    let text = forcing.frequency.text.trim();
    model.param_index(text).map_err(|_| {
        Error::invalid(
            "model",
            format!(
                "model {}: the forcing frequency '{text}' is not a parameter; harmonic balance \
                 continues in the forcing frequency, so [forcing] frequency must name one",
                model.name()
            ),
        )
    })
}

impl<'m> Balance<'m> {
    /// Checks the model, values and options and precomputes the AFT matrices.
    pub(crate) fn new(model: &'m Model, values: &[f64], opts: &HbOptions) -> Result<Balance<'m>> {
        opts.validate()?;
        let freq = frequency_parameter(model)?;
        model.check(values)?;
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
        let mut bal = Balance {
            model,
            values: values.to_vec(),
            freq,
            opts: *opts,
            n: model.n_states(),
            nb,
            basis,
            proj,
            scale: 1.0,
        };
        let zero = DVector::zeros(bal.size());
        let f0 = bal.samples(&zero, values[freq], bal.n, |ev, t, x, trig, out| {
            ev.deriv_table(t, x, trig, out)
        });
        bal.scale = 1.0 + f0.amax();
        Ok(bal)
    }

    /// Number of unknown coefficients n (2H + 1).
    pub(crate) fn size(&self) -> usize {
        self.n * self.nb
    }

    /// Residual bound of the convergence test.
    pub(crate) fn tolerance(&self) -> f64 {
        self.opts.tol * self.scale
    }

    /// Newton iterations allowed per solve.
    pub(crate) fn max_iter(&self) -> usize {
        self.opts.max_iter
    }

    /// Checks a forcing frequency against the parameter's range; errors name the parameter.
    pub(crate) fn check_omega(&self, omega: f64) -> Result<()> {
        let p = &self.model.params()[self.freq];
        let mut v = self.values.clone();
        v[self.freq] = omega;
        if !(omega.is_finite() && omega > 0.0) {
            return Err(Error::OutOfRange {
                field: format!("params.{}", p.name.name),
                value: omega.to_string(),
                allowed: format!("> 0 and in [{}, {}]", p.min, p.max),
            });
        }
        self.model.check(&v)
    }

    /// The coefficients of the constant state at the model's equilibrium guess (the start
    /// of a solve without a guess).
    pub(crate) fn start(&self) -> DVector<f64> {
        let mut a = DVector::zeros(self.size());
        let x = self.evaluator(self.values[self.freq]).equilibrium_guess();
        for (i, xi) in x.into_iter().enumerate() {
            a[i * self.nb] = xi;
        }
        a
    }

    /// The model at forcing frequency `omega`.
    fn evaluator(&self, omega: f64) -> Evaluator<'m> {
        let mut v = self.values.clone();
        v[self.freq] = omega;
        self.model.evaluator(&v)
    }

    /// The coefficients `a` as an nb x n matrix (column i = state i).
    fn columns(&self, a: &DVector<f64>) -> DMatrix<f64> {
        DMatrix::from_column_slice(self.nb, self.n, a.as_slice())
    }

    /// `eval(ev, t_j, x_j, trig_j, out_j)` at every AFT phase theta_j (t_j = theta_j / w),
    /// rows of a time_samples x m matrix (m = the output length, n or n^2).
    fn samples(
        &self,
        a: &DVector<f64>,
        omega: f64,
        m: usize,
        eval: impl Fn(&mut Evaluator, f64, &[f64], [f64; 2], &mut [f64]),
    ) -> DMatrix<f64> {
        let ns = self.opts.time_samples;
        let xs = &self.basis * self.columns(a);
        let mut ev = self.evaluator(omega);
        let (mut x, mut out) = (vec![0.0; self.n], vec![0.0; m]);
        let mut res = DMatrix::zeros(ns, m);
        for j in 0..ns {
            let th = 2.0 * PI * j as f64 / ns as f64;
            x.iter_mut().enumerate().for_each(|(i, v)| *v = xs[(j, i)]);
            eval(&mut ev, th / omega, &x, [th.cos(), th.sin()], &mut out);
            res.row_mut(j).copy_from_slice(&out);
        }
        res
    }

    /// d/dtheta of the series `a` (coefficient k of cos from k b_k, of sin from -k a_k).
    fn derivative(&self, a: &DVector<f64>) -> DVector<f64> {
        let h = self.opts.harmonics;
        let mut d = DVector::zeros(a.len());
        for i in 0..self.n {
            let o = i * self.nb;
            for k in 1..=h {
                d[o + k] = k as f64 * a[o + h + k];
                d[o + h + k] = -(k as f64) * a[o + k];
            }
        }
        d
    }

    /// P f(B A, theta) at `omega`, flattened like the coefficients.
    fn projected_rhs(&self, a: &DVector<f64>, omega: f64) -> DVector<f64> {
        let f = self.samples(a, omega, self.n, |ev, t, x, trig, out| {
            ev.deriv_table(t, x, trig, out)
        });
        let pf = &self.proj * f;
        DVector::from_column_slice(pf.as_slice())
    }

    /// Residual R = w D A - P f(B A, theta).
    pub(crate) fn residual(&self, a: &DVector<f64>, omega: f64) -> DVector<f64> {
        self.derivative(a) * omega - self.projected_rhs(a, omega)
    }

    /// dR/dA and dR/dw at (A, w). dR/dA: block (i, l) is w D delta_il - P diag(J_il) B
    /// with the exact Jacobian J at the AFT points; dR/dw = D A minus the central
    /// difference of P f in w (exactly 0 when f depends on w through theta only).
    pub(crate) fn jacobian(&self, a: &DVector<f64>, omega: f64) -> (DMatrix<f64>, DVector<f64>) {
        let (n, nb, h) = (self.n, self.nb, self.opts.harmonics);
        let jac = self.samples(a, omega, n * n, |ev, t, x, trig, out| {
            ev.jacobian_table(t, x, trig, out)
        });
        let mut j = DMatrix::zeros(self.size(), self.size());
        let mut w = self.basis.clone();
        for i in 0..n {
            for l in 0..n {
                let col = jac.column(i * n + l);
                if col.iter().all(|&v| v == 0.0) {
                    continue;
                }
                w.copy_from(&self.basis);
                for (r, &v) in col.iter().enumerate() {
                    w.row_mut(r).scale_mut(v);
                }
                let block = &self.proj * &w;
                j.view_mut((i * nb, l * nb), (nb, nb))
                    .zip_apply(&block, |o, b| *o -= b);
            }
            for k in 1..=h {
                let (o, kf) = (i * nb, k as f64 * omega);
                j[(o + k, o + h + k)] += kf;
                j[(o + h + k, o + k)] -= kf;
            }
        }
        let d = 1e-6 * omega;
        let df = (self.projected_rhs(a, omega + d) - self.projected_rhs(a, omega - d)) / (2.0 * d);
        (j, self.derivative(a) - df)
    }

    /// Newton at fixed omega from `a`; returns the coefficients or a convergence error.
    pub(crate) fn newton(&self, mut a: DVector<f64>, omega: f64) -> Result<DVector<f64>> {
        let fail = |hint: &str| Error::NoConvergence {
            what: format!(
                "harmonic balance Newton (model {}, H = {})",
                self.model.name(),
                self.opts.harmonics
            ),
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
            let da = j.lu().solve(&r).ok_or_else(|| {
                fail(
                    "singular Jacobian: at a fold (continue from a nearby solution with \
                         continue_branch) or where the model is singular (lower the forcing)",
                )
            })?;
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
        let amplitudes = (0..self.n)
            .map(|i| half_range(&a.as_slice()[i * nb..(i + 1) * nb], grid))
            .collect();
        let steps = self.floquet_steps(omega)?;
        let mut sol = HbSolution {
            omega,
            coeffs: a,
            amplitudes,
            multipliers: vec![],
            multiplier_max: 0.0,
            stable: false,
        };
        let x0 = sol.initial_state();
        let mut ev = self.evaluator(omega);
        sol.multipliers = floquet::floquet_multipliers(&mut ev, &x0, steps).map_err(|e| {
            Error::NoConvergence {
                what: format!(
                    "the Floquet check of the harmonic-balance solution (model {}, H = {})",
                    self.model.name(),
                    self.opts.harmonics
                ),
                omega,
                hint: format!(
                    "{e}; the truncated balance is far from a true orbit here: raise the \
                     number of harmonics"
                ),
            }
        })?;
        sol.multiplier_max = floquet::max_modulus(&sol.multipliers);
        sol.stable = floquet::is_stable(&sol.multipliers, self.opts.stability_tol);
        Ok(sol)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Params, Variant};

    fn maglev() -> (&'static Model, Vec<f64>) {
        let model = Variant::Linearized.model();
        (model, Params::default().values_for(model))
    }

    /// Oracle: the closed-form count ceil(2 pi / (Omega h)) within [floquet_steps, MAX].
    #[test]
    fn floquet_step_count_is_bounded() {
        let (model, values) = maglev();
        let bal = Balance::new(model, &values, &HbOptions::default()).unwrap();
        assert_eq!(bal.floquet_steps(1.0).unwrap(), 629);
        assert_eq!(bal.floquet_steps(100.0).unwrap(), 400);
        assert_eq!(bal.floquet_steps(0.0315).unwrap(), 19_947);
        match bal.floquet_steps(1e-3) {
            Err(Error::OutOfRange { field, .. }) => assert_eq!(field, "omega"),
            other => panic!("expected OutOfRange, got {other:?}"),
        }
    }

    /// Oracle: central finite differences of the residual, for the maglev model and for the
    /// Duffing oscillator (whose forcing frequency enters only through theta).
    #[test]
    fn jacobian_matches_finite_differences() {
        let opts = HbOptions {
            harmonics: 3,
            time_samples: 16,
            ..HbOptions::default()
        };
        let duffing = crate::model::bundled("duffing").unwrap();
        let (model, values) = maglev();
        for (model, values) in [(model, values), (&duffing, duffing.defaults())] {
            let bal = Balance::new(model, &values, &opts).unwrap();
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
            let few = HbOptions {
                time_samples: 12,
                ..opts
            };
            assert!(Balance::new(model, &values, &few).is_err());
        }
    }

    /// An autonomous model is refused with a message naming it and saying why.
    #[test]
    fn unforced_model_is_refused() {
        let lorenz = crate::model::bundled("lorenz").unwrap();
        match Balance::new(&lorenz, &lorenz.defaults(), &HbOptions::default()) {
            Err(Error::Invalid { field, message }) => {
                assert_eq!(field, "model");
                assert!(
                    message.contains(
                        "model lorenz has no periodic forcing; harmonic balance needs one"
                    ),
                    "{message}"
                );
            }
            other => panic!("expected Invalid, got {other:?}"),
        }
    }
}

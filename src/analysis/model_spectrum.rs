//! The Lyapunov spectrum of any model (CPU, f64): all n exponents by the tangent method
//! with the model's exact Jacobian, re-orthonormalised by modified Gram-Schmidt (QR).
//!
//! Forced models are averaged over whole forcing periods, autonomous ones over model time;
//! both are re-orthonormalised every [`RENORM_STEPS`] steps, so that stiff models (the
//! forced van der Pol oscillator) do not lose the contracting directions to rounding. The state and the n
//! tangent vectors advance together by RK4 on (x' = f(t, x), Y' = J(t, x) Y), with J taken
//! at the same stage states as f, so the tangent map is the exact derivative of the RK4 step.

use super::spectrum::kaplan_yorke;
use crate::error::{Error, Result};
use crate::model::{check_range, Evaluator, Model};
use nalgebra::DMatrix;

/// Steps between re-orthonormalisations.
pub const RENORM_STEPS: u64 = 10;

/// Most RK4 steps one spectrum may take (the cost is checked before the work).
pub const MAX_STEPS: f64 = 1e10;

/// Over what the exponents are averaged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Averaging {
    /// Forced models: `periods` forcing periods after `transient` ones, T/`steps_per_period`
    /// RK4 steps.
    Periods {
        /// RK4 steps per forcing period.
        steps_per_period: u32,
        /// Periods integrated and discarded first.
        transient: u32,
        /// Periods averaged.
        periods: u32,
    },
    /// Autonomous models: model time `t_final` after `transient`, RK4 step `dt`.
    Time {
        /// The RK4 step, model time.
        dt: f64,
        /// Time integrated and discarded first.
        transient: f64,
        /// Time averaged.
        t_final: f64,
    },
}

impl Averaging {
    /// Step size, transient steps, averaged steps and steps between re-orthonormalisations
    /// for `ev`'s forcing; errors name the field and its range.
    fn steps(&self, ev: &Evaluator) -> Result<(f64, u64, u64, u64)> {
        match *self {
            Averaging::Periods {
                steps_per_period,
                transient,
                periods,
            } => {
                let w = ev.frequency();
                if w <= 0.0 {
                    return Err(Error::invalid(
                        "--periods",
                        "the model has no forcing: average over time with --t-final",
                    ));
                }
                check_range("steps_per_period", steps_per_period as f64, 4.0, 1e6)?;
                check_range("periods", periods as f64, 1.0, 1e9)?;
                check_range("transient", transient as f64, 0.0, 1e9)?;
                let n = steps_per_period as u64;
                let h = 2.0 * std::f64::consts::PI / w / n as f64;
                Ok((h, transient as u64 * n, periods as u64 * n, RENORM_STEPS))
            }
            Averaging::Time {
                dt,
                transient,
                t_final,
            } => {
                check_range("dt", dt, 1e-9, 1e3)?;
                check_range("t_final", t_final, dt, 1e12)?;
                check_range("transient", transient, 0.0, 1e12)?;
                let steps = |t: f64| (t / dt).round() as u64;
                Ok((dt, steps(transient), steps(t_final).max(1), RENORM_STEPS))
            }
        }
    }

    /// RK4 steps the run takes, for a budget check before the work.
    ///
    /// # Errors
    /// As the field checks of [`model_spectrum`].
    pub fn total_steps(&self, model: &Model, values: &[f64]) -> Result<f64> {
        let (_, a, b, _) = self.steps(&model.evaluator(values))?;
        Ok((a + b) as f64)
    }
}

/// The spectrum of one orbit.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ModelSpectrum {
    /// The n exponents per model time unit, largest first.
    pub exponents: Vec<f64>,
    /// The same per second (times the model's time scale).
    pub per_s: Vec<f64>,
    /// Kaplan-Yorke dimension (of the flow for autonomous models, of the stroboscopic map
    /// for forced ones).
    pub kaplan_yorke: f64,
    /// Model time averaged over.
    pub averaged_time: f64,
}

/// One RK4 step of the state `x` and the tangent matrix `y` (n x n) at time `t`, through
/// `ev`'s right-hand side and exact Jacobian: stage s at t + c_s h from x + c_s h k_(s-1)
/// (c = 0, 1/2, 1/2, 1), weights 1, 2, 2, 1 over 6. Also the monodromy step of
/// [`crate::analysis::floquet`].
pub(crate) fn step(
    ev: &mut Evaluator,
    t: f64,
    x: &mut [f64],
    y: &mut DMatrix<f64>,
    h: f64,
    w: &mut Work,
) {
    let n = x.len();
    w.xs.copy_from_slice(x);
    w.ys.copy_from(y);
    w.sum_x.fill(0.0);
    w.sum_y.fill(0.0);
    for (s, (c, weight)) in [(0.0, 1.0), (0.5, 2.0), (0.5, 2.0), (1.0, 1.0)]
        .into_iter()
        .enumerate()
    {
        let a = c * h;
        if s > 0 {
            for ((xs, xj), kj) in w.xs.iter_mut().zip(x.iter()).zip(&w.k) {
                *xs = xj + kj * a;
            }
            w.ys.copy_from(y);
            w.ys.zip_apply(&w.l, |o, l| *o += l * a);
        }
        ev.deriv(t + a, &w.xs, &mut w.k);
        ev.jacobian(t + a, &w.xs, &mut w.jac);
        for (k, v) in w.jac.iter().enumerate() {
            w.jm[(k / n, k % n)] = *v;
        }
        w.jm.mul_to(&w.ys, &mut w.l);
        for (sx, kj) in w.sum_x.iter_mut().zip(&w.k) {
            *sx += weight * kj;
        }
        w.sum_y.zip_apply(&w.l, |o, l| *o += l * weight);
    }
    for (xj, sx) in x.iter_mut().zip(&w.sum_x) {
        *xj += sx * (h / 6.0);
    }
    y.zip_apply(&w.sum_y, |o, d| *o += d * (h / 6.0));
}

/// Stage buffers of [`step`] (allocated once per run).
pub(crate) struct Work {
    xs: Vec<f64>,
    k: Vec<f64>,
    sum_x: Vec<f64>,
    jac: Vec<f64>,
    jm: DMatrix<f64>,
    ys: DMatrix<f64>,
    l: DMatrix<f64>,
    sum_y: DMatrix<f64>,
}

impl Work {
    /// Buffers for a model of `n` states.
    pub(crate) fn new(n: usize) -> Work {
        Work {
            xs: vec![0.0; n],
            k: vec![0.0; n],
            sum_x: vec![0.0; n],
            jac: vec![0.0; n * n],
            jm: DMatrix::zeros(n, n),
            ys: DMatrix::zeros(n, n),
            l: DMatrix::zeros(n, n),
            sum_y: DMatrix::zeros(n, n),
        }
    }
}

/// Modified Gram-Schmidt on the columns of `y` in place; log |R_jj| into `logs`.
fn orthonormalise(y: &mut DMatrix<f64>, logs: &mut [f64]) {
    for (j, log) in logs.iter_mut().enumerate() {
        for i in 0..j {
            let r = y.column(i).dot(&y.column(j));
            let qi = y.column(i).clone_owned();
            y.column_mut(j).axpy(-r, &qi, 1.0);
        }
        let norm = y.column(j).norm();
        y.column_mut(j).unscale_mut(norm);
        *log = norm.ln();
    }
}

/// All Lyapunov exponents of `model` at `values` along the orbit from `x0` at t = 0.
///
/// # Errors
/// [`Error::OutOfRange`] for a parameter or an averaging field outside its range;
/// [`Error::Invalid`] for `x0` of the wrong length or periods asked of an autonomous model;
/// [`Error::Trajectory`] when the orbit meets a stop condition (no spectrum exists then).
///
/// # References
/// Benettin, Galgani, Giorgilli, Strelcyn, Meccanica 15, 9 and 21 (1980).
pub fn model_spectrum(
    model: &Model,
    values: &[f64],
    x0: &[f64],
    avg: &Averaging,
) -> Result<ModelSpectrum> {
    model.check(values)?;
    let n = model.n_states();
    if x0.len() != n {
        return Err(Error::invalid(
            "initial state",
            format!(
                "model {} has {n} states, got {} values",
                model.name(),
                x0.len()
            ),
        ));
    }
    let mut ev = model.evaluator(values);
    let (h, transient, kept, renorm) = avg.steps(&ev)?;
    let mut x = x0.to_vec();
    let mut y = DMatrix::<f64>::identity(n, n);
    let mut w = Work::new(n);
    let (mut sums, mut logs) = (vec![0.0; n], vec![0.0; n]);
    let total = transient + kept;
    for k in 0..total {
        let t = k as f64 * h;
        step(&mut ev, t, &mut x, &mut y, h, &mut w);
        let end = k + 1;
        if let Some(code) = ev.stop(end as f64 * h, &x) {
            return Err(Error::Trajectory {
                what: model.status_name(code).to_string(),
                t: end as f64 * h / ev.time_scale(),
                hint: "the spectrum needs a bounded orbit: change the parameters or the start"
                    .into(),
            });
        }
        if end % renorm == 0 || end == transient || end == total {
            orthonormalise(&mut y, &mut logs);
            if logs.iter().any(|l| !l.is_finite()) {
                return Err(Error::Trajectory {
                    what: "has a tangent that over- or underflowed".into(),
                    t: end as f64 * h / ev.time_scale(),
                    hint: "shorten the step (--steps-per-period, --dt)".into(),
                });
            }
            if end > transient {
                sums.iter_mut().zip(&logs).for_each(|(s, l)| *s += l);
            }
        }
    }
    let span = kept as f64 * h;
    let mut exponents: Vec<f64> = sums.iter().map(|s| s / span).collect();
    exponents.sort_by(|a, b| b.total_cmp(a));
    let ts = ev.time_scale();
    Ok(ModelSpectrum {
        per_s: exponents.iter().map(|l| l * ts).collect(),
        kaplan_yorke: kaplan_yorke(&exponents),
        exponents,
        averaged_time: span,
    })
}

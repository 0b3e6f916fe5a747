//! Adaptive Dormand-Prince 5(4) with FSAL, a PI step-size controller and exact output times.

use super::{axpy, Flow, Outcome, MAX_DIM};
use crate::error::{Error, Result};
use crate::model::check_range;
use std::fmt;

/// Error tolerances of an adaptive step: component j is scaled by `atol + rtol * |s_j|`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Tolerances {
    /// Relative tolerance, in [0, 1].
    pub rtol: f64,
    /// Absolute tolerance (in the units of the state), > 0.
    pub atol: f64,
}

impl Tolerances {
    /// Checks the ranges; errors name `tolerances.rtol` / `tolerances.atol`.
    pub fn validate(&self) -> Result<()> {
        check_range("tolerances.rtol", self.rtol, 0.0, 1.0)?;
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(Error::OutOfRange {
                field: "tolerances.atol".into(),
                value: self.atol.to_string(),
                allowed: "finite and > 0".into(),
            });
        }
        Ok(())
    }
}

/// Work counters of one adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct Dopri5Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (error above tolerance, or a non-finite trial state).
    pub rejected: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

impl fmt::Display for Dopri5Stats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} accepted, {} rejected steps, {} evaluations",
            self.accepted, self.rejected, self.evaluations
        )
    }
}

/// Adaptive explicit Runge-Kutta of order 5 with embedded order-4 error estimate
/// (Dormand & Prince 1980), the CPU accuracy reference.
///
/// The local error estimate is measured in the RMS norm of `err_j / (atol + rtol *
/// max(|s_j|, |s_new_j|))` and a step is accepted when that norm is <= 1. The step size follows
/// Hairer's PI controller (safety 0.9, factor limited to [0.2, 10], beta = 0.04), starting
/// from Hairer's initial-step guess.
///
/// # References
/// J. R. Dormand, P. J. Prince, J. Comput. Appl. Math. 6, 19-26 (1980); E. Hairer,
/// S. P. Norsett, G. Wanner, Solving Ordinary Differential Equations I, 2nd ed., §II.4-5
/// (code DOPRI5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dopri5 {
    /// Local error tolerances.
    pub tol: Tolerances,
    /// Largest step size (default: unlimited, i.e. the whole interval).
    pub max_step: f64,
    /// Most steps (accepted plus rejected) before giving up (default 1 000 000).
    pub max_steps: usize,
}

// Butcher tableau of Dormand-Prince 5(4) (Hairer-Norsett-Wanner, Table II.5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// Fifth-order weights (= the last stage row, which makes the method FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights: fifth-order minus fourth-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Step-size controller (Hairer's DOPRI5 defaults).
const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
const BETA: f64 = 0.04;
const EXPO: f64 = 0.2 - 0.75 * BETA;

impl Dopri5 {
    /// An integrator with tolerances `tol`, no step-size cap and a budget of 1e6 steps.
    pub fn new(tol: Tolerances) -> Dopri5 {
        Dopri5 {
            tol,
            max_step: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }

    /// Integrates `f` from `(t0, x)` to `t1 >= t0`, with `x` updated in place, calling
    /// `observe(t, x)` at each of `output_times` (non-decreasing, within [t0, t1]); steps are
    /// clipped so that every output time is hit exactly (no interpolation). Discontinuities
    /// of the right-hand side belong in `output_times` too, so that no step straddles them (a
    /// step that ends on a jump may cost a few rejections, since its last stage sees the
    /// value after the jump).
    ///
    /// After each accepted step the flow's stop condition is checked; the integration then
    /// ends with [`Outcome::Stopped`] at that step's time and `x` holds the last good state.
    /// Returns the outcome and the work counters.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] / [`Error::Invalid`] for bad tolerances, limits, times, a
    /// non-finite initial state or a state of the wrong dimension; [`Error::IntegrationFailed`]
    /// with the time reached when the step size underflows (a singularity the stop condition
    /// did not catch) or the step budget is spent.
    pub fn integrate_flow<F: Flow + ?Sized>(
        &self,
        f: &mut F,
        t0: f64,
        x: &mut [f64],
        t1: f64,
        output_times: &[f64],
        mut observe: impl FnMut(f64, &[f64]),
    ) -> Result<(Outcome<F::Stop>, Dopri5Stats)> {
        self.validate(f.dim(), t0, x, t1, output_times)?;
        let n = x.len();
        let tol = self.tol;
        let mut stats = Dopri5Stats::default();
        let mut outputs = output_times.iter().copied().peekable();
        let mut t = t0;
        while outputs.next_if(|&to| to <= t).is_some() {
            observe(t, x);
        }
        if t1 == t0 {
            return Ok((Outcome::Completed, stats));
        }
        let mut w = Work::default();
        f.deriv(t, x, &mut w.k[0][..n]);
        stats.evaluations += 1;
        let h_max = self.max_step.min(t1 - t0);
        let mut h = initial_step(f, t, x, &mut w, h_max, tol, &mut stats);
        let mut err_old: f64 = 1e-4;
        let mut last_rejected = false;
        while t < t1 {
            if stats.accepted + stats.rejected >= self.max_steps {
                return Err(Error::IntegrationFailed {
                    t,
                    reason: format!(
                        "the step budget of {} steps is spent before t = {t1}; raise the \
                         budget or loosen the tolerances",
                        self.max_steps
                    ),
                });
            }
            if h <= 16.0 * f64::EPSILON * t.abs() || h < f64::MIN_POSITIVE {
                return Err(Error::IntegrationFailed {
                    t,
                    reason: format!(
                        "the step size underflowed (h = {h:e}); the solution is probably \
                         singular there"
                    ),
                });
            }
            // Clip to the next output time (or the end) so that it is hit exactly.
            let target = outputs.peek().copied().unwrap_or(t1);
            let clipped = t + h >= target;
            let step = if clipped { target - t } else { h };
            let err = stage_step(f, t, x, &mut w, step, tol);
            stats.evaluations += 6;
            if err.is_finite() && err <= 1.0 {
                let t_new = if clipped { target } else { t + step };
                stats.accepted += 1;
                if let Some(stop) = f.stop(t_new, &w.s_new[..n]) {
                    return Ok((Outcome::Stopped { stop, t: t_new }, stats));
                }
                let fac11 = err.powf(EXPO);
                let fac =
                    (fac11 / err_old.powf(BETA) / SAFETY).clamp(1.0 / MAX_FACTOR, 1.0 / MIN_FACTOR);
                let mut h_new = step / fac;
                if last_rejected {
                    h_new = h_new.min(step);
                }
                // A clipped step says nothing against the step size it was clipped from.
                if clipped {
                    h_new = h_new.max(h);
                }
                h = h_new.min(h_max);
                err_old = err.max(1e-4);
                last_rejected = false;
                t = t_new;
                x.copy_from_slice(&w.s_new[..n]);
                w.k[0] = w.k[6];
                while outputs.next_if(|&to| to <= t).is_some() {
                    observe(t, x);
                }
            } else {
                stats.rejected += 1;
                let shrink = if err.is_finite() {
                    (err.powf(EXPO) / SAFETY).min(1.0 / MIN_FACTOR)
                } else {
                    1.0 / MIN_FACTOR
                };
                h = step / shrink;
                last_rejected = true;
            }
        }
        Ok((Outcome::Completed, stats))
    }

    fn validate(&self, n: usize, t0: f64, s0: &[f64], t1: f64, output_times: &[f64]) -> Result<()> {
        self.tol.validate()?;
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(Error::OutOfRange {
                field: "dopri5.max_step".into(),
                value: self.max_step.to_string(),
                allowed: "> 0".into(),
            });
        }
        if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
            return Err(Error::invalid(
                "t1",
                format!("the end time {t1} must be finite and >= the start time {t0}"),
            ));
        }
        if s0.len() != n || n == 0 || n > MAX_DIM {
            return Err(Error::invalid(
                "s0",
                format!(
                    "the initial state has {} components; the system has {n} (1..={MAX_DIM})",
                    s0.len()
                ),
            ));
        }
        if !s0.iter().all(|x| x.is_finite()) {
            return Err(Error::invalid("s0", "the initial state must be finite"));
        }
        let in_range = output_times.iter().all(|&to| to >= t0 && to <= t1);
        let sorted = output_times.windows(2).all(|w| w[0] <= w[1]);
        if !(in_range && sorted) {
            return Err(Error::invalid(
                "output_times",
                format!("output times must be non-decreasing and within [{t0}, {t1}]"),
            ));
        }
        Ok(())
    }
}

/// The stage vectors of one integration (on the stack; the first n components are used).
struct Work {
    /// Stages k1..k7 (k7 = the derivative at the new state, the next step's k1).
    k: [[f64; MAX_DIM]; 7],
    /// The argument of the next stage.
    y: [f64; MAX_DIM],
    /// The fifth-order state of the last trial step.
    s_new: [f64; MAX_DIM],
}

impl Default for Work {
    fn default() -> Work {
        Work {
            k: [[0.0; MAX_DIM]; 7],
            y: [0.0; MAX_DIM],
            s_new: [0.0; MAX_DIM],
        }
    }
}

/// RMS of `e_j / sc_j` with `sc_j = atol + rtol * max(|a_j|, |b_j|)`.
fn error_norm(e: &[f64], a: &[f64], b: &[f64], tol: Tolerances) -> f64 {
    let sum: f64 = (0..e.len())
        .map(|j| {
            let sc = tol.atol + tol.rtol * a[j].abs().max(b[j].abs());
            (e[j] / sc).powi(2)
        })
        .sum();
    (sum / e.len() as f64).sqrt()
}

/// `out_j = base_j + (sum_i k_i,j a_i) h`, the sum taken left to right.
fn combine(out: &mut [f64], base: &[f64], k: &[[f64; MAX_DIM]; 7], terms: &[(usize, f64)], h: f64) {
    for (j, o) in out.iter_mut().enumerate() {
        let (i0, a0) = terms[0];
        let mut acc = k[i0][j] * a0;
        for &(i, a) in &terms[1..] {
            acc += k[i][j] * a;
        }
        *o = base[j] + acc * h;
    }
}

/// One Dormand-Prince step of size `h` from `(t, s)` with the first stage in `w.k[0]`: the
/// fifth-order state into `w.s_new`, the derivative there (the next step's first stage) into
/// `w.k[6]`; returns the scaled error norm.
fn stage_step<F: Flow + ?Sized>(
    f: &mut F,
    t: f64,
    s: &[f64],
    w: &mut Work,
    h: f64,
    tol: Tolerances,
) -> f64 {
    let n = s.len();
    let zero = [0.0; MAX_DIM];
    axpy(&mut w.y[..n], s, &w.k[0], A21 * h);
    f.deriv(t + C2 * h, &w.y[..n], &mut w.k[1][..n]);
    let rows: [(f64, &[(usize, f64)]); 4] = [
        (C3, &[(0, A31), (1, A32)]),
        (C4, &[(0, A41), (1, A42), (2, A43)]),
        (C5, &[(0, A51), (1, A52), (2, A53), (3, A54)]),
        (1.0, &[(0, A61), (1, A62), (2, A63), (3, A64), (4, A65)]),
    ];
    for (i, (c, terms)) in rows.into_iter().enumerate() {
        combine(&mut w.y[..n], s, &w.k, terms, h);
        f.deriv(t + c * h, &w.y[..n], &mut w.k[i + 2][..n]);
    }
    combine(
        &mut w.s_new[..n],
        s,
        &w.k,
        &[(0, B1), (2, B3), (3, B4), (4, B5), (5, B6)],
        h,
    );
    let (k, s_new) = (&mut w.k, &w.s_new);
    f.deriv(t + h, &s_new[..n], &mut k[6][..n]);
    let mut e = [0.0; MAX_DIM];
    combine(
        &mut e[..n],
        &zero[..n],
        &w.k,
        &[(0, E1), (2, E3), (3, E4), (4, E5), (5, E6), (6, E7)],
        h,
    );
    error_norm(&e[..n], s, &w.s_new[..n], tol)
}

/// Hairer's initial step guess (HNW I, §II.4): from the sizes of the state, its derivative
/// (in `w.k[0]`) and a finite-difference second derivative, so that an Euler step would
/// roughly meet the tolerance; capped at `h_max`.
fn initial_step<F: Flow + ?Sized>(
    f: &mut F,
    t: f64,
    s: &[f64],
    w: &mut Work,
    h_max: f64,
    tol: Tolerances,
    stats: &mut Dopri5Stats,
) -> f64 {
    let n = s.len();
    let f0 = &w.k[0][..n];
    let d0 = error_norm(s, s, s, tol);
    let d1 = error_norm(f0, s, s, tol);
    let h0 = if d0 < 1e-10 || d1 < 1e-10 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(h_max);
    axpy(&mut w.y[..n], s, &w.k[0], h0);
    f.deriv(t + h0, &w.y[..n], &mut w.k[1][..n]);
    stats.evaluations += 1;
    let mut diff = [0.0; MAX_DIM];
    for (j, d) in diff[..n].iter_mut().enumerate() {
        *d = w.k[1][j] - w.k[0][j];
    }
    let d2 = error_norm(&diff[..n], s, s, tol) / h0;
    let der = d1.max(d2);
    let h1 = if der <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / der).powf(0.2)
    };
    (100.0 * h0).min(h1).min(h_max)
}

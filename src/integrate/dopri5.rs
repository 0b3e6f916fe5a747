//! Adaptive Dormand-Prince 5(4) with FSAL, a PI step-size controller and exact output times.

use super::{Outcome, System};
use crate::error::{Error, Result};
use crate::model::check_range;
use nalgebra::SVector;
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

    /// Integrates `sys` from `(t0, s0)` to `t1 >= t0`, calling `observe(t, s)` at each of
    /// `output_times` (non-decreasing, within [t0, t1]); steps are clipped so that every
    /// output time is hit exactly (no interpolation). Discontinuities of the right-hand side
    /// belong in `output_times` too, so that no step straddles them (a step that ends on a
    /// jump may cost a few rejections, since its last stage sees the value after the jump).
    ///
    /// After each accepted step the system's stop condition is checked; the integration then
    /// ends with [`Outcome::Stopped`] at that step's time and returns the last good state.
    /// Returns the final state, the outcome and the work counters.
    ///
    /// # Errors
    /// [`Error::OutOfRange`] / [`Error::Invalid`] for bad tolerances, limits, times or a
    /// non-finite initial state; [`Error::IntegrationFailed`] with the time reached when the
    /// step size underflows (a singularity the stop condition did not catch) or the step
    /// budget is spent.
    pub fn integrate<S: System<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        s0: SVector<f64, N>,
        t1: f64,
        output_times: &[f64],
        mut observe: impl FnMut(f64, &SVector<f64, N>),
    ) -> Result<(SVector<f64, N>, Outcome, Dopri5Stats)> {
        self.validate(t0, &s0, t1, output_times)?;
        let tol = self.tol;
        let mut stats = Dopri5Stats::default();
        let mut outputs = output_times.iter().copied().peekable();
        let (mut t, mut s) = (t0, s0);
        while outputs.next_if(|&to| to <= t).is_some() {
            observe(t, &s);
        }
        if t1 == t0 {
            return Ok((s, Outcome::Completed, stats));
        }
        let mut k1 = sys.deriv(t, &s);
        stats.evaluations += 1;
        let h_max = self.max_step.min(t1 - t0);
        let mut h = initial_step(sys, t, &s, &k1, h_max, tol, &mut stats);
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
            let (s_new, k7, err) = stage_step(sys, t, &s, &k1, step, tol);
            stats.evaluations += 6;
            if err.is_finite() && err <= 1.0 {
                let t_new = if clipped { target } else { t + step };
                stats.accepted += 1;
                if let Some(stop) = sys.stop(t_new, &s_new) {
                    return Ok((s, Outcome::Stopped { stop, t: t_new }, stats));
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
                s = s_new;
                k1 = k7;
                while outputs.next_if(|&to| to <= t).is_some() {
                    observe(t, &s);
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
        Ok((s, Outcome::Completed, stats))
    }

    fn validate<const N: usize>(
        &self,
        t0: f64,
        s0: &SVector<f64, N>,
        t1: f64,
        output_times: &[f64],
    ) -> Result<()> {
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

/// RMS of `e_j / sc_j` with `sc_j = atol + rtol * max(|a_j|, |b_j|)`.
fn error_norm<const N: usize>(
    e: &SVector<f64, N>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
    tol: Tolerances,
) -> f64 {
    let sum: f64 = (0..N)
        .map(|j| {
            let sc = tol.atol + tol.rtol * a[j].abs().max(b[j].abs());
            (e[j] / sc).powi(2)
        })
        .sum();
    (sum / N as f64).sqrt()
}

/// One Dormand-Prince step of size `h` from `(t, s)` with first stage `k1`: the fifth-order
/// state, the derivative there (the next step's first stage) and the scaled error norm.
fn stage_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    s: &SVector<f64, N>,
    k1: &SVector<f64, N>,
    h: f64,
    tol: Tolerances,
) -> (SVector<f64, N>, SVector<f64, N>, f64) {
    let k2 = sys.deriv(t + C2 * h, &(s + k1 * (A21 * h)));
    let k3 = sys.deriv(t + C3 * h, &(s + (k1 * A31 + k2 * A32) * h));
    let k4 = sys.deriv(t + C4 * h, &(s + (k1 * A41 + k2 * A42 + k3 * A43) * h));
    let k5 = sys.deriv(
        t + C5 * h,
        &(s + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
    );
    let k6 = sys.deriv(
        t + h,
        &(s + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
    );
    let s_new = s + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
    let k7 = sys.deriv(t + h, &s_new);
    let e = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
    let err = error_norm(&e, s, &s_new, tol);
    (s_new, k7, err)
}

/// Hairer's initial step guess (HNW I, §II.4): from the sizes of the state, its derivative
/// and a finite-difference second derivative, so that an Euler step would roughly meet the
/// tolerance; capped at `h_max`.
fn initial_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    s: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    h_max: f64,
    tol: Tolerances,
    stats: &mut Dopri5Stats,
) -> f64 {
    let d0 = error_norm(s, s, s, tol);
    let d1 = error_norm(f0, s, s, tol);
    let h0 = if d0 < 1e-10 || d1 < 1e-10 {
        1e-6
    } else {
        0.01 * d0 / d1
    }
    .min(h_max);
    let f1 = sys.deriv(t + h0, &(s + f0 * h0));
    stats.evaluations += 1;
    let d2 = error_norm(&(f1 - f0), s, s, tol) / h0;
    let der = d1.max(d2);
    let h1 = if der <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / der).powf(0.2)
    };
    (100.0 * h0).min(h1).min(h_max)
}

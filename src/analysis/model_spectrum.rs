//! The Lyapunov spectrum of any model over a chosen averaging (CPU, f64): all n exponents
//! by the tangent method ([`tangent`]) with the model's exact Jacobian.
//!
//! Forced models are averaged over whole forcing periods, autonomous ones over model time;
//! both are re-orthonormalised every [`RENORM_STEPS`] steps, so that stiff models (the
//! forced van der Pol oscillator) do not lose the contracting directions to rounding.

use super::orbit::trig_table;
use super::spectrum::{exponents, kaplan_yorke};
use super::tangent::{self, Schedule};
use crate::error::{Error, Result};
use crate::model::{check_range, Evaluator, Model};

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
    model.check_initial_len("initial state", x0)?;
    let n = model.n_states();
    let mut ev = model.evaluator(values);
    let (h, transient, kept, renorm) = avg.steps(&ev)?;
    let table = match avg {
        Averaging::Periods {
            steps_per_period, ..
        } => trig_table(*steps_per_period, true),
        Averaging::Time { .. } => trig_table(1, false),
    };
    let per = (table.len() / 2) as u64;
    let plan = Schedule {
        h,
        table: &table,
        transient: transient / per,
        samples: kept / per,
        renorm,
    };
    let hint = "the spectrum needs a bounded orbit: change the parameters or the start";
    let run = tangent::run(&mut ev, x0, n, &plan, false)
        .map_err(|lost| lost.error(model, ev.time_scale(), hint))?;
    let span = kept as f64 * h;
    let (exponents, per_s) = exponents(&run.logs, span, ev.time_scale());
    Ok(ModelSpectrum {
        per_s,
        kaplan_yorke: kaplan_yorke(&exponents),
        exponents,
        averaged_time: span,
    })
}

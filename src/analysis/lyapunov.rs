//! Largest Lyapunov exponent of one instance of any model by the tangent method
//! ([`tangent`]), with period detection and classification (CPU, f64).
//!
//! The forcing comes from the same table as the orbit and Lyapunov kernels, so the state
//! part is bit for bit the orbit of `analysis::orbit::model_periods`, and the GPU kernel
//! (`shaders/lyapunov.wgsl`) is the twin of [`largest_lyapunov`].

use crate::analysis::orbit::{sample_period, trig_table, Strobe};
use crate::analysis::period::detect_period;
use crate::analysis::tangent::{self, Growth, Lost, Schedule};
use crate::model::{check_range, Evaluator, Model, Stop, STATUS_DIVERGED};
use crate::Result;

/// How one Lyapunov exponent is measured and how the instance is classified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LyapunovSpec {
    /// Step, transient and averaging window: the exponent is averaged over `strobe.samples`
    /// periods after `strobe.transient_periods` (the tangent is renormalised every period,
    /// also during the transient, so that it is aligned when averaging starts).
    pub strobe: Strobe,
    /// Largest period looked for in the stroboscopic samples of the averaging window.
    pub max_period: usize,
    /// Period tolerance relative to the attractor size max |X| (MODEL.md §7: 1e-5).
    pub period_tol: f64,
    /// Exponents with |lle| <= `dead_band` (1/tau) count as zero.
    pub dead_band: f64,
}

impl LyapunovSpec {
    /// Checks every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        let s = &self.strobe;
        check_range("steps_per_period", s.steps_per_period as f64, 1.0, 1e6)?;
        check_range("samples", s.samples as f64, 1.0, 1e9)?;
        // With both at most 1e9 their sum stays inside u32.
        check_range("transient_periods", s.transient_periods as f64, 0.0, 1e9)?;
        check_range("max_period", self.max_period as f64, 1.0, 1e5)?;
        check_range("period_tol", self.period_tol, f64::MIN_POSITIVE, 1.0)?;
        check_range("dead_band", self.dead_band, 0.0, 1e3)
    }
}

/// What an instance does in the long run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Stroboscopic period k (k forcing periods).
    Period(usize),
    /// Aperiodic with an exponent above the dead band.
    Chaotic,
    /// Aperiodic with an exponent inside the dead band (a torus, or a borderline case).
    QuasiPeriodic,
    /// Aperiodic within `max_period` but with an exponent below the dead band: a stable orbit
    /// of longer period (e.g. MODEL.md §7.4's P37) or one that has not settled yet.
    LongPeriod,
    /// The orbit diverged.
    Diverged,
    /// Full model: the magnet touched the rail.
    Contact,
}

impl Class {
    /// Classifies a bounded instance from its detected period and largest exponent (1/tau).
    pub fn of(period: Option<usize>, lle: f64, dead_band: f64) -> Class {
        match period {
            Some(k) => Class::Period(k),
            None if lle > dead_band => Class::Chaotic,
            None if lle >= -dead_band => Class::QuasiPeriodic,
            None => Class::LongPeriod,
        }
    }
}

impl std::fmt::Display for Class {
    /// "P2", "chaotic", "quasi-periodic", "long period", "diverged", "rail contact".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Class::Period(k) => write!(f, "P{k}"),
            Class::Chaotic => f.write_str("chaotic"),
            Class::QuasiPeriodic => f.write_str("quasi-periodic"),
            Class::LongPeriod => f.write_str("long period"),
            Class::Diverged => f.write_str("diverged"),
            Class::Contact => f.write_str("rail contact"),
        }
    }
}

impl From<Stop> for Class {
    fn from(s: Stop) -> Class {
        match s {
            Stop::Diverged => Class::Diverged,
            Stop::Contact => Class::Contact,
        }
    }
}

/// The largest Lyapunov exponent and the period of a bounded instance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LyapunovResult {
    /// Largest exponent, 1/tau (normalised time).
    pub lle: f64,
    /// Largest exponent, 1/s (`lle * w0`).
    pub lle_per_s: f64,
    /// Stroboscopic period in the averaging window, if any up to `max_period`.
    pub period: Option<usize>,
    /// Classification from `period` and `lle`.
    pub class: Class,
}

/// Result for one instance: a value, or the reason there is none.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Lyapunov {
    /// The orbit stayed bounded over transient and averaging window.
    Bounded(LyapunovResult),
    /// The orbit diverged or touched the rail at normalised time `t` (first failing step).
    Stopped {
        /// Why.
        stop: Stop,
        /// Normalised time of the first step that met the stop condition.
        t: f64,
    },
}

impl Lyapunov {
    /// The class of the instance, stopped ones included.
    pub fn class(&self) -> Class {
        match self {
            Lyapunov::Bounded(r) => r.class,
            Lyapunov::Stopped { stop, .. } => Class::from(*stop),
        }
    }
}

/// Largest Lyapunov exponent of `model` at parameter point `values` along the orbit from
/// `x0` at time 0, in 1/(model time) and 1/s (times the model's time scale), with its
/// period and class.
///
/// Method: one tangent vector, started along the first state, integrated with the
/// variational equations of the exact Jacobian ([`tangent`]) and renormalised after every
/// sample: a forcing period of a forced model, `sample_interval` model time of an
/// autonomous one (`orbit::sample_period`), in `spec.strobe.steps_per_period` RK4 steps.
/// The exponent is the mean of the log-growths over the `spec.strobe.samples` samples after
/// the transient, divided by their time; the samples of the same window give the period
/// ([`detect_period`]). The answer depends on the step and, for chaotic orbits, strongly on
/// the window length: chaotic exponents converge slowly (MODEL.md §7.4).
///
/// # Errors
/// [`Error::OutOfRange`](crate::Error::OutOfRange) for an invalid `spec` or parameter
/// value, [`Error::Invalid`](crate::Error::Invalid) for `x0` of the wrong length or a bad
/// sampling period. An orbit that meets a stop condition is not an error: it gives
/// [`Lyapunov::Stopped`].
///
/// # References
/// Benettin, Galgani, Giorgilli, Strelcyn, Meccanica 15, 9 (1980).
pub fn largest_lyapunov(
    model: &Model,
    values: &[f64],
    x0: &[f64],
    sample_interval: f64,
    spec: &LyapunovSpec,
) -> Result<Lyapunov> {
    Ok(lyapunov_and_samples(model, values, x0, sample_interval, spec, 1)?.0)
}

/// [`largest_lyapunov`] with the tangent renormalised only every `interval` samples (and at
/// the ends of the transient and of the window) instead of every sample. In exact
/// arithmetic the log-growth over the window does not depend on where it is cut, so neither
/// does the exponent: a check on the renormalisation bookkeeping. Long intervals risk
/// overflowing the tangent (reported as diverged).
///
/// # Errors
/// As [`largest_lyapunov`]; [`Error::OutOfRange`](crate::Error::OutOfRange) naming
/// `interval` outside 1..=1e6.
pub fn largest_lyapunov_every(
    model: &Model,
    values: &[f64],
    x0: &[f64],
    sample_interval: f64,
    spec: &LyapunovSpec,
    interval: u32,
) -> Result<Lyapunov> {
    check_range("interval", interval as f64, 1.0, 1e6)?;
    Ok(lyapunov_and_samples(model, values, x0, sample_interval, spec, interval)?.0)
}

/// [`largest_lyapunov`] together with the samples of the averaging window, `n_states`
/// values each (empty for a stopped orbit), e.g. to tell coexisting attractors apart.
///
/// # Errors
/// As [`largest_lyapunov`].
pub fn largest_lyapunov_samples(
    model: &Model,
    values: &[f64],
    x0: &[f64],
    sample_interval: f64,
    spec: &LyapunovSpec,
) -> Result<(Lyapunov, Vec<f64>)> {
    lyapunov_and_samples(model, values, x0, sample_interval, spec, 1)
}

/// The checked evaluator, the sampling period and the forcing table of a tangent run of `model` at
/// `values` from `x0` under `spec` (shared with the spectrum).
pub(crate) fn prepare<'m>(
    model: &'m Model,
    values: &[f64],
    x0: &[f64],
    sample_interval: f64,
    spec: &LyapunovSpec,
) -> Result<(Evaluator<'m>, f64, Vec<[f64; 2]>)> {
    spec.validate()?;
    model.check_initial_len("initial state", x0)?;
    let (ev, period) = checked_instance(model, values, sample_interval)?;
    let table = trig_table(spec.strobe.steps_per_period, model.is_forced());
    Ok((ev, period, table))
}

/// The evaluator and the sampling period of an instance of `model` at `values`, both
/// checked (the errors of [`largest_lyapunov`] for them).
pub(crate) fn checked_instance<'m>(
    model: &'m Model,
    values: &[f64],
    sample_interval: f64,
) -> Result<(Evaluator<'m>, f64)> {
    model.check(values)?;
    let ev = model.evaluator(values);
    let period = sample_period(&ev, sample_interval)?;
    Ok((ev, period))
}

/// The schedule of `spec`'s window (samples `period` model time apart) with
/// renormalisation every `interval` samples.
pub(crate) fn schedule<'t>(
    spec: &LyapunovSpec,
    period: f64,
    table: &'t [[f64; 2]],
    interval: u32,
) -> Schedule<'t> {
    let s = &spec.strobe;
    Schedule {
        h: period / s.steps_per_period as f64,
        table,
        transient: s.transient_periods as u64,
        samples: s.samples as u64,
        renorm: interval as u64 * s.steps_per_period as u64,
    }
}

/// The stop of a lost run, as the classes name it: every event of a model is `Contact`
/// (the maglev models' one event), a lost tangent is a divergence.
pub(crate) fn stop_of(lost: Lost) -> (Stop, f64) {
    match lost {
        Lost::Stopped {
            code: STATUS_DIVERGED,
            t,
        }
        | Lost::Tangent { t } => (Stop::Diverged, t),
        Lost::Stopped { t, .. } => (Stop::Contact, t),
    }
}

/// [`largest_lyapunov_samples`] renormalising every `interval` samples.
fn lyapunov_and_samples(
    model: &Model,
    values: &[f64],
    x0: &[f64],
    sample_interval: f64,
    spec: &LyapunovSpec,
    interval: u32,
) -> Result<(Lyapunov, Vec<f64>)> {
    let (mut ev, period, table) = prepare(model, values, x0, sample_interval, spec)?;
    let plan = schedule(spec, period, &table, interval);
    let run = tangent::run(&mut ev, x0, 1, &plan, true);
    Ok(outcome(
        run,
        spec,
        period,
        model.n_states(),
        ev.time_scale(),
    ))
}

/// The exponent, period and class of a tangent run with one tangent (`run`, with the
/// window's samples of `n` states each, samples `period` model time apart; `time_scale`
/// model time units per second), and the samples (empty for a stopped orbit): how
/// [`largest_lyapunov_samples`] and the lanes of a CPU chaos map
/// (`sweep::lanes::LaneGroup::run_tangent`) turn a run into a result.
pub fn outcome(
    run: std::result::Result<Growth, Lost>,
    spec: &LyapunovSpec,
    period: f64,
    n: usize,
    time_scale: f64,
) -> (Lyapunov, Vec<f64>) {
    match run {
        Err(lost) => {
            let (stop, t) = stop_of(lost);
            (Lyapunov::Stopped { stop, t }, vec![])
        }
        Ok(run) => {
            let lle = run.logs[0] / (spec.strobe.samples as f64 * period);
            let period = detect_period(&run.samples, n, spec.period_tol, spec.max_period);
            let result = LyapunovResult {
                lle,
                lle_per_s: lle * time_scale,
                period,
                class: Class::of(period, lle, spec.dead_band),
            };
            (Lyapunov::Bounded(result), run.samples)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the field names in the error.
    #[test]
    fn invalid_specs_name_the_field() {
        let ok = LyapunovSpec {
            strobe: Strobe {
                steps_per_period: 100,
                transient_periods: 0,
                samples: 10,
            },
            max_period: 8,
            period_tol: 1e-5,
            dead_band: 1e-3,
        };
        assert!(ok.validate().is_ok());
        let field = |s: LyapunovSpec| match s.validate() {
            Err(crate::Error::OutOfRange { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        let mut s = ok;
        s.strobe.samples = 0;
        assert_eq!(field(s), "samples");
        let mut s = ok;
        s.strobe.steps_per_period = 0;
        assert_eq!(field(s), "steps_per_period");
        assert_eq!(
            field(LyapunovSpec {
                max_period: 0,
                ..ok
            }),
            "max_period"
        );
        assert_eq!(
            field(LyapunovSpec {
                period_tol: 0.0,
                ..ok
            }),
            "period_tol"
        );
        assert_eq!(
            field(LyapunovSpec {
                dead_band: f64::NAN,
                ..ok
            }),
            "dead_band"
        );
        let m = crate::model::Variant::Linearized.model();
        let e = largest_lyapunov(m, &m.defaults(), &[0.0; 3], 0.0, &ok).unwrap_err();
        assert!(e.to_string().contains("initial state"), "{e}");
        let mut v = m.defaults();
        v[m.param_index("kp").unwrap()] = -1.0;
        let e = largest_lyapunov(m, &v, &[0.0; 4], 0.0, &ok).unwrap_err();
        assert!(e.to_string().contains("params.kp"), "{e}");
        let lorenz = crate::model::bundled("lorenz").unwrap();
        let e = largest_lyapunov(&lorenz, &lorenz.defaults(), &[1.0; 3], 0.0, &ok).unwrap_err();
        assert!(e.to_string().contains("sample_interval"), "{e}");
    }
}

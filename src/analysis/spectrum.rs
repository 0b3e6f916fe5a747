//! Full Lyapunov spectrum of one instance of any model (n tangent vectors, QR every
//! sample) with its period, class and Kaplan-Yorke dimension, on the CPU.

use crate::analysis::lyapunov::{prepare, schedule, Class, LyapunovSpec};
use crate::analysis::period::detect_period;
use crate::analysis::tangent;
use crate::model::Model;
use crate::Result;

/// The n Lyapunov exponents of one bounded orbit, its period and dimension.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Spectrum {
    /// Exponents in 1/(model time), largest first.
    pub exponents: Vec<f64>,
    /// The same in 1/s.
    pub per_s: Vec<f64>,
    /// Period in samples (forcing periods) in the averaging window, if any up to
    /// `max_period`.
    pub period: Option<usize>,
    /// Kaplan-Yorke dimension of the attractor of the stroboscopic map of a forced model (the
    /// attractor of the flow in the extended phase space (state, forcing phase) has one
    /// dimension more), of the flow of an autonomous one.
    pub kaplan_yorke: f64,
    /// Classification from `period` and the largest exponent.
    pub class: Class,
}

/// All Lyapunov exponents of `model` at `values` along the orbit from `x0` at time 0, in
/// 1/(model time) and 1/s, with the period, the class and the Kaplan-Yorke dimension;
/// `sample_interval` is the model time between samples of an autonomous model (a forced one
/// samples once per forcing period).
///
/// Method: n tangent vectors (started as the identity) integrated with the variational
/// equations of the exact Jacobian ([`tangent`]), re-orthonormalised by modified
/// Gram-Schmidt (QR) after every sample; each exponent is the mean log of its R diagonal
/// entry over the `spec.strobe.samples` samples after the transient, divided by their time.
/// Their sum is the mean divergence of the field.
///
/// # Errors
/// As [`largest_lyapunov`](crate::analysis::lyapunov::largest_lyapunov) for the inputs;
/// [`Error::Trajectory`](crate::Error::Trajectory) when the orbit meets a stop condition
/// (no spectrum exists then).
///
/// # References
/// Benettin, Galgani, Giorgilli, Strelcyn, Meccanica 15, 9 and 21 (1980);
/// Kaplan and Yorke, Lecture Notes in Mathematics 730, 204 (1979).
pub fn lyapunov_spectrum(
    model: &Model,
    values: &[f64],
    x0: &[f64],
    sample_interval: f64,
    spec: &LyapunovSpec,
) -> Result<Spectrum> {
    let (mut ev, period, table) = prepare(model, values, x0, sample_interval, spec)?;
    let n = model.n_states();
    let plan = schedule(spec, period, &table, 1);
    let run = tangent::run(&mut ev, x0, n, &plan, true).map_err(|lost| {
        let hint = "the spectrum needs a bounded orbit: lower the forcing or pick a stable \
                    parameter point";
        lost.error(model, ev.time_scale(), hint)
    })?;
    let span = spec.strobe.samples as f64 * period;
    let (exponents, per_s) = exponents(&run.logs, span, ev.time_scale());
    let period = detect_period(&run.samples, n, spec.period_tol, spec.max_period);
    Ok(Spectrum {
        per_s,
        period,
        kaplan_yorke: kaplan_yorke(&exponents),
        class: Class::of(period, exponents[0], spec.dead_band),
        exponents,
    })
}

/// The exponents from the log-growths `logs` summed over `span` model time, largest first,
/// in 1/(model time) and in 1/s (times the model's `time_scale`).
pub(crate) fn exponents(logs: &[f64], span: f64, time_scale: f64) -> (Vec<f64>, Vec<f64>) {
    let mut exponents: Vec<f64> = logs.iter().map(|l| l / span).collect();
    exponents.sort_by(|a, b| b.total_cmp(a));
    let per_s = exponents.iter().map(|l| l * time_scale).collect();
    (exponents, per_s)
}

/// Kaplan-Yorke dimension j + (l_1 + .. + l_j) / |l_{j+1}| of exponents sorted largest
/// first, j the largest index with a non-negative partial sum (0 if l_1 < 0, n if the whole
/// sum is non-negative).
pub fn kaplan_yorke(sorted: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (j, &l) in sorted.iter().enumerate() {
        if sum + l < 0.0 {
            return j as f64 + sum / l.abs();
        }
        sum += l;
    }
    sorted.len() as f64
}

#[cfg(test)]
mod tests {
    use super::kaplan_yorke;

    /// Oracle: the definition worked by hand.
    #[test]
    fn kaplan_yorke_by_hand() {
        assert_eq!(kaplan_yorke(&[-0.1, -0.2, -0.3, -0.4]), 0.0);
        assert!((kaplan_yorke(&[0.05, -0.1, -0.2, -0.3]) - 1.5).abs() < 1e-15);
        assert!((kaplan_yorke(&[0.1, 0.0, -0.4, -0.5]) - 2.25).abs() < 1e-15);
        assert_eq!(kaplan_yorke(&[0.1, 0.1, 0.0, 0.0]), 4.0);
    }
}

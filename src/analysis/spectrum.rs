//! Full Lyapunov spectrum of one instance (four tangent vectors, QR every period) and its
//! Kaplan-Yorke dimension, on the CPU.

use crate::analysis::lyapunov::{tangent_run, Class, LyapunovSpec};
use crate::analysis::period::detect_period;
use crate::model::{check_range, Maglev, State, Stop};
use crate::{Error, Result};

/// The four Lyapunov exponents of one bounded orbit, its period and dimension.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Spectrum {
    /// Exponents in 1/tau, largest first.
    pub exponents: [f64; 4],
    /// The same in 1/s.
    pub per_s: [f64; 4],
    /// Stroboscopic period in the averaging window, if any up to `max_period`.
    pub period: Option<usize>,
    /// Kaplan-Yorke dimension of the attractor of the stroboscopic map (the attractor of the
    /// flow in the extended phase space (state, forcing phase) has one dimension more).
    pub kaplan_yorke: f64,
    /// Classification from `period` and the largest exponent.
    pub class: Class,
}

/// All four Lyapunov exponents of the orbit from `s0` at tau = 0, in 1/tau and 1/s
/// (`w0` = `Derived::w0`), with the period, the class and the Kaplan-Yorke dimension.
///
/// Method: four tangent vectors (started as the identity) integrated with the variational
/// equations, re-orthonormalised by modified Gram-Schmidt (QR) every forcing period; each
/// exponent is the mean log of its R diagonal entry over the `spec.strobe.samples` periods
/// after the transient, divided by the period. Their sum is the mean divergence of the field.
///
/// # Errors
/// [`Error::OutOfRange`] for an invalid `spec` or `w0`; [`Error::Trajectory`] when the orbit
/// diverges or touches the rail (no spectrum exists then).
///
/// # References
/// Benettin, Galgani, Giorgilli, Strelcyn, Meccanica 15, 9 and 21 (1980);
/// Kaplan and Yorke, Lecture Notes in Mathematics 730, 204 (1979).
pub fn lyapunov_spectrum(m: &Maglev, w0: f64, s0: State, spec: &LyapunovSpec) -> Result<Spectrum> {
    spec.validate()?;
    check_range("w0", w0, f64::MIN_POSITIVE, f64::MAX)?;
    let run = tangent_run::<4>(m, s0, &spec.strobe, 1).map_err(|(stop, t)| Error::Trajectory {
        what: match stop {
            Stop::Diverged => "diverged",
            Stop::Contact => "touched the rail",
        }
        .to_string(),
        t: t / w0,
        hint: "the spectrum needs a bounded orbit: lower F0 or pick a stable parameter point"
            .to_string(),
    })?;
    let mut exponents = run.exponents;
    exponents.sort_by(|a, b| b.total_cmp(a));
    let period = detect_period(&run.samples, spec.period_tol, spec.max_period);
    Ok(Spectrum {
        exponents,
        per_s: exponents.map(|l| l * w0),
        period,
        kaplan_yorke: kaplan_yorke(&exponents),
        class: Class::of(period, exponents[0], spec.dead_band),
    })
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

//! Largest Lyapunov exponent of one instance by the tangent method, with period detection and
//! classification (CPU, f64).
//!
//! The tangent vectors are integrated beside the state by RK4 applied to the combined system
//! (x' = f(x, tau), Y' = J(x, tau) Y), with the Jacobian evaluated at the same RK stages as
//! the state. The tangent propagator is then the exact derivative of the discrete RK4
//! period map of [`advance_period`](crate::analysis::orbit::advance_period). Forcing values
//! come from the same table as the orbit kernel, so the state part is bit for bit the orbit
//! of [`strobe_samples`](crate::analysis::orbit::strobe_samples).

use crate::analysis::orbit::{cos_table, step_cosines, Strobe};
use crate::analysis::period::detect_period;
use crate::model::{check_range, Excitation, Maglev, State, Stop};
use crate::Result;
use nalgebra::SMatrix;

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

/// Largest Lyapunov exponent of the orbit from `s0` at tau = 0 under the sinusoidal force,
/// in 1/tau and in 1/s (`w0` = `Derived::w0`, 1/s), with its period and class.
///
/// Method: one tangent vector, started along u, integrated with the variational equations
/// and renormalised every forcing period T; the exponent is the mean of the log-growths over
/// the `spec.strobe.samples` periods after the transient, divided by T. The stroboscopic
/// samples of the same window give the period ([`detect_period`]). The answer depends on the
/// step (`steps_per_period`) and, for chaotic orbits, strongly on the window length: chaotic
/// exponents converge slowly (MODEL.md §7.4).
///
/// # Errors
/// [`Error::OutOfRange`](crate::Error::OutOfRange) for an invalid `spec` or `w0`. A diverging
/// or rail-touching orbit is not an error: it gives [`Lyapunov::Stopped`].
///
/// # References
/// Benettin, Galgani, Giorgilli, Strelcyn, Meccanica 15, 9 (1980).
pub fn largest_lyapunov(m: &Maglev, w0: f64, s0: State, spec: &LyapunovSpec) -> Result<Lyapunov> {
    largest_lyapunov_every(m, w0, s0, spec, 1)
}

/// [`largest_lyapunov`] with the tangent renormalised only every `interval` periods (and at
/// the ends of the transient and of the window) instead of every period. In exact arithmetic
/// the log-growth over the window does not depend on where it is cut, so neither does the
/// exponent: a check on the renormalisation bookkeeping. `interval = 1` is
/// [`largest_lyapunov`]; long intervals risk overflowing the tangent (reported as diverged).
///
/// # Errors
/// As [`largest_lyapunov`]; [`Error::OutOfRange`](crate::Error::OutOfRange) naming
/// `interval` outside 1..=1e6.
pub fn largest_lyapunov_every(
    m: &Maglev,
    w0: f64,
    s0: State,
    spec: &LyapunovSpec,
    interval: u32,
) -> Result<Lyapunov> {
    check_range("interval", interval as f64, 1.0, 1e6)?;
    Ok(lyapunov_and_samples(m, w0, s0, spec, interval)?.0)
}

/// [`largest_lyapunov`] together with the stroboscopic samples of the averaging window
/// (empty for a stopped orbit), e.g. to tell coexisting attractors apart.
///
/// # Errors
/// As [`largest_lyapunov`].
pub fn largest_lyapunov_samples(
    m: &Maglev,
    w0: f64,
    s0: State,
    spec: &LyapunovSpec,
) -> Result<(Lyapunov, Vec<State>)> {
    lyapunov_and_samples(m, w0, s0, spec, 1)
}

/// [`largest_lyapunov_samples`] renormalising every `interval` periods.
fn lyapunov_and_samples(
    m: &Maglev,
    w0: f64,
    s0: State,
    spec: &LyapunovSpec,
    interval: u32,
) -> Result<(Lyapunov, Vec<State>)> {
    spec.validate()?;
    check_range("w0", w0, f64::MIN_POSITIVE, f64::MAX)?;
    Ok(match tangent_run::<1>(m, s0, &spec.strobe, interval) {
        Err((stop, t)) => (Lyapunov::Stopped { stop, t }, vec![]),
        Ok(run) => {
            let lle = run.exponents[0];
            let period = detect_period(&run.samples, spec.period_tol, spec.max_period);
            let result = LyapunovResult {
                lle,
                lle_per_s: lle * w0,
                period,
                class: Class::of(period, lle, spec.dead_band),
            };
            (Lyapunov::Bounded(result), run.samples)
        }
    })
}

/// State and `C` tangent vectors after one RK4 step of size `h` under the table forcing
/// `cosines` (start, middle, end of the step). The state part is exactly
/// [`rk4_step_table`](crate::integrate::rk4_step_table); the tangent part is RK4 on
/// Y' = J Y with J taken at the same stage states.
#[inline]
pub fn rk4_step_tangent<const C: usize>(
    m: &Maglev,
    s: &State,
    y: &SMatrix<f64, 4, C>,
    h: f64,
    cosines: [f64; 3],
) -> (State, SMatrix<f64, 4, C>) {
    let e = |c: f64| Excitation::force(m.c.f * c);
    let (e0, e1, e2) = (e(cosines[0]), e(cosines[1]), e(cosines[2]));
    let half = 0.5 * h;
    let k1 = m.deriv(s, &e0);
    let l1 = m.jacobian(s, &e0) * y;
    let s2 = s + k1 * half;
    let k2 = m.deriv(&s2, &e1);
    let l2 = m.jacobian(&s2, &e1) * (y + l1 * half);
    let s3 = s + k2 * half;
    let k3 = m.deriv(&s3, &e1);
    let l3 = m.jacobian(&s3, &e1) * (y + l2 * half);
    let s4 = s + k3 * h;
    let k4 = m.deriv(&s4, &e2);
    let l4 = m.jacobian(&s4, &e2) * (y + l3 * h);
    (
        s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0),
        y + (l1 + l2 * 2.0 + l3 * 2.0 + l4) * (h / 6.0),
    )
}

/// Exponents (1/tau, in the order of the tangent columns) and stroboscopic samples of one
/// tangent run.
pub(crate) struct TangentRun<const C: usize> {
    pub exponents: [f64; C],
    pub samples: Vec<State>,
}

/// Integrates the orbit from `s0` with `C` tangent vectors (started as the first `C` unit
/// vectors), re-orthonormalised by modified Gram-Schmidt at the end of every `interval`-th
/// period and at the ends of the transient and of the window, and averages the log of the
/// diagonal of R over the kept periods. `Err((stop, t))` at the first step that diverges or
/// touches the rail, or when a tangent norm is not finite.
pub(crate) fn tangent_run<const C: usize>(
    m: &Maglev,
    s0: State,
    strobe: &Strobe,
    interval: u32,
) -> Result<TangentRun<C>, (Stop, f64)> {
    let table = cos_table(strobe.steps_per_period);
    let n = strobe.steps_per_period as usize;
    let period = m.c.period();
    let h = period / n as f64;
    let mut s = s0;
    let mut y = SMatrix::<f64, 4, C>::identity();
    let mut sums = [0.0; C];
    let mut samples = Vec::with_capacity(strobe.samples as usize);
    let total = strobe.transient_periods + strobe.samples;
    for p in 0..total {
        for k in 0..n {
            (s, y) = rk4_step_tangent(m, &s, &y, h, step_cosines(&table, k));
            if let Some(stop) = m.stop(&s, 0.0) {
                return Err((stop, p as f64 * period + (k + 1) as f64 * h));
            }
        }
        let end = p + 1;
        if end % interval == 0 || end == strobe.transient_periods || end == total {
            let logs = orthonormalise(&mut y);
            if logs.iter().any(|l| !l.is_finite()) {
                // The tangent overflowed (or collapsed) while the state stayed in bounds, e.g.
                // a near-contact gap in the full model: no finite exponent, call it diverged.
                return Err((Stop::Diverged, end as f64 * period));
            }
            if p >= strobe.transient_periods {
                for (sum, l) in sums.iter_mut().zip(logs) {
                    *sum += l;
                }
            }
        }
        if p >= strobe.transient_periods {
            samples.push(s);
        }
    }
    let span = strobe.samples as f64 * period;
    Ok(TangentRun {
        exponents: sums.map(|x| x / span),
        samples,
    })
}

/// Modified Gram-Schmidt on the columns of `y` in place; returns log |R_jj| per column.
fn orthonormalise<const C: usize>(y: &mut SMatrix<f64, 4, C>) -> [f64; C] {
    std::array::from_fn(|j| {
        for i in 0..j {
            let qi = y.column(i).clone_owned();
            let r = qi.dot(&y.column(j));
            y.column_mut(j).axpy(-r, &qi, 1.0);
        }
        let norm = y.column(j).norm();
        y.column_mut(j).unscale_mut(norm);
        norm.ln()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::rk4_step_table;
    use crate::model::{Params, Variant};

    /// Oracle: the orbit kernel `rk4_step_table` (state part, bit for bit) and central
    /// differences of it (tangent part, the derivative of the discrete step).
    #[test]
    fn tangent_step_is_the_derivative_of_the_orbit_step() {
        for variant in [Variant::Linearized, Variant::Full] {
            let mut p = Params::default();
            p.set("F0", 1e5, "F0").unwrap();
            let m = Maglev::new(variant, &p);
            let s = State::new(0.3, -1.2, 2.5, 0.7);
            let c = [0.9, 0.7, 0.4];
            let h = 0.01;
            let (s1, y1) = rk4_step_tangent::<4>(&m, &s, &SMatrix::identity(), h, c);
            assert_eq!(s1, rk4_step_table(&m, &s, h, c));
            for k in 0..4 {
                let d = 1e-5;
                let (mut sp, mut sm) = (s, s);
                sp[k] += d;
                sm[k] -= d;
                let fd =
                    (rk4_step_table(&m, &sp, h, c) - rk4_step_table(&m, &sm, h, c)) / (2.0 * d);
                let err = (fd - y1.column(k)).amax();
                assert!(err < 1e-6, "{variant:?} column {k}: {err}");
            }
        }
    }

    /// Oracle: orthonormality of the result and |det| preserved (product of the R diagonal).
    #[test]
    fn gram_schmidt_gives_orthonormal_columns_and_the_volume() {
        let mut y = nalgebra::Matrix4::<f64>::new(
            2.0, 1.0, 0.0, 0.3, 0.5, 3.0, 1.0, 0.0, 0.0, 0.2, 1.5, 1.0, 1.0, 0.0, 0.1, 0.7,
        );
        let det = y.determinant().abs();
        let logs = orthonormalise(&mut y);
        assert!((y.transpose() * y - nalgebra::Matrix4::identity()).amax() < 1e-14);
        assert!((logs.iter().sum::<f64>() - det.ln()).abs() < 1e-13);
    }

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
        let m = Maglev::new(Variant::Linearized, &Params::default());
        assert!(largest_lyapunov(&m, 0.0, State::zeros(), &ok).is_err());
    }
}

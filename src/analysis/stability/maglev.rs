//! The maglev stability report (docs/maglev.md, MODEL.md §5) in its published form, from the
//! generic path: the characteristic coefficients scaled to a0 = Me m2 (seed eq. 23, SI), the
//! Hurwitz determinants D1..D4 of those, the eigenvalues in 1/s, and kd_crit with the Hopf
//! frequency from the generic Hopf finder on `kd` of the bundled linearised model (the full
//! magnet model has the same Jacobian at rest, MODEL.md §2.6).
//!
//! Open doubts (MODEL.md §9): the sign of the control law fixes Me = m1 + ki ka and
//! Ke = ki kp - kc; the seed paper's kd_crit = 0 holds only for c = 0, where it is degenerate
//! (both pairs imaginary). For a0 < 0 (ka < -m1/ki) the Hurwitz criterion applies to -p
//! (all a_i < 0, D2 > 0, D3 < 0); that "inverted" regime can be stable.

use super::display::sig;
use super::{hurwitz, linearise, Linearisation};
use crate::analysis::hopf::{hopf, Hopf};
use crate::error::{Error, Result};
use crate::model::{Evaluator, Model, Params, Variant};

/// Linear stability of one maglev parameter set (MODEL.md §5, seed eqs. 20-27).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StabilityReport {
    /// Coefficients a0..a4 of Me m2 det(sI - A); a_i in kg^2 s^-i (seed eq. 23).
    pub a: [f64; 5],
    /// Hurwitz determinants D1..D4 of a0..a4 (seed eqs. 25-26).
    pub hurwitz: [f64; 4],
    /// Eigenvalues (re, im) of the Jacobian at rest, 1/s, real part descending.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Largest real part of the eigenvalues, 1/s.
    pub max_real: f64,
    /// Hurwitz verdict: all a_i > 0, D2 > 0 and D3 > 0 (for a0 < 0: the same for -p).
    pub stable: bool,
    /// a0 < 0 (ka < -m1/ki): negative apparent mass; stability then needs all a_i < 0.
    pub inverted: bool,
    /// The first condition that fails, as a sentence naming the gain to change.
    pub failing: Option<String>,
    /// i0/c0, A/m: a4 > 0 iff kp > kp_min.
    pub kp_min: f64,
    /// -m1/ki, A s^2/m: a0 > 0 iff ka > ka_min.
    pub ka_min: f64,
    /// Stability boundary in kd (A s/m), the generic Hopf point of `kd` nearest the given
    /// kd: stable iff kd > kd_crit (kd < kd_crit if `inverted`); `None` if no kd in its range
    /// stabilises.
    pub kd_crit: Option<f64>,
    /// Frequency of the imaginary pair at kd_crit, rad/s; `None` for c = 0 (both pairs are
    /// imaginary there: a degenerate double Hopf).
    pub hopf_omega: Option<f64>,
    /// d(Re lambda)/d(kd) of the critical pair at kd_crit, m/(A s^2) (central difference).
    pub transversality: Option<f64>,
}

/// The bundled linearised maglev model and the values of `p` in its order.
fn model_values(p: &Params) -> (&'static Model, Vec<f64>) {
    let m = Variant::Linearized.model();
    (m, p.values_for(m))
}

/// A parameter or derived quantity of the maglev model by name.
fn named(m: &Model, ev: &Evaluator, values: &[f64], name: &str) -> f64 {
    if let Ok(i) = m.param_index(name) {
        return values[i];
    }
    let k = m
        .derived()
        .iter()
        .position(|d| d.name.name == name)
        .expect("a quantity of the maglev model");
    ev.derived()[k]
}

/// The quantities the maglev report names.
struct Scales {
    /// Me m2, kg^2: a0 of seed eq. 23.
    a0: f64,
    /// Me, kg.
    me: f64,
    m1: f64,
    ki: f64,
    /// i0/c0, A/m.
    kp_min: f64,
}

fn scales(m: &Model, values: &[f64]) -> Scales {
    let ev = m.evaluator(values);
    let q = |n: &str| named(m, &ev, values, n);
    Scales {
        a0: q("Me") * q("m2"),
        me: q("Me"),
        m1: q("m1"),
        ki: q("ki"),
        kp_min: q("ieq") / q("c0"),
    }
}

/// The Hopf point of `kd` of the maglev model at `values`.
fn kd_hopf(m: &Model, values: &[f64]) -> Result<Option<Hopf>> {
    hopf(m, values, m.param_index("kd")?)
}

/// Characteristic coefficients a0..a4 (seed eq. 23) of `p`, a_i in kg^2 s^-i: Me m2 times
/// the monic polynomial of the Jacobian in 1/s. NaN where `p` has no equilibrium.
pub fn coefficients(p: &Params) -> [f64; 5] {
    let (m, v) = model_values(p);
    match linearise(m, &v) {
        Ok(l) => scaled(&l, scales(m, &v).a0),
        Err(_) => [f64::NAN; 5],
    }
}

fn scaled(l: &Linearisation, a0: f64) -> [f64; 5] {
    std::array::from_fn(|i| a0 * l.characteristic_polynomial[i])
}

/// Largest real part of the Jacobian's eigenvalues at rest, 1/s. NaN where there is no
/// equilibrium (Me = 0) or the QR iteration fails.
pub fn max_real_eigenvalue(p: &Params) -> f64 {
    let (m, v) = model_values(p);
    super::max_real(m, &v)
}

/// Stability boundary in kd, A s/m: the Hopf point of `kd` nearest the set's kd (generic
/// finder). Normal case (a0, a4 > 0): stable iff kd > kd_crit; inverted case (a0, a4 < 0):
/// stable iff kd < kd_crit. `None` if no kd in its range stabilises.
pub fn kd_crit(p: &Params) -> Option<f64> {
    let (m, v) = model_values(p);
    kd_hopf(m, &v).ok().flatten().map(|h| h.value)
}

/// Full linear stability report of `p` (MODEL.md §5); errors name an out-of-range field.
pub fn analyze(p: &Params) -> Result<StabilityReport> {
    let (m, v) = model_values(p);
    report(m, &v)
}

/// The report for the maglev model `m` (either magnet model) at `values`.
///
/// # Errors
/// As [`Model::check`]; [`Error::Invalid`] naming `params.ka` where the apparent frame mass
/// Me = m1 + ki ka vanishes.
pub fn report(m: &Model, values: &[f64]) -> Result<StabilityReport> {
    m.check(values)?;
    let Scales {
        a0,
        me,
        m1,
        ki,
        kp_min,
    } = scales(m, values);
    let ka_min = -m1 / ki;
    if me.abs() <= 1e-12 * m1 {
        return Err(Error::invalid(
            "params.ka",
            format!(
                "the apparent frame mass Me = m1 + ki ka vanishes at ka = -m1/ki = {} A s^2/m, \
                 where the model is singular; change ka",
                sig(ka_min, 7)
            ),
        ));
    }
    let l = linearise(m, values)?;
    let a = scaled(&l, a0);
    let d = hurwitz(&a);
    let d = [d[0], d[1], d[2], d[3]];
    let h = kd_hopf(m, values)?;
    let kd_crit = h.as_ref().map(|h| h.value);
    let failing = verdict(&a, &d, kd_crit, kp_min, ka_min);
    Ok(StabilityReport {
        a,
        hurwitz: d,
        max_real: l.max_real,
        eigenvalues: l.eigenvalues,
        stable: failing.is_none(),
        inverted: a[0] < 0.0,
        failing,
        kp_min,
        ka_min,
        kd_crit,
        hopf_omega: h.as_ref().and_then(|h| h.omega),
        transversality: h.and_then(|h| h.transversality),
    })
}

/// The first failing Hurwitz condition as a sentence naming the gain, `None` when stable.
/// For a0 > 0: a_i > 0, D2 > 0, D3 > 0 (seed eq. 24); for a0 < 0 the same for -p. Order: a4
/// against a0 (kp, ka), then a1, a3, a2, D2, D3 (kd).
fn verdict(
    a: &[f64; 5],
    d: &[f64; 4],
    kd_crit: Option<f64>,
    kp_min: f64,
    ka_min: f64,
) -> Option<String> {
    let inv = a[0] < 0.0;
    let s = if inv { -1.0 } else { 1.0 };
    let (rel, dir) = if inv {
        (">= 0", "be below")
    } else {
        ("<= 0", "exceed")
    };
    let kd = |name: &str| match kd_crit {
        Some(k) => format!("{name} {rel}: kd must {dir} kd_crit = {} A s/m", sig(k, 7)),
        None => format!("{name} {rel}: no kd stabilises these gains; change kp or ka"),
    };
    if s * a[4] <= 0.0 {
        Some(if inv {
            format!(
                "a0 < 0 but a4 >= 0: ka must exceed -m1/ki = {} A s^2/m",
                sig(ka_min, 7)
            )
        } else {
            format!("a4 <= 0: kp must exceed i0/c0 = {} A/m", sig(kp_min, 7))
        })
    } else if s * a[1] <= 0.0 {
        Some(kd("a1"))
    } else if s * a[3] <= 0.0 {
        Some(kd("a3"))
    } else if s * a[2] <= 0.0 {
        Some(kd("a2"))
    } else if d[1] <= 0.0 {
        Some(kd("D2"))
    } else if s * d[2] <= 0.0 {
        Some(kd("D3"))
    } else {
        None
    }
}

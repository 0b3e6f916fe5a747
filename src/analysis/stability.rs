//! Linear stability of any model's equilibrium: the equilibrium by Newton
//! ([`equilibrium`](super::equilibrium), unforced), the eigenvalues of the exact Jacobian
//! there, its characteristic polynomial and the Routh-Hurwitz test. The critical value of a
//! parameter (a Hopf bifurcation) is [`hopf`](super::hopf); the maglev report with its named
//! gains (kd_crit, kp_min, ...) is [`maglev`].
//!
//! Rates are per second where the model declares a time scale (`[time] scale`, model time
//! units per second), else per model time unit.

mod display;
pub mod maglev;
mod polynomial;

pub(crate) use display::sig;
pub use maglev::{analyze, coefficients, kd_crit, max_real_eigenvalue, StabilityReport};
pub use polynomial::{characteristic_polynomial, hurwitz, routh_hurwitz};

use super::equilibrium::{equilibrium, Equilibrium};
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::linalg::balancing::balance_parlett_reinsch;
use nalgebra::{Complex, DMatrix, Schur};

/// QR iterations allowed per Schur decomposition (a 4x4 converges in about ten).
const MAX_QR_ITER: usize = 500;

/// Linear stability of one parameter point of a model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Linearisation {
    /// The equilibrium, in the model's state order.
    pub equilibrium: Vec<f64>,
    /// Model time units per second (1 when the model declares no time scale).
    pub time_scale: f64,
    /// Eigenvalues (re, im) of the Jacobian at the equilibrium, 1/s, real part descending
    /// (then imaginary part descending).
    pub eigenvalues: Vec<[f64; 2]>,
    /// The largest real part, 1/s.
    pub max_real: f64,
    /// Coefficients [1, a1, ..., an] of det(sI - J), s in 1/s.
    pub characteristic_polynomial: Vec<f64>,
    /// Hurwitz determinants Delta_1..Delta_n of that polynomial.
    pub hurwitz_determinants: Vec<f64>,
    /// Routh-Hurwitz verdict: all a_k > 0 and all Delta_k > 0.
    pub stable: bool,
    /// The first Routh-Hurwitz condition that fails (`a2 <= 0`, `Delta3 <= 0`).
    pub failing: Option<String>,
}

/// Eigenvalues of `a`, real part descending then imaginary part descending; `None` if an
/// entry is not finite or the QR iteration does not converge (on `a` nor on its transpose,
/// which takes a different path). `a` is balanced first (a diagonal similarity by powers of
/// two, Parlett-Reinsch), which keeps the accuracy of badly scaled SI models.
pub fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    let mut a = a.clone();
    balance_parlett_reinsch(&mut a);
    let s = Schur::try_new(a.clone(), f64::EPSILON, MAX_QR_ITER)
        .or_else(|| Schur::try_new(a.transpose(), f64::EPSILON, MAX_QR_ITER))?;
    let mut e: Vec<Complex<f64>> = s.complex_eigenvalues().iter().copied().collect();
    e.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    Some(e)
}

/// The equilibrium at `values` (not range-checked), its eigenvalues in model time and the
/// model's time scale.
pub(crate) fn spectrum_at(
    model: &Model,
    values: &[f64],
) -> Result<(Equilibrium, Vec<Complex<f64>>, f64)> {
    let mut ev = model.evaluator(values);
    let eq = equilibrium(&mut ev)?;
    let e = eigenvalues(&eq.jacobian).ok_or_else(|| {
        Error::invalid(
            "params",
            "the eigenvalue iteration did not converge at the equilibrium of this parameter set",
        )
    })?;
    Ok((eq, e, ev.time_scale()))
}

/// Linear stability of `model` at parameter point `values` (one per parameter).
///
/// # Errors
/// [`Error::OutOfRange`] naming `params.NAME` for a value outside its range; as
/// [`equilibrium`](super::equilibrium::equilibrium) when Newton finds no equilibrium.
pub fn linearise(model: &Model, values: &[f64]) -> Result<Linearisation> {
    model.check(values)?;
    let (eq, e, time_scale) = spectrum_at(model, values)?;
    let j = &eq.jacobian * time_scale;
    let a = characteristic_polynomial(&j);
    let delta = hurwitz(&a);
    let failing = routh_hurwitz(&a, &delta);
    Ok(Linearisation {
        equilibrium: eq.state,
        time_scale,
        max_real: e[0].re * time_scale,
        eigenvalues: e
            .iter()
            .map(|z| [z.re * time_scale, z.im * time_scale])
            .collect(),
        characteristic_polynomial: a,
        hurwitz_determinants: delta,
        stable: failing.is_none(),
        failing,
    })
}

/// The largest real part of the eigenvalues at the equilibrium, 1/s (for maps); NaN where
/// there is no equilibrium or the eigenvalues fail.
pub fn max_real(model: &Model, values: &[f64]) -> f64 {
    match spectrum_at(model, values) {
        Ok((_, e, time_scale)) => e[0].re * time_scale,
        Err(_) => f64::NAN,
    }
}

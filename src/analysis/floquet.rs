//! Floquet analysis of a forced orbit of any model: the monodromy matrix from the
//! variational equations.
//!
//! The state and the fundamental matrix Phi (Phi' = J(t, x(t)) Phi, Phi(0) = I, J the
//! model's exact Jacobian) advance together by the RK4 tangent step of
//! [`crate::analysis::tangent`], which takes J at the same stage states as the right-hand
//! side, with the forcing from the period's table: Phi is the exact Jacobian of the
//! discrete one-period RK4 map.

use crate::analysis::orbit::{step_trig, trig_table};
use crate::analysis::tangent::Tangent;
use crate::error::{Error, Result};
use crate::model::Evaluator;
use nalgebra::{Complex, DMatrix};

/// Smallest number of RK4 steps per period accepted for a monodromy matrix.
pub const MIN_STEPS: u32 = 8;

/// The forcing period 2 pi / w of `ev`, or an error for an unforced model.
pub fn forcing_period(ev: &Evaluator) -> Result<f64> {
    let w = ev.frequency();
    if !(ev.model().is_forced() && w.is_finite() && w > 0.0) {
        return Err(Error::invalid(
            "model",
            format!(
                "model {} has no periodic forcing (frequency {w}); a Floquet analysis over \
                 the forcing period needs one",
                ev.model().name()
            ),
        ));
    }
    Ok(2.0 * std::f64::consts::PI / w)
}

/// State after one forcing period from `x0` (at t = 0, forcing phase 0) and the monodromy
/// matrix d(end state)/d(x0), both with `steps_per_period` RK4 steps. Fails if the model is
/// unforced, the step count is below [`MIN_STEPS`], `x0` has the wrong length, or the orbit
/// meets a stop condition (divergence, an event) within the period.
pub fn flow_with_monodromy(
    ev: &mut Evaluator,
    x0: &[f64],
    steps_per_period: u32,
) -> Result<(Vec<f64>, DMatrix<f64>)> {
    let model = ev.model();
    model.check_initial_len("x0", x0)?;
    let n = model.n_states();
    if steps_per_period < MIN_STEPS {
        return Err(Error::OutOfRange {
            field: "steps_per_period".into(),
            value: steps_per_period.to_string(),
            allowed: format!(">= {MIN_STEPS}"),
        });
    }
    let h = forcing_period(ev)? / steps_per_period as f64;
    let table = trig_table(steps_per_period, true);
    let mut orbit = Tangent::new(x0, n);
    for k in 0..steps_per_period as usize {
        let stop = orbit.step(ev, k as f64 * h, h, step_trig(&table, k));
        let lost = (0..n).any(|j| orbit.tangent(j).iter().any(|v| !v.is_finite()));
        if stop.is_some() || lost {
            let says = match stop {
                Some(code) if code >= 2 => model.events()[code as usize - 2].says.clone(),
                _ => "diverges".into(),
            };
            let start: Vec<String> = x0.iter().map(|v| format!("{v:.6}")).collect();
            return Err(Error::invalid(
                "x0",
                format!(
                    "the orbit of model {} from ({}) {says} within one forcing period \
                     (frequency {}); allowed: a state whose orbit stays finite and within the \
                     model's bounds for one period",
                    model.name(),
                    start.join(", "),
                    ev.frequency()
                ),
            ));
        }
    }
    let phi = DMatrix::from_fn(n, n, |i, j| orbit.tangent(j)[i]);
    Ok((orbit.state().to_vec(), phi))
}

/// Eigenvalues of a monodromy matrix, largest modulus first.
pub fn multipliers(phi: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut ev: Vec<Complex<f64>> = phi.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    ev
}

/// Floquet multipliers of the orbit from `x0` (a point of a periodic orbit at forcing phase
/// 0), largest modulus first.
pub fn floquet_multipliers(
    ev: &mut Evaluator,
    x0: &[f64],
    steps_per_period: u32,
) -> Result<Vec<Complex<f64>>> {
    flow_with_monodromy(ev, x0, steps_per_period).map(|(_, phi)| multipliers(&phi))
}

/// Largest multiplier modulus (0 for an empty list).
pub fn max_modulus(mult: &[Complex<f64>]) -> f64 {
    mult.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

/// Whether every multiplier lies inside the unit circle up to `tol` (|mu| < 1 + tol).
pub fn is_stable(mult: &[Complex<f64>], tol: f64) -> bool {
    max_modulus(mult) < 1.0 + tol
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::integrate_rk4_flow;
    use crate::model::{Params, Variant};

    fn values(k3: f64) -> Vec<f64> {
        let mut p = Params::default();
        p.set("F0", 2e6, "F0").unwrap();
        p.set("k3", k3, "k3").unwrap();
        p.values_for(Variant::Linearized.model())
    }

    /// The state one period of `steps` RK4 steps after `x0`.
    fn period_map(ev: &mut Evaluator, x0: &[f64], steps: u32) -> Vec<f64> {
        let h = forcing_period(ev).unwrap() / steps as f64;
        let mut x = x0.to_vec();
        integrate_rk4_flow(ev, 0.0, &mut x, h, steps as usize, |_, _| {});
        x
    }

    /// Oracle: central finite differences of the one-period RK4 map (`integrate_rk4_flow`).
    #[test]
    fn monodromy_is_the_jacobian_of_the_period_map() {
        let model = Variant::Linearized.model();
        let mut ev = model.evaluator(&values(2.5e8));
        let x0 = [6.2, 1.9, -6.4, -1.1];
        let (end, phi) = flow_with_monodromy(&mut ev, &x0, 400).unwrap();
        let map = period_map(&mut ev, &x0, 400);
        for (a, b) in end.iter().zip(&map) {
            assert!(
                (a - b).abs() < 1e-12 * (1.0 + b.abs()),
                "{end:?} vs {map:?}"
            );
        }
        for k in 0..4 {
            let d = 1e-5;
            let (mut xp, mut xm) = (x0, x0);
            xp[k] += d;
            xm[k] -= d;
            let (fp, fm) = (period_map(&mut ev, &xp, 400), period_map(&mut ev, &xm, 400));
            let err = (0..4)
                .map(|i| ((fp[i] - fm[i]) / (2.0 * d) - phi[(i, k)]).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-6 * phi.amax(), "column {k}: error {err}");
        }
        assert!(matches!(
            flow_with_monodromy(&mut ev, &x0, 2),
            Err(Error::OutOfRange { .. })
        ));
        assert!(matches!(
            flow_with_monodromy(&mut ev, &x0[..3], 400),
            Err(Error::Invalid { .. })
        ));
    }
}

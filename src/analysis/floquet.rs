//! Floquet analysis of a forced orbit: monodromy matrix from the variational equations.
//!
//! The state and the fundamental matrix Phi (Phi' = J(s(tau)) Phi, Phi(0) = I) are advanced
//! together by [`rk4_step_tangent`] (the state part is [`crate::integrate::rk4_step_table`]),
//! with the forcing cosines of [`cos_table`]. Differentiating the RK4 stages gives exactly
//! these stages, so Phi is the exact Jacobian of the discrete one-period map (the map
//! `advance_period` iterates).

use crate::analysis::lyapunov::rk4_step_tangent;
use crate::analysis::orbit::{cos_table, step_trig};
use crate::error::{Error, Result};
use crate::model::{Maglev, State, DIVERGENCE_BOUND};
use nalgebra::{Complex, Matrix4};

/// Smallest number of RK4 steps per period accepted for a monodromy matrix.
pub const MIN_STEPS: u32 = 8;

/// The orbit's state after one period of RK4 steps of size `h` from `s0` at tau = 0 and the
/// fundamental matrix along it: the tangent of the 4 unit vectors ([`rk4_step_tangent`]).
/// `table` holds the forcing cosines of one period ([`cos_table`]).
fn flow(m: &Maglev, s0: &State, table: &[f64], h: f64) -> (State, Matrix4<f64>) {
    let mut s = *s0;
    let mut phi = Matrix4::identity();
    for k in 0..table.len() / 2 {
        (s, phi) = rk4_step_tangent::<4>(m, &s, &phi, h, step_trig(table, k));
    }
    (s, phi)
}

/// State after one forcing period from `s0` (at tau = 0, forcing phase 0) and the monodromy
/// matrix d(end state)/d(s0), both with `steps_per_period` RK4 steps. Fails if the step count
/// is below [`MIN_STEPS`] or the orbit diverges within the period.
pub fn flow_with_monodromy(
    m: &Maglev,
    s0: &State,
    steps_per_period: u32,
) -> Result<(State, Matrix4<f64>)> {
    if steps_per_period < MIN_STEPS {
        return Err(Error::OutOfRange {
            field: "steps_per_period".into(),
            value: steps_per_period.to_string(),
            allowed: format!(">= {MIN_STEPS}"),
        });
    }
    let table = cos_table(steps_per_period);
    let h = m.c.period() / steps_per_period as f64;
    let (end, phi) = flow(m, s0, &table, h);
    if m.stop(&end, 0.0).is_some() || phi.iter().any(|x| !x.is_finite()) {
        return Err(Error::invalid(
            "s0",
            format!(
                "the orbit from (u, u', v, v') = ({:.6}, {:.6}, {:.6}, {:.6}) diverges within \
                 one forcing period (Omega = {}); allowed: a state whose orbit stays finite and \
                 within |u|, |v| <= {DIVERGENCE_BOUND} for one period",
                s0[0], s0[1], s0[2], s0[3], m.c.omega
            ),
        ));
    }
    Ok((end, phi))
}

/// Monodromy matrix of the orbit from `s0` over one forcing period (see
/// [`flow_with_monodromy`]).
pub fn monodromy(m: &Maglev, s0: &State, steps_per_period: u32) -> Result<Matrix4<f64>> {
    flow_with_monodromy(m, s0, steps_per_period).map(|(_, phi)| phi)
}

/// Eigenvalues of a monodromy matrix, largest modulus first.
pub fn multipliers(phi: &Matrix4<f64>) -> Vec<Complex<f64>> {
    let mut ev: Vec<Complex<f64>> = phi.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    ev
}

/// Floquet multipliers of the orbit from `s0` (a point of a periodic orbit at forcing phase
/// 0), largest modulus first.
pub fn floquet_multipliers(
    m: &Maglev,
    s0: &State,
    steps_per_period: u32,
) -> Result<Vec<Complex<f64>>> {
    monodromy(m, s0, steps_per_period).map(|phi| multipliers(&phi))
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
    use crate::analysis::orbit::advance_period;
    use crate::model::{Excitation, Params, Variant};

    fn model(k3: f64) -> Maglev {
        let mut p = Params::default();
        p.set("F0", 2e6, "F0").unwrap();
        p.set("k3", k3, "k3").unwrap();
        Maglev::new(Variant::Linearized, &p)
    }

    /// Oracle: central finite differences of the one-period map `advance_period`.
    #[test]
    fn monodromy_is_the_jacobian_of_the_period_map() {
        let m = model(2.5e8);
        let s0 = State::new(6.2, 1.9, -6.4, -1.1);
        let (end, phi) = flow_with_monodromy(&m, &s0, 400).unwrap();
        let table = cos_table(400);
        assert_eq!(end, advance_period(&m, &s0, &table).unwrap());
        for k in 0..4 {
            let d = 1e-5;
            let (mut sp, mut sm) = (s0, s0);
            sp[k] += d;
            sm[k] -= d;
            let fd = (advance_period(&m, &sp, &table).unwrap()
                - advance_period(&m, &sm, &table).unwrap())
                / (2.0 * d);
            let err = (fd - phi.column(k)).amax();
            assert!(err < 1e-6 * phi.amax(), "column {k}: error {err}");
        }
    }

    /// Oracle: for the linear model (k3 = 0) the monodromy is exp(A T), so the multipliers
    /// are exp(lambda T) with lambda the eigenvalues of the constant Jacobian A.
    #[test]
    fn linear_multipliers_are_exponentials_of_the_eigenvalues() {
        let m = model(0.0);
        let a = m.jacobian(&State::zeros(), &Excitation::default());
        let t = m.c.period();
        let mut want: Vec<Complex<f64>> = a
            .complex_eigenvalues()
            .iter()
            .map(|l| (*l * t).exp())
            .collect();
        want.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        let got = floquet_multipliers(&m, &State::new(1.0, 0.0, 2.0, 0.0), 800).unwrap();
        for (g, w) in got.iter().zip(&want) {
            assert!((g.norm() - w.norm()).abs() < 1e-9, "{g} vs {w}");
        }
        assert!(is_stable(&got, 1e-9));
        assert!(matches!(
            monodromy(&m, &State::zeros(), 2),
            Err(Error::OutOfRange { .. })
        ));
    }
}

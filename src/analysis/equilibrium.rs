//! Equilibria of any model: Newton's method on the right-hand side with its exact Jacobian,
//! started from the model's equilibrium guess, and the Jacobian there.
//!
//! Forced models are analysed unforced: the forcing is switched off by evaluating with
//! cos(phase) = sin(phase) = 0, and time-dependent inputs (shocks, bumps) at t = 0. For a
//! forcing term amplitude * cos(phase) (every bundled model) this is the amplitude set to
//! zero, whatever the model calls its amplitude; freezing the phase instead would make the
//! equilibrium depend on an arbitrary phase.

use crate::error::{Error, Result};
use crate::model::Evaluator;
use nalgebra::{DMatrix, DVector};

/// cos and sin of the forcing phase in the unforced system.
pub const UNFORCED: [f64; 2] = [0.0, 0.0];

/// Time at which time-dependent inputs are evaluated (before any shock or bump starts in
/// the bundled models).
pub const T_REST: f64 = 0.0;

/// Newton iterations allowed (quadratic convergence needs a handful from a good guess).
const MAX_NEWTON: usize = 60;

/// Step halvings allowed per Newton iteration (backtracking on the residual norm).
const MAX_HALVINGS: usize = 40;

/// Relative step size at which Newton stops.
const STEP_TOL: f64 = 1e-13;

/// An equilibrium and the Jacobian of the unforced right-hand side there.
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// The state, in the model's state order.
    pub state: Vec<f64>,
    /// d rhs / d x at the state, model time.
    pub jacobian: DMatrix<f64>,
}

/// The unforced right-hand side at `x`.
pub fn rhs(ev: &mut Evaluator, x: &[f64]) -> DVector<f64> {
    let mut out = vec![0.0; x.len()];
    ev.deriv_table(T_REST, x, UNFORCED, &mut out);
    DVector::from_vec(out)
}

/// The exact Jacobian of the unforced right-hand side at `x` (model time).
pub fn jacobian(ev: &mut Evaluator, x: &[f64]) -> DMatrix<f64> {
    let n = x.len();
    let mut out = vec![0.0; n * n];
    ev.jacobian_table(T_REST, x, UNFORCED, &mut out);
    DMatrix::from_row_slice(n, n, &out)
}

/// The equilibrium that Newton reaches from the model's equilibrium guess (0 for states
/// without one); see [`equilibrium_from`].
///
/// # Errors
/// As [`equilibrium_from`].
pub fn equilibrium(ev: &mut Evaluator) -> Result<Equilibrium> {
    let guess = ev.equilibrium_guess();
    equilibrium_from(ev, guess)
}

/// The equilibrium that Newton reaches from `guess`: Newton with backtracking on |rhs|,
/// until the full step is below 1e-13 of the state's size (the largest of the current
/// state and the guess; 1 for a guess of 0) or the residual is exactly zero.
///
/// # Errors
/// [`Error::Invalid`] (field `params`) when the Jacobian is singular or not finite on the
/// way, or Newton does not converge: the message names the last state and residual.
pub fn equilibrium_from(ev: &mut Evaluator, guess: Vec<f64>) -> Result<Equilibrium> {
    let fail = |why: &str, x: &DVector<f64>, f: &DVector<f64>| {
        Error::invalid(
            "params",
            format!(
                "no equilibrium found by Newton: {why} at state {:?} \
                 (residual {:.3e}); check the parameters or the model's [equilibrium]",
                x.as_slice(),
                f.amax()
            ),
        )
    };
    // The state's size for the step test; a guess of 0 is read as states of order 1.
    let scale = match guess.iter().fold(0.0f64, |m, v| m.max(v.abs())) {
        0.0 => 1.0,
        s => s,
    };
    let mut x = DVector::from_vec(guess);
    let mut f = rhs(ev, x.as_slice());
    for _ in 0..MAX_NEWTON {
        let j = jacobian(ev, x.as_slice());
        if f.iter().all(|v| *v == 0.0) {
            return Ok(Equilibrium {
                state: x.as_slice().to_vec(),
                jacobian: j,
            });
        }
        if !j.iter().all(|v| v.is_finite()) || !f.iter().all(|v| v.is_finite()) {
            return Err(fail(
                "the right-hand side or its Jacobian is not finite",
                &x,
                &f,
            ));
        }
        let step = j
            .lu()
            .solve(&(-&f))
            .ok_or_else(|| fail("the Jacobian is singular", &x, &f))?;
        let norm = f.norm();
        let mut t = 1.0;
        let (mut xn, mut fnew) = (&x + &step, rhs(ev, (&x + &step).as_slice()));
        for _ in 0..MAX_HALVINGS {
            if fnew.iter().all(|v| v.is_finite()) && fnew.norm() <= norm {
                break;
            }
            t *= 0.5;
            xn = &x + &step * t;
            fnew = rhs(ev, xn.as_slice());
        }
        let small = step.amax() <= STEP_TOL * xn.amax().max(scale);
        x = xn;
        f = fnew;
        if small {
            let j = jacobian(ev, x.as_slice());
            return Ok(Equilibrium {
                state: x.as_slice().to_vec(),
                jacobian: j,
            });
        }
    }
    Err(fail(
        &format!("Newton did not converge in {MAX_NEWTON} iterations"),
        &x,
        &f,
    ))
}

//! CPU reference integrators, f64: fixed-step RK4 (the workhorse, twin of
//! `shaders/rk4.wgsl`) and adaptive Dormand-Prince 5(4) (the accuracy reference).
//!
//! Both run on a [`Flow`]: an ODE of any dimension (1 to [`MAX_DIM`]) on slices, such as a
//! compiled model's [`Evaluator`]; they keep their stage vectors on the stack, so nothing
//! allocates per step.
//!
//! Integrations end early with a typed [`Outcome`] when the system reports a stop
//! (divergence, rail contact, a model's event): a result is never silently NaN.

pub mod dopri5;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Stats, Tolerances};
pub use rk4::{integrate_rk4_flow, rk4_stages, rk4_step_flow};

use crate::model::{Evaluator, Stop};

/// Largest dimension of a [`Flow`] (the most state variables a model file may declare).
pub const MAX_DIM: usize = crate::model::compile::MAX_STATES;

/// An ODE x' = f(t, x) of dimension [`Flow::dim`] on slices, with an optional stop
/// condition. Methods take `&mut self` so that an evaluator can reuse its registers.
pub trait Flow {
    /// Why an integration stops (a model's status code, or [`Stop`]).
    type Stop: Copy;

    /// The dimension n of the state (1..=[`MAX_DIM`]).
    fn dim(&self) -> usize;

    /// Writes the time derivative at `(t, x)` into `dx` (both of length n).
    fn deriv(&mut self, t: f64, x: &[f64], dx: &mut [f64]);

    /// Whether the state ends the integration (checked after each accepted step).
    fn stop(&mut self, _t: f64, _x: &[f64]) -> Option<Self::Stop> {
        None
    }
}

/// A compiled model at one parameter point: its right-hand side (forcing phase w t from
/// `cos`/`sin`), and its status codes (`STATUS_DIVERGED`, events 2, 3, ...) as stops.
impl Flow for Evaluator<'_> {
    type Stop = u32;

    #[inline]
    fn dim(&self) -> usize {
        self.model().n_states()
    }

    #[inline]
    fn deriv(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        Evaluator::deriv(self, t, x, dx);
    }

    #[inline]
    fn stop(&mut self, t: f64, x: &[f64]) -> Option<u32> {
        Evaluator::stop(self, t, x)
    }
}

/// `out_j = x_j + k_j a` for every component of `out` (a stage argument).
#[inline]
fn axpy(out: &mut [f64], x: &[f64], k: &[f64], a: f64) {
    for ((o, &xj), &kj) in out.iter_mut().zip(x).zip(k) {
        *o = xj + kj * a;
    }
}

/// How an integration ended; `S` is why it stopped (a compiled model's status code, or
/// a [`Flow`]'s own stop type such as [`Stop`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Outcome<S = Stop> {
    /// It reached the end time.
    Completed,
    /// It stopped early at normalised time `t` (the returned state is the last good one).
    Stopped {
        /// Why.
        stop: S,
        /// Time of the first step that met the stop condition.
        t: f64,
    },
}

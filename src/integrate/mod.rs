//! CPU reference integrators on nalgebra vectors, f64: fixed-step RK4 (the workhorse, twin of
//! `shaders/rk4.wgsl`) and adaptive Dormand-Prince 5(4) (the accuracy reference).
//!
//! Integrations end early with a typed [`Outcome`] when the system reports a [`Stop`]
//! (divergence, rail contact): a result is never silently NaN.

pub mod dopri5;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Stats, Tolerances};
pub use rk4::{integrate_rk4, rk4_step, rk4_step_table};

use crate::model::{excitation, Maglev, State, Stop};
use nalgebra::SVector;

/// An ODE x' = f(t, x) with an optional stop condition.
pub trait System<const N: usize> {
    /// The time derivative at `(t, s)`.
    fn deriv(&self, t: f64, s: &SVector<f64, N>) -> SVector<f64, N>;

    /// Whether the state ends the integration (checked after each accepted step).
    fn stop(&self, _t: f64, _s: &SVector<f64, N>) -> Option<Stop> {
        None
    }
}

/// How an integration ended.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Outcome {
    /// It reached the end time.
    Completed,
    /// It stopped early at normalised time `t` (the returned state is the last good one).
    Stopped {
        /// Why.
        stop: Stop,
        /// Time of the first step that met the stop condition.
        t: f64,
    },
}

/// The maglev model driven by all its inputs ([`excitation`]) as a [`System`].
pub struct Driven<'a>(pub &'a Maglev);

impl System<4> for Driven<'_> {
    #[inline]
    fn deriv(&self, t: f64, s: &State) -> State {
        self.0.deriv(s, &excitation(&self.0.c, t))
    }

    fn stop(&self, t: f64, s: &State) -> Option<Stop> {
        let rho = crate::model::bump(&self.0.c, t).0;
        self.0.stop(s, rho)
    }
}

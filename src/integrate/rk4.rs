//! Classical fixed-step fourth-order Runge-Kutta (twin of `shaders/rk4.wgsl`).

use super::{Outcome, System};
use crate::model::{Excitation, Maglev, State};
use nalgebra::SVector;

/// One RK4 step of size `h` from `(t, s)`.
#[inline]
pub fn rk4_step<S: System<N>, const N: usize>(
    sys: &S,
    t: f64,
    s: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let half = 0.5 * h;
    let k1 = sys.deriv(t, s);
    let k2 = sys.deriv(t + half, &(s + k1 * half));
    let k3 = sys.deriv(t + half, &(s + k2 * half));
    let k4 = sys.deriv(t + h, &(s + k3 * h));
    s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

/// Integrates `steps` RK4 steps of size `h` from `(t0, s0)`, calling `observe(t, s)` at the
/// start and after every step. Stops at the first step whose state meets the system's stop
/// condition; returns the last good state and the outcome.
pub fn integrate_rk4<S: System<N>, const N: usize>(
    sys: &S,
    t0: f64,
    s0: SVector<f64, N>,
    h: f64,
    steps: usize,
    mut observe: impl FnMut(f64, &SVector<f64, N>),
) -> (SVector<f64, N>, Outcome) {
    let mut s = s0;
    observe(t0, &s);
    for n in 0..steps {
        let t = t0 + n as f64 * h;
        let next = rk4_step(sys, t, &s, h);
        let t_next = t0 + (n + 1) as f64 * h;
        if let Some(stop) = sys.stop(t_next, &next) {
            return (s, Outcome::Stopped { stop, t: t_next });
        }
        s = next;
        observe(t_next, &s);
    }
    (s, Outcome::Completed)
}

/// One RK4 step of the maglev model under the sinusoidal force alone, with the values of
/// cos(Omega tau) at the start, middle and end of the step taken from a table (`cosines`).
///
/// This is the sweep kernel of the CPU backend and the exact twin of `rk4_step` in
/// `shaders/rk4.wgsl`: the same operations in the same order, so that f64 on the GPU agrees
/// with it to rounding.
#[inline]
pub fn rk4_step_table(m: &Maglev, s: &State, h: f64, cosines: [f64; 3]) -> State {
    let e = |c: f64| Excitation::force(m.c.f * c);
    let (e0, e1, e2) = (e(cosines[0]), e(cosines[1]), e(cosines[2]));
    let half = 0.5 * h;
    let k1 = m.deriv(s, &e0);
    let k2 = m.deriv(&(s + k1 * half), &e1);
    let k3 = m.deriv(&(s + k2 * half), &e1);
    let k4 = m.deriv(&(s + k3 * h), &e2);
    s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
}

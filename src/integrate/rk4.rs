//! Classical fixed-step fourth-order Runge-Kutta (twin of `shaders/rk4.wgsl`).

use super::{Flow, Outcome, MAX_DIM};
use crate::expr::Value;

/// One RK4 step of size `h` from `(t, x)` into `out` (slices of n values, for one point or
/// for L points at once when `V = [f64; L]`), the right-hand side given by
/// `deriv(stage, t_stage, y, dy)` for stages 0..4 at t, t + h/2, t + h/2, t + h; `work`
/// holds 5 n values (stage buffers, allocate once).
///
/// Per component and lane: k1 = f(t, x), k2 = f(t + h/2, x + k1 h/2),
/// k3 = f(t + h/2, x + k2 h/2), k4 = f(t + h, x + k3 h),
/// out = x + (k1 + 2 k2 + 2 k3 + k4) (h/6), summed in that order (the operation order of
/// `rk4_increment` in `shaders/rk4.wgsl`, so that f64 on the GPU equals it).
#[inline(always)]
pub fn rk4_stages<V: Value>(
    t: V,
    x: &[V],
    h: V,
    out: &mut [V],
    work: &mut [V],
    mut deriv: impl FnMut(usize, V, &[V], &mut [V]),
) {
    let n = x.len();
    let (k1, rest) = work[..5 * n].split_at_mut(n);
    let (k2, rest) = rest.split_at_mut(n);
    let (k3, rest) = rest.split_at_mut(n);
    let (k4, y) = rest.split_at_mut(n);
    let half = h.map(|h| 0.5 * h);
    let t_half = t.zip(half, |t, d| t + d);
    // A function, not a closure, so that it is inlined (and runs with the vector features
    // of a caller compiled for wider ones).
    #[inline(always)]
    fn axpy<V: Value>(y: &mut [V], x: &[V], k: &[V], a: V) {
        for ((o, &xj), &kj) in y.iter_mut().zip(x).zip(k.iter()) {
            *o = xj.zip3(kj, a, |x, k, a| x + k * a);
        }
    }
    deriv(0, t, x, k1);
    axpy(y, x, k1, half);
    deriv(1, t_half, y, k2);
    axpy(y, x, k2, half);
    deriv(2, t_half, y, k3);
    axpy(y, x, k3, h);
    deriv(3, t.zip(h, |t, h| t + h), y, k4);
    let w = h.map(|h| h / 6.0);
    for j in 0..n {
        let inc = k1[j]
            .zip(k2[j], |a, b| a + b * 2.0)
            .zip(k3[j], |a, b| a + b * 2.0)
            .zip(k4[j], |a, b| a + b)
            .zip(w, |a, w| a * w);
        out[j] = x[j].zip(inc, |x, d| x + d);
    }
}

/// One RK4 step of size `h` from `(t, x)` into `out` (x and out of length `f.dim()`):
/// [`rk4_stages`] on a [`Flow`].
///
/// # Panics
/// If the dimension exceeds [`MAX_DIM`] or a slice has another length.
#[inline]
pub fn rk4_step_flow<F: Flow + ?Sized>(f: &mut F, t: f64, x: &[f64], h: f64, out: &mut [f64]) {
    let n = f.dim();
    assert!(n <= MAX_DIM && x.len() == n && out.len() == n);
    let mut work = [0.0; 5 * MAX_DIM];
    rk4_stages(t, x, h, out, &mut work, |_, ts, y, dy| f.deriv(ts, y, dy));
}

/// Integrates `steps` RK4 steps of size `h` from `(t0, x)`, with `x` updated in place,
/// calling `observe(t, x)` at the start and after every step. Stops at the first step whose
/// state meets the flow's stop condition; `x` then holds the last good state.
///
/// # Panics
/// If `x.len()` is not `f.dim()` or the dimension exceeds [`MAX_DIM`].
pub fn integrate_rk4_flow<F: Flow + ?Sized>(
    f: &mut F,
    t0: f64,
    x: &mut [f64],
    h: f64,
    steps: usize,
    mut observe: impl FnMut(f64, &[f64]),
) -> Outcome<F::Stop> {
    let n = x.len();
    let mut next = [0.0; MAX_DIM];
    observe(t0, x);
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        rk4_step_flow(f, t, x, h, &mut next[..n]);
        let t_next = t0 + (k + 1) as f64 * h;
        if let Some(stop) = f.stop(t_next, &next[..n]) {
            return Outcome::Stopped { stop, t: t_next };
        }
        x.copy_from_slice(&next[..n]);
        observe(t_next, x);
    }
    Outcome::Completed
}

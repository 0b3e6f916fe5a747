//! Stroboscopic orbit of one instance on the CPU: a transient, then one sample per forcing
//! period at forcing phase 0 (twin of the orbit kernel in `shaders/orbit.wgsl`).
//!
//! The step is `dt = T / steps_per_period`, so samples fall exactly on step boundaries and
//! the forcing values repeat every period: they come from [`cos_table`], never from a `cos`
//! call per step (the GPU cannot evaluate f64 transcendentals reliably, GPU_NOTES.md).

use crate::integrate::{rk4_step_table, Outcome};
use crate::model::{Maglev, State, Stop};

/// How a flow becomes stroboscopic samples; the same knobs in every scene kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Strobe {
    /// RK4 steps per forcing period.
    pub steps_per_period: u32,
    /// Periods integrated and discarded before sampling.
    pub transient_periods: u32,
    /// Samples kept (one per period).
    pub samples: u32,
}

/// cos(2 pi m / (2 N)) for m in 0..2N: the forcing at every half step of one period.
pub fn cos_table(steps_per_period: u32) -> Vec<f64> {
    let n2 = 2 * steps_per_period as usize;
    (0..n2)
        .map(|m| (2.0 * std::f64::consts::PI * m as f64 / n2 as f64).cos())
        .collect()
}

/// The three forcing values (start, middle, end) of step `k` of a period.
#[inline]
pub fn step_cosines(table: &[f64], k: usize) -> [f64; 3] {
    let n2 = table.len();
    [table[2 * k], table[2 * k + 1], table[(2 * k + 2) % n2]]
}

/// Integrates `periods` forcing periods of `table.len() / 2` RK4 steps from `s` (updated in
/// place), calling `on_step` after every step and `on_period` after every period. Stops at the
/// first step whose state meets the model's stop condition (divergence, rail contact) and
/// returns it with its normalised time counted from the start of this call; `s` then holds
/// the last good state.
pub fn step_periods(
    m: &Maglev,
    s: &mut State,
    table: &[f64],
    periods: u32,
    mut on_step: impl FnMut(&State),
    mut on_period: impl FnMut(&State),
) -> Result<(), (Stop, f64)> {
    let n = table.len() / 2;
    let h = m.c.period() / n as f64;
    for p in 0..periods as usize {
        for k in 0..n {
            let next = rk4_step_table(m, s, h, step_cosines(table, k));
            if let Some(stop) = m.stop(&next, 0.0) {
                return Err((stop, (p * n + k + 1) as f64 * h));
            }
            *s = next;
            on_step(s);
        }
        on_period(s);
    }
    Ok(())
}

/// The state one forcing period after `s`, or the stop and its normalised time.
pub fn advance_period(m: &Maglev, s: &State, table: &[f64]) -> Result<State, (Stop, f64)> {
    let mut x = *s;
    step_periods(m, &mut x, table, 1, |_| {}, |_| {})?;
    Ok(x)
}

/// Stroboscopic samples of the orbit from `s0` at tau = 0. On divergence or contact returns
/// the samples taken so far and the outcome with the normalised time of the event.
pub fn strobe_samples(m: &Maglev, s0: State, spec: &Strobe) -> (Vec<State>, Outcome) {
    let table = cos_table(spec.steps_per_period);
    let mut s = s0;
    let mut out = Vec::with_capacity(spec.samples as usize);
    let mut done = 0u32;
    let periods = spec.transient_periods.saturating_add(spec.samples);
    let end = step_periods(
        m,
        &mut s,
        &table,
        periods,
        |_| {},
        |x| {
            if done >= spec.transient_periods {
                out.push(*x);
            }
            done += 1;
        },
    );
    match end {
        Ok(()) => (out, Outcome::Completed),
        Err((stop, t)) => (out, Outcome::Stopped { stop, t }),
    }
}

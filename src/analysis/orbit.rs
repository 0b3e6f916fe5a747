//! Stroboscopic orbit of one instance on the CPU: a transient, then one sample per forcing
//! period at forcing phase 0 (twin of the orbit kernel in `shaders/orbit.wgsl`).
//!
//! The step is `dt = T / steps_per_period`, so samples fall exactly on step boundaries and
//! the forcing values repeat every period: they come from [`cos_table`], never from a `cos`
//! call per step (the GPU cannot evaluate f64 transcendentals reliably, GPU_NOTES.md).

use crate::integrate::{rk4_step_table, Outcome};
use crate::model::{Maglev, State};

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

/// Advances `s` by one forcing period of `table.len() / 2` RK4 steps. Returns `None` at the
/// first step whose state diverges (or touches the rail), with the step index in the period.
pub fn advance_period(m: &Maglev, s: &State, table: &[f64]) -> Result<State, usize> {
    let n = table.len() / 2;
    let h = m.c.period() / n as f64;
    let mut x = *s;
    for k in 0..n {
        x = rk4_step_table(m, &x, h, step_cosines(table, k));
        if m.stop(&x, 0.0).is_some() {
            return Err(k);
        }
    }
    Ok(x)
}

/// Stroboscopic samples of the orbit from `s0` at tau = 0. On divergence or contact returns
/// the samples taken so far and the outcome with the normalised time of the event.
pub fn strobe_samples(m: &Maglev, s0: State, spec: &Strobe) -> (Vec<State>, Outcome) {
    let table = cos_table(spec.steps_per_period);
    let period = m.c.period();
    let h = period / spec.steps_per_period as f64;
    let mut s = s0;
    let mut out = Vec::with_capacity(spec.samples as usize);
    for p in 0..(spec.transient_periods + spec.samples) {
        match advance_period(m, &s, &table) {
            Ok(next) => s = next,
            Err(k) => {
                let t = p as f64 * period + (k + 1) as f64 * h;
                let stop = m.stop(&s, 0.0).unwrap_or(crate::model::Stop::Diverged);
                let stop = if m.variant == crate::model::Variant::Full {
                    // Re-evaluate the failing step to tell contact from divergence.
                    let mut x = s;
                    for j in 0..=k {
                        x = rk4_step_table(m, &x, h, step_cosines(&table, j));
                    }
                    m.stop(&x, 0.0).unwrap_or(stop)
                } else {
                    crate::model::Stop::Diverged
                };
                return (out, Outcome::Stopped { stop, t });
            }
        }
        if p >= spec.transient_periods {
            out.push(s);
        }
    }
    (out, Outcome::Completed)
}

//! Stroboscopic orbit of one instance on the CPU: a transient, then one sample per forcing
//! period at forcing phase 0 (twin of the orbit kernel in `shaders/orbit.wgsl`).
//!
//! The step is `dt = T / steps_per_period`, so samples fall exactly on step boundaries and
//! the forcing values repeat every period: they come from [`trig_table`], never from a `cos`
//! call per step (the GPU cannot evaluate f64 transcendentals reliably, GPU_NOTES.md).

use crate::error::{Error, Result};
use crate::integrate::rk4_stages;
use crate::model::Evaluator;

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

/// The forcing phase 2 pi m / (2 N) of half step `m` of a period of N steps (`n2` = 2N).
fn phase(m: usize, n2: usize) -> f64 {
    2.0 * std::f64::consts::PI * m as f64 / n2 as f64
}

/// cos and sin of the forcing phase 2 pi m / (2N) at every half step m in 0..2N of one
/// period; 1 and 0 throughout for an unforced model (what its evaluator sees). The
/// one forcing table: the CPU paths read it and the GPU uploads it (`gpu::kernel`).
pub fn trig_table(steps_per_period: u32, forced: bool) -> Vec<[f64; 2]> {
    let n2 = 2 * steps_per_period as usize;
    (0..n2)
        .map(|m| match forced {
            true => {
                let p = phase(m, n2);
                [p.cos(), p.sin()]
            }
            false => [1.0, 0.0],
        })
        .collect()
}

/// The entries of a half-step table ([`trig_table`]) at the start, middle
/// and end of step `k` of a period.
#[inline]
pub fn step_trig<T: Copy>(table: &[T], k: usize) -> [T; 3] {
    let n2 = table.len();
    [table[2 * k], table[2 * k + 1], table[(2 * k + 2) % n2]]
}

/// Which forcing value each RK4 stage sees (start, middle, middle, end).
pub const STAGE_TRIG: [usize; 4] = [0, 1, 1, 2];

/// Model time between two samples at one parameter point: the forcing period
/// 2 pi / frequency of a forced model, else `sample_interval` (autonomous models);
/// errors name the forcing frequency or `sample_interval`.
pub fn sample_period(ev: &Evaluator, sample_interval: f64) -> Result<f64> {
    let m = ev.model();
    if m.is_forced() {
        let w = ev.frequency();
        if !(w.is_finite() && w > 0.0) {
            return Err(Error::invalid(
                "forcing frequency",
                format!(
                    "model {} has forcing frequency {w}; it must be positive",
                    m.name()
                ),
            ));
        }
        return Ok(2.0 * std::f64::consts::PI / w);
    }
    if !(sample_interval.is_finite() && sample_interval > 0.0) {
        return Err(Error::invalid(
            "sample_interval",
            format!(
                "{sample_interval}: the autonomous model {} needs a positive, finite model \
                 time between samples",
                m.name()
            ),
        ));
    }
    Ok(sample_interval)
}

/// Where a stroboscopic run of a compiled model ended.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelOrbit {
    /// The sampled observable after each sampled period.
    pub samples: Vec<f64>,
    /// The last good state.
    pub x: Vec<f64>,
    /// The stop code and the (global) period in which it happened, if it stopped.
    pub stop: Option<(u32, u32)>,
}

/// The scalar reference of the orbit sweeps: from state `x0` at the start of global period
/// `first` (model time `first N h`), `transient` discarded periods, then `samples` periods
/// after each of which `on_sample(ev, t, x)` sees the state (at forcing phase 0). Step
/// g (= p N + k) runs from time g h with the forcing of [`step_trig`]; after it the stop
/// condition is checked at time (g + 1) h with the end-of-step forcing, and a stop ends the
/// run. Returns the last good state and the stop (code, global period). Twin of `advance`
/// in `shaders/orbit.wgsl`.
pub fn model_periods(
    ev: &mut Evaluator,
    x0: &[f64],
    h: f64,
    table: &[[f64; 2]],
    periods: (u32, u32, u32),
    mut on_sample: impl FnMut(&mut Evaluator, f64, &[f64]),
) -> (Vec<f64>, Option<(u32, u32)>) {
    let n = (table.len() / 2) as u64;
    let (x, stop) = model_steps(ev, x0, h, table, periods, |ev, t, x, end| {
        if end {
            on_sample(ev, t, x)
        }
    });
    (x, stop.map(|(code, g)| (code, ((g - 1) / n) as u32)))
}

/// [`model_periods`] calling `on_step(ev, t, x, end_of_period)` after every step of the
/// kept periods (`end_of_period` true at the sample); the stop is (code, global step
/// number counted from 1, so that it ended at model time g h).
pub fn model_steps(
    ev: &mut Evaluator,
    x0: &[f64],
    h: f64,
    table: &[[f64; 2]],
    (first, transient, samples): (u32, u32, u32),
    mut on_step: impl FnMut(&mut Evaluator, f64, &[f64], bool),
) -> (Vec<f64>, Option<(u32, u64)>) {
    let n = table.len() / 2;
    let dim = x0.len();
    let mut x = x0.to_vec();
    let mut next = vec![0.0; dim];
    let mut work = vec![0.0; 5 * dim];
    for p in first..first + transient + samples {
        let kept = p >= first + transient;
        for k in 0..n {
            let g = (p as usize * n + k) as f64;
            let trig = step_trig(table, k);
            rk4_stages(g * h, &x, h, &mut next, &mut work, |stage, ts, y, dy| {
                ev.deriv_table(ts, y, trig[STAGE_TRIG[stage]], dy)
            });
            if let Some(code) = ev.stop_table(g * h + h, &next, trig[2]) {
                return (x, Some((code, (p as usize * n + k + 1) as u64)));
            }
            x.copy_from_slice(&next);
            if kept {
                let end = (p as usize * n + k + 1) as f64;
                on_step(ev, end * h, &x, k + 1 == n);
            }
        }
    }
    (x, None)
}

/// [`model_periods`] recording observable `obs` at each sample.
pub fn model_strobe(
    ev: &mut Evaluator,
    x0: &[f64],
    h: f64,
    table: &[[f64; 2]],
    periods: (u32, u32, u32),
    obs: usize,
) -> ModelOrbit {
    let mut o = vec![0.0; ev.model().observables().len()];
    let mut samples = Vec::with_capacity(periods.2 as usize);
    let (x, stop) = model_periods(ev, x0, h, table, periods, |ev, t, x| {
        ev.observe_table(t, x, [1.0, 0.0], &mut o);
        samples.push(o[obs]);
    });
    ModelOrbit { samples, x, stop }
}

//! `bench --tune`: the GPU kernel knobs ([`Tuning`]) tried on the benchmark sweep on one
//! adapter: every candidate's throughput, and the fastest. The knobs change no result: every
//! candidate must give the default's result to the bit, or the run fails.

use super::{BenchSize, Timing};
use crate::engine::{Engine, Precision};
use crate::error::{Error, Result};
use crate::gpu::{Context, Shape, Tuning, LANES, MAX_STEPS_PER_DISPATCH, WORKGROUPS};
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep};
use std::fmt;
use std::time::Instant;

/// Steps per dispatch tried besides the default (about 2^27 instance-steps per dispatch):
/// short dispatches (more submissions) and long ones up to the kernel's maximum.
const STEPS_PER_DISPATCH: [u32; 2] = [1000, MAX_STEPS_PER_DISPATCH];

/// The candidates on `ctx`: the adapter type's default first, then every lane count with
/// the default and each of [`STEPS_PER_DISPATCH`] steps per dispatch, less the one that is
/// the default again, then every other workgroup size of [`WORKGROUPS`] the adapter allows
/// with the default lanes and dispatch length.
pub fn candidates(ctx: &Context) -> Vec<Tuning> {
    let default = Tuning::default();
    let mut out = vec![default];
    for lanes in LANES {
        for steps in [None].into_iter().chain(STEPS_PER_DISPATCH.map(Some)) {
            if steps.is_none() && lanes == default.lanes(ctx) {
                continue;
            }
            out.push(Tuning {
                lanes: Some(lanes),
                steps_per_dispatch: steps,
                ..default
            });
        }
    }
    for workgroup in WORKGROUPS {
        if workgroup != default.workgroup() && workgroup <= ctx.summary.max_invocations {
            out.push(Tuning {
                workgroup: Some(workgroup),
                ..default
            });
        }
    }
    out
}

/// The sweep on `engine`, timed (readback included).
fn timed(engine: &Engine, sweep: &Sweep, measure: &OrbitMeasure) -> Result<(Timing, OrbitResult)> {
    let t = Instant::now();
    let r = engine.run_orbits(sweep, measure, &Progress::hidden())?;
    let timing = Timing {
        seconds: t.elapsed().as_secs_f64().max(1e-9),
        steps: r.steps,
    };
    Ok((timing, r))
}

/// One candidate's run.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneRow {
    /// The knobs as given (`None`: the adapter type's default).
    pub tuning: Tuning,
    /// The kernel shape this adapter ran with (lanes per invocation, workgroup size).
    pub shape: Shape,
    /// Wall time and work of the benchmark sweep.
    pub timing: Timing,
}

/// Every candidate's throughput on one adapter, and the fastest.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneReport {
    /// The sweep size.
    pub size: BenchSize,
    /// The adapter (name, backend, driver).
    pub adapter: String,
    /// Its device type (`Cpu` for a software adapter, `DiscreteGpu` ...).
    pub device_type: String,
    /// Kernel precision.
    pub precision: Precision,
    /// One row per candidate, the default first.
    pub rows: Vec<TuneRow>,
    /// Index of the fastest row.
    pub best: usize,
}

/// Runs the benchmark sweep of `size` on `ctx` once per [`candidates`] entry (pipelines
/// compiled before timing) and checks that every result equals the default's.
///
/// # Errors
/// Invalid size; GPU errors; [`Error::Unsupported`] for f64 without `SHADER_F64`;
/// [`Error::Gpu`] if a candidate changes the result (a kernel bug).
pub fn run_tune(ctx: &Context, precision: Precision, size: BenchSize) -> Result<TuneReport> {
    let (sweep, measure) = size.sweep()?;
    let (small, small_measure) = BenchSize {
        columns: 1,
        periods: 17,
    }
    .sweep()?;
    let mut rows = Vec::new();
    let mut reference = None;
    for tuning in candidates(ctx) {
        let engine = Engine::Gpu {
            ctx: ctx.clone(),
            precision,
            tuning,
        };
        // Warm-up: compiles this lane count's pipelines outside the timed run.
        engine.run_orbits(&small, &small_measure, &Progress::hidden())?;
        let (timing, result) = timed(&engine, &sweep, &measure)?;
        match &reference {
            None => reference = Some(result),
            Some(r) if *r == result => {}
            Some(_) => {
                return Err(Error::Gpu(format!(
                    "tuning {} changed the result of the benchmark sweep (it must not)",
                    label(&tuning, tuning.shape(ctx))
                )))
            }
        }
        rows.push(TuneRow {
            tuning,
            shape: tuning.shape(ctx),
            timing,
        });
    }
    let best = (0..rows.len())
        .max_by(|&a, &b| rows[a].timing.rate().total_cmp(&rows[b].timing.rate()))
        .unwrap_or(0);
    Ok(TuneReport {
        size,
        adapter: ctx.describe(),
        device_type: ctx.summary.device_type.clone(),
        precision,
        rows,
        best,
    })
}

/// "lanes 4 (default), workgroup 64 (default), steps/dispatch 1000": the shape run with,
/// and "default" for knobs left to the adapter type.
fn label(t: &Tuning, shape: Shape) -> String {
    let default = |set: bool| if set { "" } else { " (default)" };
    let steps = t
        .steps_per_dispatch
        .map_or("default".to_string(), |v| v.to_string());
    format!(
        "lanes {}{}, workgroup {}{}, steps/dispatch {steps}",
        shape.lanes,
        default(t.lanes.is_some()),
        shape.workgroup,
        default(t.workgroup.is_some())
    )
}

impl TuneReport {
    /// The report as JSON: the adapter, the sweep, one object per candidate (its knobs,
    /// `null` for the adapter type's default, the lanes it ran with, seconds and
    /// instance-steps/s) and the index of the fastest.
    pub fn json(&self) -> serde_json::Value {
        let rows: Vec<serde_json::Value> = self
            .rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "lanes": r.tuning.lanes,
                    "workgroup": r.tuning.workgroup,
                    "steps_per_dispatch": r.tuning.steps_per_dispatch,
                    "lanes_used": r.shape.lanes,
                    "workgroup_used": r.shape.workgroup,
                    "seconds": r.timing.seconds,
                    "instance_steps": r.timing.steps,
                    "instance_steps_per_s": r.timing.rate(),
                })
            })
            .collect();
        serde_json::json!({
            "adapter": self.adapter,
            "device_type": self.device_type,
            "precision": precision_name(self.precision),
            "sweep": {
                "instances": self.size.columns,
                "periods": self.size.periods,
                "steps_per_period": 200,
            },
            "candidates": rows,
            "best": self.best,
            "best_tuning": self.rows[self.best].tuning.spec(),
            "identical_results": true,
        })
    }
}

fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    }
}

impl fmt::Display for TuneReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "tuning on {}, {}: {} instances x {} periods x 200 RK4 steps",
            self.adapter,
            precision_name(self.precision),
            self.size.columns,
            self.size.periods
        )?;
        writeln!(
            f,
            "  {:<62} {:>18} {:>9}",
            "candidate", "instance-steps/s", "seconds"
        )?;
        for (i, r) in self.rows.iter().enumerate() {
            let mark = if i == self.best { '*' } else { ' ' };
            writeln!(
                f,
                "{mark} {:<62} {:>18.3e} {:>9.3}",
                label(&r.tuning, r.shape),
                r.timing.rate(),
                r.timing.seconds
            )?;
        }
        let (best, default) = (&self.rows[self.best], &self.rows[0]);
        let apply = match best.tuning.spec() {
            s if s.is_empty() => String::new(),
            s => format!("; use it with {}={s}", crate::gpu::TUNING_ENV),
        };
        write!(
            f,
            "best: {}: {:.3e} instance-steps/s, {:.2}x the default; every candidate gave the \
             default's result to the bit{apply}",
            label(&best.tuning, best.shape),
            best.timing.rate(),
            best.timing.rate() / default.timing.rate()
        )
    }
}

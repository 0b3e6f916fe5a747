//! `render --dry-run`: each scene's cost and its estimated time on the chosen backend, from
//! a short calibration run; nothing of the scene itself is integrated and nothing written.

use super::RenderArgs;
use crate::budget::{bytes, scene_cost};
use crate::engine::compute_model_cells;
use crate::engine::Engine;
use crate::error::Result;
use crate::plots::RunContext;
use crate::scene::Plot;
use crate::scene::Scene;
use crate::shard::{open_engine, Part, PILOT_COLUMNS};
use crate::sweep::progress::duration;
use crate::sweep::{Axis, OrbitMeasure, Progress, Sweep, X0};
use std::time::Instant;

/// Most instances of a calibration run (enough to fill the software adapter or the CPU).
const CALIBRATION_INSTANCES: u64 = 4096;

/// Shortest calibration run that is timed, seconds.
const CALIBRATION_SECONDS: f64 = 0.2;

/// Prints the cost and estimate of every scene (`part`: the run is one shard of several).
pub fn print(
    scenes: &[Scene],
    ctx: &RunContext,
    args: &RenderArgs,
    part: Option<Part>,
) -> Result<()> {
    for scene in scenes {
        let cost = scene_cost(scene, args.points);
        let backend = ctx.backend.unwrap_or(scene.backend);
        println!(
            "scene \"{}\": {:.3e} instance-steps, peak memory {}, output {}",
            scene.output,
            cost.instance_steps,
            bytes(cost.peak_bytes),
            bytes(cost.output_bytes)
        );
        let Some((engine, fit)) = calibrate(scene, ctx)? else {
            println!(
                "  time: not estimated (a single trajectory or an analysis on the CPU, \
                 seconds to minutes; not sharded)"
            );
            continue;
        };
        let steps = cost.instance_steps + fit.pilot_steps;
        let total = fit.fixed + steps / fit.rate;
        println!(
            "  estimated time on {}: {} ({:.2e} instance-steps/s and {} fixed, from a \
             calibration of {:.2e} instance-steps; backend {:?})",
            engine.describe(),
            duration(total),
            fit.rate,
            duration(fit.fixed),
            fit.calibrated,
            backend
        );
        let shards = (total / args.target_time).ceil().max(1.0);
        let per_shard = fit.fixed + steps / shards / fit.rate;
        println!(
            "  shards for at most {} each: {shards} (about {} per shard){}",
            duration(args.target_time),
            duration(per_shard),
            part.map_or(String::new(), |p| format!(
                "; this is shard {} of {}",
                p.index, p.count
            ))
        );
    }
    Ok(())
}

/// A calibration run of p periods on an engine, returning its wall time in seconds.
type TimedRun = dyn Fn(&Engine, u32) -> Result<f64>;

/// What a calibration found: time = fixed + steps / rate.
struct Fit {
    rate: f64,
    fixed: f64,
    /// Instance-steps of the automatic y range's pilot, beyond the scene's cost.
    pilot_steps: f64,
    /// Instance-steps integrated by the calibration.
    calibrated: f64,
}

/// Times short runs of a sample of the scene's instances (columns or cells spread over the
/// axes, every initial state) for p and 2p periods, after one run that warms the pipeline:
/// the rate is the slope, the fixed time the engine's opening, the first run's extra time
/// and the intercept. `None` for kinds without a sweep (and continuation diagrams).
fn calibrate(scene: &Scene, ctx: &RunContext) -> Result<Option<(Engine, Fit)>> {
    let quiet = RunContext {
        progress: false,
        resume: None,
        ..ctx.clone()
    };
    let (run, max_periods, pilot_steps): (Box<TimedRun>, u32, f64) = match &scene.plot {
        Plot::Bifurcation(spec) => {
            let (sweep, measure) = spec.sweep(&scene.model, &scene.values);
            if sweep.x0 == X0::Continue {
                return Ok(None);
            }
            let ics = sweep.ics() as u64;
            let k = (CALIBRATION_INSTANCES / ics).clamp(1, sweep.x.steps as u64) as u32;
            let sample = Sweep {
                x: Axis::new(sweep.x.param, sweep.x.lo, sweep.x.hi, k),
                ..sweep.clone()
            };
            let s = measure.strobe;
            let pilot = match measure.y_range {
                Some(_) => 0.0,
                None => {
                    sweep.x.steps.min(PILOT_COLUMNS) as f64
                        * ics as f64
                        * (s.transient_periods + measure.pilot()) as f64
                        * s.steps_per_period as f64
                }
            };
            let run = move |e: &Engine, p: u32| {
                let m = OrbitMeasure {
                    strobe: crate::analysis::orbit::Strobe {
                        transient_periods: 0,
                        samples: p,
                        ..s
                    },
                    y_range: Some((-1.0, 1.0)),
                    tail: 0,
                    ..measure
                };
                let start = Instant::now();
                e.run_orbits(&sample, &m, &Progress::hidden())?;
                Ok(start.elapsed().as_secs_f64())
            };
            (Box::new(run), s.transient_periods + s.samples, pilot)
        }
        Plot::ChaosMap(spec) => {
            let total = spec.x.steps as u64 * spec.y.steps as u64;
            let ics = spec.x0.count() as u64;
            let k = (CALIBRATION_INSTANCES / ics).clamp(1, total);
            let cells: Vec<f64> = (0..k)
                .flat_map(|i| {
                    let n = i * total / k;
                    spec.cells_in(&scene.model, &scene.values, n..n + 1)
                })
                .collect();
            let job = crate::engine::MapJob::new(scene, spec);
            let run = move |e: &Engine, p: u32| {
                let mut j = job.clone();
                j.spec.strobe.transient_periods = 0;
                j.spec.strobe.samples = p;
                j.spec.max_period = j.spec.max_period.min((p as usize / 2).max(1));
                let start = Instant::now();
                compute_model_cells(&cells, &j.job(), e, &quiet)?;
                Ok(start.elapsed().as_secs_f64())
            };
            (Box::new(run), spec.transient_periods + spec.periods, 0.0)
        }
        _ => return Ok(None),
    };
    let opened = Instant::now();
    let (engine, _) = open_engine(scene, ctx)?;
    let open = opened.elapsed().as_secs_f64();
    let instance_steps = calibration_steps(scene);
    // Double the periods until a run takes long enough to time.
    let mut p = 2u32.min(max_periods.max(1));
    let warm = run(&engine, p)?;
    let mut t1 = run(&engine, p)?;
    while t1 < CALIBRATION_SECONDS && 4 * p <= max_periods {
        p *= 2;
        t1 = run(&engine, p)?;
    }
    let t2 = run(&engine, 2 * p)?;
    let (s1, s2) = (instance_steps * p as f64, instance_steps * 2.0 * p as f64);
    let slope = if t2 > t1 {
        (t2 - t1) / (s2 - s1)
    } else {
        t2 / s2
    };
    let intercept = (t1 - slope * s1).max(0.0);
    let fixed = open + (warm - t1).max(0.0) + intercept;
    let calibrated = instance_steps * (3 * p) as f64 + instance_steps * 2.0;
    Ok(Some((
        engine,
        Fit {
            rate: 1.0 / slope.max(1e-15),
            fixed,
            pilot_steps,
            calibrated,
        },
    )))
}

/// Instance-steps per period of the calibration sample of `scene`.
fn calibration_steps(scene: &Scene) -> f64 {
    match &scene.plot {
        Plot::Bifurcation(spec) => {
            let (sweep, m) = spec.sweep(&scene.model, &scene.values);
            let ics = sweep.ics() as u64;
            let k = (CALIBRATION_INSTANCES / ics).clamp(1, sweep.x.steps as u64);
            (k * ics) as f64 * m.strobe.steps_per_period as f64
        }
        Plot::ChaosMap(spec) => {
            let total = spec.x.steps as u64 * spec.y.steps as u64;
            let ics = spec.x0.count() as u64;
            let k = (CALIBRATION_INSTANCES / ics).clamp(1, total);
            // The state and one tangent vector per initial state.
            2.0 * (k * ics) as f64 * spec.steps_per_period as f64
        }
        _ => 0.0,
    }
}

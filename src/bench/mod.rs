//! Throughput benchmarks: the same orbit sweep on the GPU backend, on the CPU backend (the
//! SIMD lanes path, all cores and one thread) and on the scalar CPU path (all cores), in
//! one process; the Lyapunov map in `map`.

mod json;
mod machine;
mod map;
pub mod tune;

pub use json::bench_json;
pub use machine::{executed_rk4_step_flops, rk4_step_flops, tangent_step_flops, Machine};
pub use map::{run_map_bench, MapBench, MapBenchReport, MapBenchSize};

use crate::analysis::orbit::{sample_period, trig_table, Strobe};
use crate::engine::{Engine, Precision};
use crate::error::{Error, Result};
use crate::gpu::{Context, Tuning};
use crate::model::{Params, Variant};
use crate::sweep::lanes::LaneGroup;
use crate::sweep::{Axis, OrbitMeasure, Progress, Sweep, X0};
use rayon::prelude::*;
use std::fmt;
use std::time::Instant;

/// Size of the benchmark sweep: `columns` values of kp in 7 700 - 13 000 (non-divergent, so
/// every instance runs to the end), `periods` forcing periods of 200 RK4 steps each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BenchSize {
    /// Instances (one per column, from rest).
    pub columns: u32,
    /// Forcing periods per instance (the last 16 are samples).
    pub periods: u32,
}

impl Default for BenchSize {
    fn default() -> Self {
        BenchSize {
            columns: 16384,
            periods: 50,
        }
    }
}

impl BenchSize {
    /// The benchmark sweep and measure of this size.
    pub fn sweep(&self) -> Result<(Sweep, OrbitMeasure)> {
        let most = crate::sweep::MAX_COLUMNS as f64;
        crate::model::check_range("--size", self.columns as f64, 1.0, most)?;
        crate::model::check_range("--periods", self.periods as f64, 17.0, 1e5)?;
        let model = Variant::Linearized.shared();
        let sweep = Sweep {
            base: Params::default().values_for(&model),
            x: Axis::new(model.param_index("kp")?, 7700.0, 13000.0, self.columns),
            x0: X0::Rest,
            sample_interval: 0.0,
            model,
        };
        let measure = OrbitMeasure {
            strobe: Strobe {
                steps_per_period: 200,
                transient_periods: self.periods - 16,
                samples: 16,
            },
            observable: sweep.model.observable_index("u")?,
            bins: 256,
            y_range: Some((-40.0, 60.0)),
            tail: 16,
        };
        Ok((sweep, measure))
    }

    /// Flops per RK4 step as the sweep's instances execute them
    /// ([`executed_rk4_step_flops`] at the first column; every column decides the model's
    /// selections alike).
    pub fn executed_flops(&self) -> Result<u64> {
        let (sweep, _) = self.sweep()?;
        Ok(executed_rk4_step_flops(&sweep.model, &sweep.values(0)))
    }
}

/// Wall time and work of one backend's run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// Wall seconds, readback included.
    pub seconds: f64,
    /// Instance-steps integrated.
    pub steps: u64,
}

impl Timing {
    /// Instance-steps per second.
    pub fn rate(&self) -> f64 {
        self.steps as f64 / self.seconds
    }
}

/// Throughputs of the same sweep on each backend.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// The sweep size.
    pub size: BenchSize,
    /// Adapter of the GPU run.
    pub adapter: String,
    /// Precision of the GPU run.
    pub precision: Precision,
    /// GPU backend.
    pub gpu: Timing,
    /// CPU backend (SIMD lanes path), all rayon threads.
    pub cpu: Timing,
    /// The scalar CPU path (the lanes path one instance at a time), all rayon threads.
    pub cpu_scalar: Timing,
    /// Rayon threads of the CPU run.
    pub threads: usize,
    /// CPU backend on one thread, if measured.
    pub cpu_single: Option<Timing>,
}

fn time(engine: &Engine, sweep: &Sweep, measure: &OrbitMeasure) -> Result<Timing> {
    let t = Instant::now();
    let r = engine.run_orbits(sweep, measure, &Progress::hidden())?;
    Ok(Timing {
        seconds: t.elapsed().as_secs_f64().max(1e-9),
        steps: r.steps,
    })
}

/// The sweep's orbits on the scalar CPU path: the lanes path one instance at a time (a
/// [`LaneGroup`] of one lane: the same compiled kernel and protocol in scalar f64
/// arithmetic, as a hand-written scalar loop would run it), rayon over instances on all
/// threads; the samples are not binned.
fn time_scalar(sweep: &Sweep, measure: &OrbitMeasure) -> Result<Timing> {
    let model = &*sweep.model;
    let s = measure.strobe;
    let n = s.steps_per_period;
    let table = trig_table(n, model.is_forced());
    let obs = measure.observable;
    let x0 = vec![0.0; model.n_states()];
    let columns: Vec<Vec<f64>> = (0..sweep.x.steps).map(|c| sweep.values(c)).collect();
    let t = Instant::now();
    let steps = columns
        .par_iter()
        .map(|v| {
            let h = sample_period(&model.evaluator(v), 0.0)? / n as f64;
            let mut one = LaneGroup::<1>::new(model, [v], [h], [&x0]);
            let [orbit] = one.run(&table, (0, s.transient_periods, s.samples), obs);
            let done = match orbit.stop {
                Some((_, p)) => p + 1,
                None => s.transient_periods + s.samples,
            };
            Ok(done as u64 * n as u64)
        })
        .sum::<Result<u64>>()?;
    Ok(Timing {
        seconds: t.elapsed().as_secs_f64().max(1e-9),
        steps,
    })
}

/// Runs the benchmark sweep of `size` on the GPU (`ctx`, `precision`; pipelines compiled
/// before timing), on the CPU with all threads, on the scalar CPU path with all threads and, if `single_thread`, on the CPU with one thread.
///
/// # Errors
/// Invalid size; GPU errors; [`Error::Unsupported`] for f64 without `SHADER_F64`.
pub fn run_bench(
    ctx: &Context,
    precision: Precision,
    size: BenchSize,
    single_thread: bool,
) -> Result<BenchReport> {
    let (sweep, measure) = size.sweep()?;
    let gpu = Engine::Gpu {
        ctx: ctx.clone(),
        precision,
        tuning: Tuning::from_env()?,
    };
    // Warm-up: compiles the pipelines outside the timed run.
    let (small, small_measure) = BenchSize {
        columns: 1,
        periods: 17,
    }
    .sweep()?;
    gpu.run_orbits(&small, &small_measure, &Progress::hidden())?;
    let gpu_t = time(&gpu, &sweep, &measure)?;
    let cpu_t = time(&Engine::Cpu, &sweep, &measure)?;
    let cpu_scalar = time_scalar(&sweep, &measure)?;
    let cpu_single = if single_thread {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .map_err(|e| Error::Unsupported(format!("cannot start a one-thread pool: {e}")))?;
        Some(pool.install(|| time(&Engine::Cpu, &sweep, &measure))?)
    } else {
        None
    };
    Ok(BenchReport {
        size,
        adapter: ctx.describe(),
        precision,
        gpu: gpu_t,
        cpu: cpu_t,
        cpu_scalar,
        threads: rayon::current_num_threads(),
        cpu_single,
    })
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = match self.precision {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        };
        writeln!(
            f,
            "sweep: {} instances x {} periods x 200 RK4 steps (kp 7700-13000, linearized)",
            self.size.columns, self.size.periods
        )?;
        writeln!(
            f,
            "gpu  {p} on {}: {:.3e} instance-steps/s ({:.2} s)",
            self.adapter,
            self.gpu.rate(),
            self.gpu.seconds
        )?;
        writeln!(
            f,
            "cpu  f64 SIMD lanes, {} threads: {:.3e} instance-steps/s ({:.2} s)",
            self.threads,
            self.cpu.rate(),
            self.cpu.seconds
        )?;
        writeln!(
            f,
            "cpu  f64 scalar, {} threads: {:.3e} instance-steps/s ({:.2} s)",
            self.threads,
            self.cpu_scalar.rate(),
            self.cpu_scalar.seconds
        )?;
        if let Some(c1) = self.cpu_single {
            writeln!(
                f,
                "cpu  f64 SIMD lanes, 1 thread: {:.3e} instance-steps/s ({:.2} s)",
                c1.rate(),
                c1.seconds
            )?;
        }
        write!(
            f,
            "ratio cpu SIMD/scalar: {:.2}x, gpu/cpu: {:.2}x",
            self.cpu.rate() / self.cpu_scalar.rate(),
            self.gpu.rate() / self.cpu.rate()
        )?;
        if let Some(c1) = self.cpu_single {
            write!(f, ", gpu/cpu 1 thread: {:.2}x", self.gpu.rate() / c1.rate())?;
        }
        Ok(())
    }
}

//! Throughput benchmark of chaos maps: the same Lyapunov map (`compute_model_cells`) on the
//! GPU backend and on the CPU backend, in cells per second.

use super::Timing;
use crate::analysis::lyapunov::LyapunovSpec;
use crate::analysis::orbit::Strobe;
use crate::engine::{compute_model_cells, Engine, ModelJob, Precision};
use crate::error::Result;
use crate::gpu::{Context, Tuning};
use crate::model::{check_range, Model, Variant};
use crate::plots::RunContext;
use std::fmt;
use std::time::Instant;

/// RK4 steps per forcing period of the map benchmark.
const STEPS_PER_PERIOD: u32 = 100;

/// Size of the map benchmark: `side` x `side` cells over kp 4 000 - 13 000 A/m x kd -2..2 A s/m
/// (chaotic, periodic and a few divergent cells), from rest, `periods` transient and
/// `periods` averaged forcing periods of 100 RK4 steps each.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapBenchSize {
    /// Cells per axis.
    pub side: u32,
    /// Transient periods, and averaged periods.
    pub periods: u32,
}

impl Default for MapBenchSize {
    fn default() -> Self {
        MapBenchSize {
            side: 64,
            periods: 200,
        }
    }
}

/// The cells of a map benchmark (parameter values, one set per cell) and what each computes.
#[derive(Debug, Clone)]
pub struct MapBench {
    /// The model (the bundled linearised maglev model).
    pub model: &'static Model,
    /// `model.n_params()` values per cell.
    pub cells: Vec<f64>,
    /// The one initial state (rest).
    pub x0: Vec<f64>,
    /// Step, transient, averaging window, period search and dead band.
    pub spec: LyapunovSpec,
}

impl MapBench {
    /// Cells of the map.
    pub fn n_cells(&self) -> usize {
        self.cells.len() / self.model.n_params()
    }

    /// The job as the cell backends take it.
    pub fn job(&self) -> ModelJob<'_> {
        ModelJob {
            model: self.model,
            x0: &self.x0,
            sample_interval: 0.0,
            spec: &self.spec,
            attractor_tol: 1e-3,
        }
    }
}

impl MapBenchSize {
    /// The cells and the per-cell job of this size: the model's defaults with kp and kd
    /// on the grid.
    ///
    /// # Errors
    /// [`crate::Error::OutOfRange`] naming `--map-side` or `--map-periods`.
    pub fn map(&self) -> Result<MapBench> {
        check_range("--map-side", self.side as f64, 1.0, 2000.0)?;
        check_range("--map-periods", self.periods as f64, 2.0, 1e5)?;
        let model = Variant::Linearized.model();
        let (kp, kd) = (model.param_index("kp")?, model.param_index("kd")?);
        let n = self.side;
        let at = |lo: f64, hi: f64, i: u32| lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64;
        let mut cells = Vec::with_capacity((n * n) as usize * model.n_params());
        for j in 0..n {
            for i in 0..n {
                let mut v = model.defaults();
                v[kp] = at(4000.0, 13000.0, i);
                v[kd] = at(-2.0, 2.0, j);
                cells.extend(v);
            }
        }
        Ok(MapBench {
            model,
            cells,
            x0: vec![0.0; model.n_states()],
            spec: LyapunovSpec {
                strobe: Strobe {
                    steps_per_period: STEPS_PER_PERIOD,
                    transient_periods: self.periods,
                    samples: self.periods,
                },
                max_period: 32.min(self.periods as usize / 2).max(1),
                period_tol: 1e-5,
                dead_band: 1e-3,
            },
        })
    }
}

/// Timings of the same map on each backend.
#[derive(Debug, Clone, PartialEq)]
pub struct MapBenchReport {
    /// The map size.
    pub size: MapBenchSize,
    /// Adapter of the GPU run.
    pub adapter: String,
    /// Precision of the GPU run.
    pub precision: Precision,
    /// GPU backend (`steps`: instance-steps of the whole map, stopped cells counted fully).
    pub gpu: Timing,
    /// CPU backend, all rayon threads.
    pub cpu: Timing,
    /// Rayon threads of the CPU run.
    pub threads: usize,
}

impl MapBenchReport {
    /// Cells of the map.
    pub fn cells(&self) -> u64 {
        self.size.side as u64 * self.size.side as u64
    }
}

fn time(engine: &Engine, cells: &[f64], job: &ModelJob, steps: u64) -> Result<Timing> {
    let t = Instant::now();
    compute_model_cells(cells, job, engine, &RunContext::default())?;
    Ok(Timing {
        seconds: t.elapsed().as_secs_f64().max(1e-9),
        steps,
    })
}

/// Runs the map of `size` on the GPU (`ctx`, `precision`; pipelines compiled before timing)
/// and on the CPU with all threads, once each.
///
/// # Errors
/// Invalid size; GPU errors; [`crate::Error::Unsupported`] for f64 without `SHADER_F64`.
pub fn run_map_bench(
    ctx: &Context,
    precision: Precision,
    size: MapBenchSize,
) -> Result<MapBenchReport> {
    let map = size.map()?;
    let (cells, job) = (&map.cells, map.job());
    let s = map.spec.strobe;
    let steps =
        map.n_cells() as u64 * (s.transient_periods + s.samples) as u64 * s.steps_per_period as u64;
    let gpu = Engine::Gpu {
        ctx: ctx.clone(),
        precision,
        tuning: Tuning::from_env()?,
    };
    // Warm-up: compiles the pipelines outside the timed run.
    let one = &cells[..map.model.n_params()];
    compute_model_cells(one, &job, &gpu, &RunContext::default())?;
    let gpu_t = time(&gpu, cells, &job, steps)?;
    let cpu_t = time(&Engine::Cpu, cells, &job, steps)?;
    Ok(MapBenchReport {
        size,
        adapter: ctx.describe(),
        precision,
        gpu: gpu_t,
        cpu: cpu_t,
        threads: rayon::current_num_threads(),
    })
}

impl fmt::Display for MapBenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = match self.precision {
            Precision::F32 => "f32",
            Precision::F64 => "f64",
        };
        let n = self.cells() as f64;
        writeln!(
            f,
            "lyapunov map: {0} x {0} cells (kp 4000-13000 x kd -2..2, linearized), {1} + {1} \
             periods x {STEPS_PER_PERIOD} RK4 steps with the tangent",
            self.size.side, self.size.periods
        )?;
        writeln!(
            f,
            "gpu  {p} on {}: {:.3e} cells/s, {:.3e} instance-steps/s ({:.2} s)",
            self.adapter,
            n / self.gpu.seconds,
            self.gpu.rate(),
            self.gpu.seconds
        )?;
        writeln!(
            f,
            "cpu  f64, {} threads: {:.3e} cells/s, {:.3e} instance-steps/s ({:.2} s)",
            self.threads,
            n / self.cpu.seconds,
            self.cpu.rate(),
            self.cpu.seconds
        )?;
        write!(
            f,
            "map ratio gpu/cpu: {:.2}x",
            self.cpu.seconds / self.gpu.seconds
        )
    }
}

//! Throughput benchmark of chaos maps: the same Lyapunov map (`compute_cells`) on the GPU
//! backend and on the CPU backend, in cells per second.

use super::Timing;
use crate::analysis::lyapunov::LyapunovSpec;
use crate::analysis::orbit::Strobe;
use crate::engine::{compute_cells, CellJob};
use crate::engine::{Engine, Precision};
use crate::error::Result;
use crate::gpu::{Context, Tuning};
use crate::model::{check_range, Params, State, Variant};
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

impl MapBenchSize {
    /// The cells and the per-cell job of this size.
    ///
    /// # Errors
    /// [`crate::Error::OutOfRange`] naming `--map-side` or `--map-periods`.
    pub fn map(&self) -> Result<(Vec<Params>, CellJob)> {
        check_range("--map-side", self.side as f64, 1.0, 2000.0)?;
        check_range("--map-periods", self.periods as f64, 2.0, 1e5)?;
        let n = self.side;
        let at = |lo: f64, hi: f64, i: u32| lo + (hi - lo) * i as f64 / (n.max(2) - 1) as f64;
        let mut cells = Vec::with_capacity((n * n) as usize);
        for j in 0..n {
            for i in 0..n {
                let mut p = Params::default();
                p.set("kp", at(4000.0, 13000.0, i), "kp")?;
                p.set("kd", at(-2.0, 2.0, j), "kd")?;
                cells.push(p);
            }
        }
        let job = CellJob {
            model: Variant::Linearized,
            x0: vec![State::zeros()],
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
            attractor_tol: 1e-3,
        };
        Ok((cells, job))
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

fn time(engine: &Engine, cells: &[Params], job: &CellJob, steps: u64) -> Result<Timing> {
    let t = Instant::now();
    compute_cells(cells, job, engine, &RunContext::default())?;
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
    let (cells, job) = size.map()?;
    let s = job.spec.strobe;
    let steps =
        cells.len() as u64 * (s.transient_periods + s.samples) as u64 * s.steps_per_period as u64;
    let gpu = Engine::Gpu {
        ctx: ctx.clone(),
        precision,
        tuning: Tuning::from_env()?,
    };
    // Warm-up: compiles the pipelines outside the timed run.
    compute_cells(&cells[..1], &job, &gpu, &RunContext::default())?;
    let gpu_t = time(&gpu, &cells, &job, steps)?;
    let cpu_t = time(&Engine::Cpu, &cells, &job, steps)?;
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

//! Where sweeps run: the opened backend ([`Engine`]), the `auto` rule, the run options
//! ([`RunContext`]) and the chaos-map cells on either backend ([`compute_model_cells`]).

mod cells;
mod tiles;

pub use crate::backend::{Backend, Precision};
pub use cells::{compute_model_cells, CellResult, CellRun, Instance, MapJob, ModelJob};
pub use tiles::{tile_cells, tiles_line, TILE_BYTES};

/// Instance-steps per second of `bench` (its default sweep) on the 2-core development
/// machine, the measurement `auto` rests on (BENCHMARKS.md, "The automatic backend").
pub struct Measured {
    /// The software adapter (lavapipe, Vulkan) in f32.
    pub software_f32: f64,
    /// The software adapter in f64.
    pub software_f64: f64,
    /// The CPU backend (f64, all threads).
    pub cpu: f64,
}

/// The figures of BENCHMARKS.md's "The automatic backend" (update both together).
pub const MEASURED: Measured = Measured {
    software_f32: 3.09e8,
    software_f64: 1.60e8,
    cpu: 2.17e8,
};

/// The `auto` rule for an adapter: `Ok(why)` to run on it, `Err(why)` to run on the CPU. A
/// hardware GPU (discrete, integrated, virtual) always wins; a software adapter only on
/// Vulkan (lavapipe, the one measured) and only where [`MEASURED`] found it faster than the
/// CPU backend in `precision`; f64 needs `SHADER_F64`.
pub fn auto_choice(
    gpu: &AdapterSummary,
    precision: Precision,
) -> std::result::Result<String, String> {
    if precision == Precision::F64 && !gpu.f64 {
        return Err(format!("adapter '{}' lacks f64 (SHADER_F64)", gpu.name));
    }
    if matches!(
        gpu.device_type.as_str(),
        "DiscreteGpu" | "IntegratedGpu" | "VirtualGpu"
    ) {
        return Ok(format!("a {} GPU", gpu.device_type));
    }
    let software = match precision {
        Precision::F32 => MEASURED.software_f32,
        Precision::F64 => MEASURED.software_f64,
    };
    let rates = format!(
        "software adapter {software:.1e} vs CPU {:.1e} instance-steps/s measured (BENCHMARKS.md)",
        MEASURED.cpu
    );
    if gpu.backend != "Vulkan" {
        Err(format!(
            "software adapter '{}' on {} was not measured; {rates}",
            gpu.name, gpu.backend
        ))
    } else if software > MEASURED.cpu {
        Ok(rates)
    } else {
        Err(rates)
    }
}

use crate::error::Result;
use crate::gpu::{AdapterSummary, Context, Tuning};
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// An opened backend that runs sweeps.
// One engine per run, passed by reference: the GPU variant's 200 bytes cost nothing that
// boxing would save.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Engine {
    /// The f64 CPU reference path.
    Cpu,
    /// A GPU context with the precision of its kernels and the dispatch knobs.
    Gpu {
        /// The opened adapter.
        ctx: Context,
        /// Kernel precision.
        precision: Precision,
        /// Batch and dispatch sizes (results do not depend on them).
        tuning: Tuning,
    },
}

impl Engine {
    /// Opens `backend`: for the GPU, the adapter matching `adapter` (or `$MAGLEV_ADAPTER`),
    /// checking that it supports `precision`; for `auto`, that adapter or the CPU by
    /// [`auto_choice`], with one line saying which and why (no adapter at all: the CPU).
    ///
    /// # Errors
    /// With `gpu`: [`crate::Error::NoAdapter`], [`crate::Error::Gpu`], or
    /// [`crate::Error::Unsupported`] for f64 on an adapter without `SHADER_F64`.
    pub fn open(
        backend: Backend,
        precision: Precision,
        adapter: Option<&str>,
    ) -> Result<(Engine, Option<String>)> {
        if backend != Backend::Auto {
            return Ok((Engine::open_exactly(backend, precision, adapter)?, None));
        }
        let (engine, why) = match Context::open(adapter) {
            // An adapter the user named must exist; otherwise no adapter means the CPU.
            Err(e) if adapter.is_some() => return Err(e),
            Err(_) => (Engine::Cpu, "no GPU adapter found".to_string()),
            Ok(ctx) => match auto_choice(&ctx.summary, precision) {
                Ok(why) => (Engine::on(ctx, precision)?, why),
                Err(why) => (Engine::Cpu, why),
            },
        };
        let why = format!("backend auto: {}: {why}", engine.describe());
        Ok((engine, Some(why)))
    }

    /// Opens `backend` as named (`auto` is handled by [`Engine::open`]).
    fn open_exactly(
        backend: Backend,
        precision: Precision,
        adapter: Option<&str>,
    ) -> Result<Engine> {
        match backend {
            Backend::Cpu => Ok(Engine::Cpu),
            Backend::Gpu | Backend::Auto => Engine::on(Context::open(adapter)?, precision),
        }
    }

    /// The GPU engine on `ctx`, checking that it supports `precision`.
    fn on(ctx: Context, precision: Precision) -> Result<Engine> {
        if precision == Precision::F64 && !ctx.summary.f64 {
            return Err(crate::Error::Unsupported(format!(
                "--precision f64 needs SHADER_F64, which adapter '{}' lacks; use \
                 --precision f32 or --backend cpu",
                ctx.summary.name
            )));
        }
        Ok(Engine::Gpu {
            ctx,
            precision,
            tuning: Tuning::from_env()?,
        })
    }

    /// One line naming the backend, adapter and precision (for provenance).
    pub fn describe(&self) -> String {
        match self {
            Engine::Cpu => "cpu (f64, rayon)".to_string(),
            Engine::Gpu {
                ctx,
                precision,
                tuning,
            } => {
                let p = match precision {
                    Precision::F32 => "f32",
                    Precision::F64 => "f64",
                };
                match tuning.spec() {
                    s if s.is_empty() => format!("gpu {} ({p})", ctx.describe()),
                    s => format!("gpu {} ({p}, tuning {s})", ctx.describe()),
                }
            }
        }
    }

    /// Runs an orbit sweep (stroboscopic density diagram) on this backend.
    ///
    /// # Errors
    /// Invalid sweep or measure (the field is named), backend limits, GPU failures,
    /// [`crate::Error::Interrupted`].
    pub fn run_orbits(
        &self,
        sweep: &Sweep,
        measure: &OrbitMeasure,
        progress: &Progress,
    ) -> Result<OrbitResult> {
        match self {
            Engine::Cpu => crate::sweep::cpu::run_orbits(sweep, measure, progress),
            Engine::Gpu {
                ctx,
                precision,
                tuning,
            } => crate::gpu::run_orbits(ctx, *precision, tuning, sweep, measure, progress),
        }
    }
}

/// How to run: choices from the command line that are not part of the scene.
#[derive(Debug, Clone, Default)]
pub struct RunContext {
    /// Backend override (`--backend`); `None` uses the scene's.
    pub backend: Option<Backend>,
    /// Precision override (`--precision`); `None` uses the scene's.
    pub precision: Option<Precision>,
    /// Adapter name filter (`--adapter`).
    pub adapter: Option<String>,
    /// Show progress bars.
    pub progress: bool,
    /// Also write per-point data where the kind supports it (`--points`).
    pub points: bool,
    /// Set by Ctrl-C; long runs stop between chunks with `Error::Interrupted`.
    pub cancel: Arc<AtomicBool>,
    /// Keep the completed chunks of long sweeps under this output folder and reuse them when
    /// the same command runs again (see `shard`); `None`: chunks stay in memory.
    pub resume: Option<std::path::PathBuf>,
    /// Instance-steps per chunk of a long sweep (`None`: `shard::DEFAULT_CHUNK_STEPS`).
    pub chunk_steps: Option<f64>,
}

/// What ran a sweep, for provenance and figure text (kept with the chunks of a sharded run,
/// so that `merge` writes what a single run writes).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Ran {
    /// [`Engine::describe`].
    pub engine: String,
    /// "f32" or "f64".
    pub precision: String,
}

impl Ran {
    /// "GPU f32", "GPU f64" or "CPU f64".
    pub fn short(&self) -> String {
        match self.engine.starts_with("gpu") {
            true => format!("GPU {}", self.precision),
            false => "CPU f64".into(),
        }
    }
}

impl Engine {
    /// The description and precision of this engine.
    pub fn ran(&self) -> Ran {
        let precision = match self {
            Engine::Gpu {
                precision: Precision::F32,
                ..
            } => "f32",
            _ => "f64",
        };
        Ran {
            engine: self.describe(),
            precision: precision.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn adapter(backend: &str, device_type: &str, f64: bool) -> AdapterSummary {
        AdapterSummary {
            name: "a".into(),
            backend: backend.into(),
            device_type: device_type.into(),
            driver: String::new(),
            f64,
            timestamps: false,
            max_storage_binding: 0,
            max_buffer: 0,
            max_storage_buffers: 0,
            max_workgroups_per_dim: 0,
            max_invocations: 0,
        }
    }

    /// Oracle: the rule as BENCHMARKS.md states it, case by case, against [`MEASURED`].
    #[test]
    fn auto_takes_hardware_gpus_and_the_software_adapter_only_where_measured_faster() {
        use Precision::{F32, F64};
        for (kind, backend) in [
            ("DiscreteGpu", "Metal"),
            ("IntegratedGpu", "Gl"),
            ("VirtualGpu", "Dx12"),
        ] {
            assert!(
                auto_choice(&adapter(backend, kind, false), F32).is_ok(),
                "{kind}"
            );
            assert!(
                auto_choice(&adapter(backend, kind, false), F64).is_err(),
                "{kind} f64"
            );
        }
        let lavapipe = adapter("Vulkan", "Cpu", true);
        assert_eq!(
            auto_choice(&lavapipe, F32).is_ok(),
            MEASURED.software_f32 > MEASURED.cpu
        );
        assert_eq!(
            auto_choice(&lavapipe, F64).is_ok(),
            MEASURED.software_f64 > MEASURED.cpu
        );
        assert!(auto_choice(&adapter("Gl", "Cpu", false), F32).is_err());
    }
}

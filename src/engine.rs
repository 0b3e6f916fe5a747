//! Where sweeps run: the user's choice of backend and precision.

/// Which backend runs parameter sweeps.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// WGSL compute shaders through wgpu (a real GPU or the lavapipe software adapter).
    #[default]
    Gpu,
    /// The f64 CPU reference path (rayon over instances).
    Cpu,
}

/// Floating-point precision of GPU sweeps (the CPU path is always f64).
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// 32-bit floats (every adapter).
    #[default]
    F32,
    /// 64-bit floats (adapters with SHADER_F64, e.g. Vulkan; lavapipe has it).
    F64,
}

use crate::error::Result;
use crate::gpu::{Context, Tuning};
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep};

/// An opened backend that runs sweeps.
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
    /// checking that it supports `precision`.
    ///
    /// # Errors
    /// [`crate::Error::NoAdapter`], [`crate::Error::Gpu`], or [`crate::Error::Unsupported`]
    /// for f64 on an adapter without `SHADER_F64`.
    pub fn open(backend: Backend, precision: Precision, adapter: Option<&str>) -> Result<Engine> {
        match backend {
            Backend::Cpu => Ok(Engine::Cpu),
            Backend::Gpu => {
                let ctx = Context::open(adapter)?;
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
                    tuning: Tuning::default(),
                })
            }
        }
    }

    /// One line naming the backend, adapter and precision (for provenance).
    pub fn describe(&self) -> String {
        match self {
            Engine::Cpu => "cpu (f64, rayon)".to_string(),
            Engine::Gpu { ctx, precision, .. } => {
                let p = match precision {
                    Precision::F32 => "f32",
                    Precision::F64 => "f64",
                };
                format!("gpu {} ({p})", ctx.describe())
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

//! The user's choice of where sweeps run: backend and precision. Plain values below the
//! scene, the engine and the GPU kernels, which all name them.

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
    /// A hardware GPU when there is one, else the faster of the software adapter and the CPU
    /// (by the measured rule of [`crate::engine::auto_choice`]); never an error for a missing adapter.
    #[default]
    Auto,
    /// WGSL compute shaders through wgpu (a real GPU or the lavapipe software adapter).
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

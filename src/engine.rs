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

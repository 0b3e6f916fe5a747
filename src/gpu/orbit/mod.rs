//! GPU backend of orbit sweeps: uploads the instances, runs `shaders/orbit.wgsl` in bounded
//! dispatches and reads the histogram and the per-instance records back.
//!
//! The protocol is the CPU's (`sweep::cpu`): transient, `pilot` leading samples (when the
//! y range is automatic), the range from the extremes of the instances still running, their
//! pilot samples binned, then the remaining samples binned as they come; finally the samples
//! of instances that stopped later are taken back out (`subtract_stopped`).

mod plan;
mod run;

use super::shader::orbit_source;
use super::Context;
use crate::engine::Precision;
use crate::error::{Error, Result};
use crate::model::Variant;
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep, X0};
use std::sync::Arc;

/// Most RK4 steps one invocation takes per dispatch. lavapipe silently ends every loop after
/// 65 535 iterations per invocation (GPU_NOTES.md); with the outer per-period loop and the
/// set-up loops an invocation stays near 30 100 iterations (count in `shaders/orbit.wgsl`),
/// and `bin_pilot` runs at most `PILOT_MAX`.
pub const MAX_STEPS_PER_DISPATCH: u32 = 24_000;

/// Invocations per workgroup (`@workgroup_size` in `shaders/orbit.wgsl`).
const WORKGROUP: u32 = 64;

/// Knobs of the GPU run that do not change its results (tests prove it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tuning {
    /// Instances per batch (rounded up to a multiple of 64; default: as many as the
    /// storage-binding limit allows).
    pub batch: Option<u32>,
    /// RK4 steps per dispatch (1..=MAX_STEPS_PER_DISPATCH; default: about 2^27 instance-steps
    /// per dispatch, so a dispatch lasts well under a second on lavapipe).
    pub steps_per_dispatch: Option<u32>,
    /// Instances per invocation, 1, 2 or 4 (default: 4 on CPU adapters, 1 on GPUs).
    pub lanes: Option<u32>,
    /// Workgroups per dispatch dimension before folding into the second (default and
    /// maximum: the adapter's limit, 65 535 on lavapipe).
    pub workgroups_per_dim: Option<u32>,
}

impl Tuning {
    /// Instances per invocation on `ctx`.
    pub(super) fn lanes(&self, ctx: &Context) -> u32 {
        self.lanes.unwrap_or(if ctx.summary.device_type == "Cpu" {
            4
        } else {
            1
        })
    }
}

/// The compiled orbit kernel of one precision and variant.
pub(crate) struct OrbitPipelines {
    layout: wgpu::BindGroupLayout,
    advance: wgpu::ComputePipeline,
    bin_pilot: wgpu::ComputePipeline,
}

fn pipelines(
    ctx: &Context,
    precision: Precision,
    variant: Variant,
    lanes: u32,
) -> Result<Arc<OrbitPipelines>> {
    let key = format!("orbit {precision:?} {} {lanes}", variant.name());
    let mut cache = ctx.pipelines.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((_, p)) = cache.iter().find(|(k, _)| *k == key) {
        return Ok(p.clone());
    }
    let file = "orbit.wgsl (with common, maglev, rk4)";
    let module = ctx.shader_module(file, &orbit_source(precision, variant, lanes))?;
    let entry = |binding: u32, ty: wgpu::BufferBindingType| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
    let mut entries = vec![
        entry(0, wgpu::BufferBindingType::Uniform),
        entry(1, storage(true)),
    ];
    entries.extend((2..8).map(|b| entry(b, storage(false))));
    entries.push(entry(8, wgpu::BufferBindingType::Uniform));
    let layout = ctx
        .device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("orbit"),
            entries: &entries,
        });
    let pipeline_layout = ctx
        .device
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("orbit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
    let advance = ctx.compute_pipeline(file, &module, &pipeline_layout, "advance")?;
    let bin_pilot = ctx.compute_pipeline(file, &module, &pipeline_layout, "bin_pilot")?;
    let p = Arc::new(OrbitPipelines {
        layout,
        advance,
        bin_pilot,
    });
    cache.push((key, p.clone()));
    Ok(p)
}

/// Bytes of `values` as `real` of the given precision.
pub(super) fn encode(precision: Precision, values: &[f64]) -> Vec<u8> {
    match precision {
        Precision::F32 => values
            .iter()
            .flat_map(|&v| (v as f32).to_le_bytes())
            .collect(),
        Precision::F64 => values.iter().flat_map(|&v| v.to_le_bytes()).collect(),
    }
}

/// `real` values of the given precision from bytes.
pub(super) fn decode(precision: Precision, bytes: &[u8]) -> Vec<f64> {
    match precision {
        Precision::F32 => bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().expect("4 bytes")) as f64)
            .collect(),
        Precision::F64 => bytes
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect(),
    }
}

/// Runs an orbit sweep on the GPU in `precision`.
///
/// # Errors
/// Invalid sweep or measure; [`Error::Unsupported`] for `X0::Continue`, for f64 on an adapter
/// without `SHADER_F64`, or when the buffers exceed the adapter's limits; [`Error::Shader`],
/// [`Error::Gpu`]; [`Error::Interrupted`] when cancelled (checked between dispatches).
pub fn run_orbits(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
) -> Result<OrbitResult> {
    sweep.validate("sweep")?;
    measure.validate("measure", sweep.x.steps)?;
    if sweep.x0 == X0::Continue {
        return Err(Error::Unsupported(
            "x0 = continue (continuation) runs on the CPU only; pass --backend cpu".into(),
        ));
    }
    if precision == Precision::F64 && !ctx.summary.f64 {
        return Err(Error::Unsupported(format!(
            "--precision f64 needs SHADER_F64, which adapter '{}' lacks; use --precision f32 \
             or --backend cpu",
            ctx.summary.name
        )));
    }
    if let Some(s) = tuning.steps_per_dispatch {
        crate::model::check_range(
            "tuning.steps_per_dispatch",
            s as f64,
            1.0,
            MAX_STEPS_PER_DISPATCH as f64,
        )?;
    }
    let lanes = tuning.lanes(ctx);
    if !super::shader::LANES.contains(&lanes) {
        return Err(Error::OutOfRange {
            field: "tuning.lanes".into(),
            value: lanes.to_string(),
            allowed: "1, 2 or 4".into(),
        });
    }
    let pipes = pipelines(ctx, precision, sweep.variant, lanes)?;
    plan::Run::new(ctx, precision, tuning, sweep, measure, pipes)?.execute(progress)
}

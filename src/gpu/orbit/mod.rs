//! GPU backend of orbit sweeps: uploads the instances, runs `shaders/orbit.wgsl` in bounded
//! dispatches and reads the histogram and the per-instance records back.
//!
//! The protocol is the CPU's (`sweep::cpu`): transient, `pilot` leading samples (when the
//! y range is automatic), the range from the extremes of the instances still running, their
//! pilot samples binned, then the remaining samples binned as they come; finally the samples
//! of instances that stopped later are taken back out (`subtract_stopped`).

mod plan;
mod run;

use super::kernel::{self, Pipelines, Tuning};
use super::shader::orbit_source;
use super::Context;
use crate::engine::Precision;
use crate::error::{Error, Result};
use crate::model::{State, Variant};
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep, X0};
use std::sync::Arc;

/// Most RK4 steps one invocation takes per dispatch. lavapipe silently ends every loop after
/// 65 535 iterations per invocation (GPU_NOTES.md); with the outer per-period loop and the
/// set-up loops an invocation stays near 30 100 iterations (count in `shaders/orbit.wgsl`),
/// and `bin_pilot` runs at most `PILOT_MAX`.
pub const MAX_STEPS_PER_DISPATCH: u32 = 24_000;

/// Indices of the orbit kernel's entry points in its [`Pipelines`].
pub(super) const ADVANCE: usize = 0;
/// See [`ADVANCE`].
pub(super) const BIN_PILOT: usize = 1;

fn pipelines(
    ctx: &Context,
    precision: Precision,
    variant: Variant,
    lanes: u32,
) -> Result<Arc<Pipelines>> {
    use wgpu::BufferBindingType::{Storage, Uniform};
    let mut bindings = vec![Uniform, Storage { read_only: true }];
    bindings.extend([Storage { read_only: false }; 6]);
    bindings.extend([Uniform, Storage { read_only: false }]);
    kernel::pipelines(
        ctx,
        &format!("orbit {precision:?} {} {lanes}", variant.name()),
        "orbit.wgsl (with common, maglev, rk4)",
        || orbit_source(precision, variant, lanes),
        &bindings,
        &["advance", "bin_pilot"],
    )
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
    run(ctx, precision, tuning, sweep, measure, progress, false).map(|(r, _)| r)
}

/// [`run_orbits`] that also records the stroboscopic state of every sample it takes (the
/// GPU's own points, for `--points`): per instance, oldest first, `samples_taken` of them.
///
/// # Errors
/// Those of [`run_orbits`]; [`Error::Invalid`] naming `--points` when the points exceed the
/// adapter's storage-binding limit (checked before any work).
pub fn run_orbits_with_points(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
) -> Result<(OrbitResult, Vec<Vec<State>>)> {
    let (r, points) = run(ctx, precision, tuning, sweep, measure, progress, true)?;
    Ok((r, points.unwrap_or_default()))
}

fn run(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
    points: bool,
) -> Result<(OrbitResult, Option<Vec<Vec<State>>>)> {
    sweep.validate("sweep")?;
    measure.validate("measure", sweep.x.steps)?;
    // The forcing table holds 2 N half-step values in a fixed-size uniform buffer.
    crate::model::check_range(
        "measure.steps_per_period",
        measure.strobe.steps_per_period as f64,
        4.0,
        crate::gpu::layout::TABLE_LEN as f64,
    )
    .map_err(|e| e.map_allowed(|a| format!("{a} on the GPU backend (the CPU has no limit)")))?;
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
    let lanes = tuning.check(ctx, MAX_STEPS_PER_DISPATCH)?;
    let pipes = pipelines(ctx, precision, sweep.variant, lanes)?;
    plan::Run::new(ctx, precision, tuning, sweep, measure, pipes, points)?.execute(progress)
}

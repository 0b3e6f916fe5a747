//! GPU backend of largest Lyapunov exponents of any compiled model: every (cell, initial
//! state) instance runs `shaders/lyapunov.wgsl` (state and one tangent vector by RK4 with
//! the model's exact Jacobian, renormalised every period, Benettin) and is classified on the
//! host as the CPU's [`largest_lyapunov`](crate::analysis::lyapunov::largest_lyapunov) does
//! it.

mod run;

pub use run::{cell_bytes, check_cells_fit};

use super::kernel::{Pipelines, Shape, Tuning};
use super::shader::{self, lyapunov_source};
use super::Context;
use crate::analysis::lyapunov::{Lyapunov, LyapunovSpec};
use crate::backend::Precision;
use crate::error::{Error, Result};
use crate::gpu::layout::TABLE_LEN;
use crate::model::Model;
use crate::sweep::{Progress, MAX_INSTANCES};
use std::sync::Arc;

/// Largest `max_period` (periods compared per sample) the GPU kernel accepts.
pub const MAX_RING: u32 = 4096;

/// Loop iterations one invocation may run per dispatch: lavapipe silently ends every loop
/// after 65 535 in total (GPU_NOTES.md); the count is in `shaders/lyapunov.wgsl`.
const LOOP_BUDGET: u64 = 30_000;

/// Levels of the kernel's power-of-two split (`SPLIT_LEVELS`, at most 10).
const SPLIT_LEVELS: u64 = 10;

/// What one GPU Lyapunov run of a compiled model computes: instance i is cell
/// `i / ics` started from initial state `i % ics` at model time 0.
#[derive(Debug, Clone, Copy)]
pub struct ModelCells<'a> {
    /// The model.
    pub model: &'a Model,
    /// The parameter values of every cell, `model.n_params()` per cell, in order.
    pub cells: &'a [f64],
    /// The initial states, `model.n_states()` values each, the same for every cell.
    pub x0: &'a [f64],
    /// Model time between two samples (renormalisations) of an autonomous model; a forced
    /// model uses its forcing period (`analysis::orbit::sample_period`).
    pub sample_interval: f64,
    /// Step, transient, window, period search and dead band.
    pub spec: &'a LyapunovSpec,
}

impl ModelCells<'_> {
    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.cells.len() / self.model.n_params().max(1)
    }

    /// Initial states per cell.
    pub fn ics(&self) -> usize {
        self.x0.len() / self.model.n_states()
    }
}

/// One instance's outcome on the GPU, for any model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelTangent {
    /// Exponent, period and class as the CPU's `largest_lyapunov` reports them, or the stop
    /// (its time from the step count: the end of the failing step, or of the period whose
    /// tangent norm was zero or not finite).
    pub lyapunov: Lyapunov,
    /// Component-wise minimum of the window's stroboscopic samples (zeros when stopped).
    pub lo: Vec<f64>,
    /// Component-wise maximum of the same samples (zeros when stopped).
    pub hi: Vec<f64>,
}

/// Periods compared per sample: min(max_period, samples / 2), as `detect_period` searches.
fn ring(spec: &LyapunovSpec) -> u32 {
    (spec.max_period as u64).min(spec.strobe.samples as u64 / 2) as u32
}

/// Most RK4 steps per dispatch for `ring` and N steps per period so that an invocation stays
/// within 30 000 loop iterations (counted in `shaders/lyapunov.wgsl`): at most
/// `steps + (steps / N + 2) * per_period + setup`, capped at the orbit kernel's maximum.
pub fn max_steps_per_dispatch(ring: u32, steps_per_period: u32) -> u32 {
    let lanes = 4;
    let per_period = 1 + ring as u64 + lanes * (2 * SPLIT_LEVELS + 1);
    let setup = SPLIT_LEVELS;
    let n = steps_per_period.max(1) as u64;
    let room = LOOP_BUDGET.saturating_sub(setup + 2 * per_period);
    let steps = room * n / (n + per_period);
    steps.clamp(1, super::MAX_STEPS_PER_DISPATCH as u64) as u32
}

fn pipelines(
    ctx: &Context,
    precision: Precision,
    model: &Model,
    shape: Shape,
) -> Result<Arc<Pipelines>> {
    use wgpu::BufferBindingType::{Storage, Uniform};
    let rw = Storage { read_only: false };
    let source = lyapunov_source(precision, model, shape)?;
    let rest = [rw, rw, rw, rw, Uniform, Uniform];
    shader::model_pipelines(
        ctx,
        "lyapunov",
        precision,
        model,
        shape,
        source,
        &rest,
        &["advance"],
    )
}

/// Runs every instance of `job` (any compiled model) on the GPU in `precision` and
/// classifies it.
///
/// The exponent is the mean log-growth per unit normalised time of one tangent vector
/// (started along u) over the `spec.strobe.samples` periods after the transient; the period
/// is `detect_period`'s over the same window, applied to streamed differences (the same
/// comparisons), and the class `Class::of`. f64 runs the CPU's operations (forcing from the
/// same table, the model's exact Jacobian) and agrees with it to rounding on non-chaotic
/// orbits.
///
/// # Errors
/// [`Error::OutOfRange`] for an invalid `spec` and for what the kernel cannot do
/// (`steps_per_period` above 2048, `max_period` above [`MAX_RING`], more than 2^32 - 1 steps
/// per instance, too many instances), naming the field; [`Error::Unsupported`] for f64
/// without `SHADER_F64` or buffers above the adapter's limits; [`Error::Shader`],
/// [`Error::Gpu`]; [`Error::Interrupted`] when cancelled (checked between dispatches).
pub fn run_model_lyapunov(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    job: &ModelCells,
    progress: &Progress,
) -> Result<Vec<ModelTangent>> {
    let spec = job.spec;
    spec.validate()?;
    let s = &spec.strobe;
    let on_gpu = |allowed: String| format!("{allowed} on the GPU backend (the CPU has no limit)");
    crate::model::check_range(
        "steps_per_period",
        s.steps_per_period as f64,
        1.0,
        TABLE_LEN as f64,
    )
    .map_err(|e| e.map_allowed(on_gpu))?;
    if ring(spec) > MAX_RING {
        return Err(Error::OutOfRange {
            field: "max_period".into(),
            value: spec.max_period.to_string(),
            allowed: on_gpu(format!("at most {MAX_RING}")),
        });
    }
    let total = (s.transient_periods as u64 + s.samples as u64) * s.steps_per_period as u64;
    if total > u32::MAX as u64 {
        return Err(Error::OutOfRange {
            field: "periods".into(),
            value: format!("{} + {} transient", s.samples, s.transient_periods),
            allowed: on_gpu(format!(
                "(transient_periods + periods) * steps_per_period <= {}",
                u32::MAX
            )),
        });
    }
    // The log-growth is kept as a mantissa times 2^exponent with an i32 exponent; each
    // averaged period adds at most the precision's exponent range to it.
    let per_period: u64 = if precision == Precision::F64 {
        1075
    } else {
        150
    };
    if s.samples as u64 * per_period > i32::MAX as u64 {
        return Err(Error::OutOfRange {
            field: "periods".into(),
            value: s.samples.to_string(),
            allowed: on_gpu(format!("at most {}", i32::MAX as u64 / per_period)),
        });
    }
    let (np, ns) = (job.model.n_params(), job.model.n_states());
    if job.x0.is_empty()
        || !job.x0.len().is_multiple_of(ns)
        || !job.x0.iter().all(|x| x.is_finite())
    {
        return Err(Error::invalid(
            "x0",
            format!("give finite initial states of {ns} values each, at least one"),
        ));
    }
    if np == 0 || !job.cells.len().is_multiple_of(np) {
        return Err(Error::invalid(
            "cells",
            format!("give {np} parameter values per cell"),
        ));
    }
    let n = job.n_cells() as u64 * job.ics() as u64;
    if n > MAX_INSTANCES {
        return Err(Error::OutOfRange {
            field: "cells".into(),
            value: format!("{} cells x {} initial states", job.n_cells(), job.ics()),
            allowed: format!("at most {MAX_INSTANCES} instances"),
        });
    }
    if precision == Precision::F64 && !ctx.summary.f64 {
        return Err(Error::Unsupported(format!(
            "--precision f64 needs SHADER_F64, which adapter '{}' lacks; use --precision f32 \
             or --backend cpu",
            ctx.summary.name
        )));
    }
    let max_steps = max_steps_per_dispatch(ring(spec), s.steps_per_period);
    let shape = tuning.check(ctx, max_steps)?;
    if n == 0 {
        return Ok(Vec::new());
    }
    let folded = crate::gpu::orbit::kernel_model(job.model, job.cells)?;
    let job = &ModelCells {
        model: folded.as_ref().unwrap_or(job.model),
        ..*job
    };
    let pipes = pipelines(ctx, precision, job.model, shape)?;
    run::Run::new(ctx, precision, tuning, job, pipes, shape, max_steps)?.execute(progress)
}

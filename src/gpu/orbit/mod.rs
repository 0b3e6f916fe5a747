//! GPU backend of orbit sweeps of any compiled model: uploads the columns and initial
//! states, runs `shaders/orbit.wgsl` (assembled with the model's generated library) in
//! bounded dispatches and reads the histogram and the per-instance records back.
//!
//! The protocol is the CPU's (`sweep::cpu`): transient, `pilot` leading samples (when the
//! y range is automatic), the range from the extremes of the instances still running, their
//! pilot samples binned, then the remaining samples binned as they come; finally the samples
//! of instances that stopped later are taken back out (`subtract_stopped`).

mod plan;

pub use plan::column_bytes;
mod run;

use super::kernel::{Pipelines, Shape, Tuning};
use super::layout::column_len;
use super::shader::{self, orbit_source};
use super::Context;
use crate::analysis::orbit::sample_period;
use crate::backend::Precision;
use crate::error::{Error, Result};
use crate::model::{instance_values, specialize, Model};
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep, X0};
use std::sync::Arc;

/// Most RK4 steps one invocation takes per dispatch. lavapipe silently ends every loop after
/// 65 535 iterations per invocation (GPU_NOTES.md); with the outer per-period loop an
/// invocation stays near 30 001 iterations (count in `shaders/orbit.wgsl`), and `bin_pilot`
/// runs at most `PILOT_MAX`.
pub const MAX_STEPS_PER_DISPATCH: u32 = 24_000;

/// Indices of the orbit kernel's entry points in its [`Pipelines`].
pub(super) const ADVANCE: usize = 0;
/// See [`ADVANCE`].
pub(super) const BIN_PILOT: usize = 1;

/// An orbit sweep of a compiled model: instance i is column `i / ics` started from initial
/// state `i % ics` at model time 0.
#[derive(Debug, Clone, Copy)]
pub struct ModelSweep<'a> {
    /// The model.
    pub model: &'a Model,
    /// The parameter values of every column, `model.n_params()` per column, in order.
    pub columns: &'a [f64],
    /// The initial states, `model.n_states()` values each; every column starts from each.
    pub x0: &'a [f64],
    /// Model time between two samples of an autonomous model (a forced model samples once
    /// per forcing period, 2 pi / frequency, and ignores this).
    pub sample_interval: f64,
    /// Index of the sampled observable in `model.observables()`.
    pub observable: usize,
    /// Whether to record the state of every sample (`--points`).
    pub points: bool,
}

impl ModelSweep<'_> {
    /// Number of columns.
    pub fn n_columns(&self) -> usize {
        self.columns.len() / self.model.n_params().max(1)
    }

    /// Initial states per column.
    pub fn ics(&self) -> usize {
        self.x0.len() / self.model.n_states()
    }

    /// Number of instances.
    pub fn instances(&self) -> usize {
        self.n_columns() * self.ics()
    }

    /// The values of column `c`.
    pub fn column(&self, c: usize) -> &[f64] {
        let np = self.model.n_params();
        &self.columns[c * np..(c + 1) * np]
    }
}

/// The model a kernel runs for instances with parameter `values` (n_params each): `model`
/// with every parameter that is zero in all of them folded in as a constant
/// ([`specialize`]), or `None` when none is. A zero switches a term off (a shock or bump
/// amplitude, a margin, "0 = derived"), and the folded kernel does not pay for it per step
/// (the bench sweep's maglev kernel: 2.5x faster on lavapipe); a parameter is zero or not,
/// so the pipeline cache holds few kernels per model.
///
/// # Errors
/// As [`specialize`].
pub(crate) fn kernel_model(model: &Model, values: &[f64]) -> Result<Option<Model>> {
    let np = model.n_params();
    let zero: Vec<(usize, f64)> = (0..np)
        .filter(|&k| values.iter().skip(k).step_by(np).all(|&v| v == 0.0))
        .map(|k| (k, 0.0))
        .collect();
    match zero.is_empty() {
        true => Ok(None),
        false => specialize(model, &zero).map(Some),
    }
}

/// The `columns` records of the kernels: per column (or cell) of `values` (n_params each)
/// the RK4 step T / N and the model's instance values ([`column_len`] reals).
///
/// # Errors
/// Values outside the model's ranges (`params.NAME`), a bad sample period.
pub(crate) fn column_records(
    model: &Model,
    values: &[f64],
    steps_per_period: u32,
    sample_interval: f64,
) -> Result<Vec<f64>> {
    let len = column_len(model);
    let np = model.n_params();
    let n = values.len().checked_div(np).unwrap_or(0);
    let mut out = Vec::with_capacity(n * len);
    for c in 0..n {
        let v = &values[c * np..(c + 1) * np];
        model.check(v)?;
        let period = sample_period(&model.evaluator(v), sample_interval)?;
        out.push(period / steps_per_period as f64);
        out.extend(instance_values(model, v));
    }
    Ok(out)
}

fn pipelines(
    ctx: &Context,
    precision: Precision,
    model: &Model,
    shape: Shape,
) -> Result<Arc<Pipelines>> {
    use wgpu::BufferBindingType::{Storage, Uniform};
    let rw = Storage { read_only: false };
    let source = orbit_source(precision, model, shape)?;
    let rest = [rw, rw, rw, rw, rw, rw, Uniform, Uniform, rw];
    let entries = ["advance", "bin_pilot"];
    shader::model_pipelines(
        ctx, "orbit", precision, model, shape, source, &rest, &entries,
    )
}

/// Runs the orbit sweep `sweep` on the GPU in `precision`: its columns' parameter values
/// and its initial states handed to [`run_model_orbits`].
///
/// # Errors
/// Invalid sweep or measure; [`Error::Unsupported`] for `X0::Continue`; as
/// [`run_model_orbits`].
pub fn run_orbits(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
) -> Result<OrbitResult> {
    grid(ctx, precision, tuning, sweep, measure, progress, false).map(|(r, _)| r)
}

/// [`run_orbits`] that also records the stroboscopic state of every sample it takes (the
/// GPU's own points, for `--points`): per instance, oldest first, `samples_taken` states of
/// `n_states` values each, one after the other.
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
) -> Result<(OrbitResult, Vec<Vec<f64>>)> {
    grid(ctx, precision, tuning, sweep, measure, progress, true)
}

/// A [`Sweep`] as a [`ModelSweep`].
fn grid(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
    points: bool,
) -> Result<(OrbitResult, Vec<Vec<f64>>)> {
    sweep.validate("sweep")?;
    if sweep.x0 == X0::Continue {
        return Err(Error::Unsupported(
            "x0 = continue (continuation) runs on the CPU only; pass --backend cpu".into(),
        ));
    }
    let columns: Vec<f64> = (0..sweep.x.steps).flat_map(|c| sweep.values(c)).collect();
    let x0: Vec<f64> = sweep.states().concat();
    let grid = ModelSweep {
        model: &sweep.model,
        columns: &columns,
        x0: &x0,
        sample_interval: sweep.sample_interval,
        observable: measure.observable,
        points,
    };
    run_model_orbits(ctx, precision, tuning, &grid, measure, progress)
}

/// Runs an orbit sweep of any compiled model on the GPU in `precision` (`measure.observable`
/// is not read: `sweep.observable` says what is sampled). With `sweep.points`, also returns
/// every instance's sampled states, oldest first, `n_states` values each (else no points).
///
/// # Errors
/// Invalid sweep or measure, naming the field; [`Error::Invalid`] naming `--points` when the
/// points exceed the adapter's storage-binding limit; [`Error::Unsupported`] for f64 on an
/// adapter without `SHADER_F64`, or when the buffers exceed the adapter's limits;
/// [`Error::Model`]
/// when the model's WGSL cannot be generated; [`Error::Shader`], [`Error::Gpu`];
/// [`Error::Interrupted`] when cancelled (checked between dispatches).
pub fn run_model_orbits(
    ctx: &Context,
    precision: Precision,
    tuning: &Tuning,
    sweep: &ModelSweep,
    measure: &OrbitMeasure,
    progress: &Progress,
) -> Result<(OrbitResult, Vec<Vec<f64>>)> {
    let m = sweep.model;
    let (np, ns) = (m.n_params(), m.n_states());
    if sweep.columns.is_empty() || np == 0 || !sweep.columns.len().is_multiple_of(np) {
        return Err(Error::invalid(
            "sweep.columns",
            format!("give {np} parameter values per column, at least one column (a model without parameters has nothing to sweep)"),
        ));
    }
    if sweep.x0.is_empty()
        || !sweep.x0.len().is_multiple_of(ns)
        || !sweep.x0.iter().all(|x| x.is_finite())
    {
        return Err(Error::invalid(
            "sweep.x0",
            format!("give finite initial states of {ns} values each, at least one"),
        ));
    }
    let columns = sweep.n_columns();
    if columns > crate::sweep::MAX_COLUMNS as usize
        || sweep.instances() as u64 > crate::sweep::MAX_INSTANCES
    {
        return Err(Error::OutOfRange {
            field: "sweep.columns".into(),
            value: format!("{columns} columns x {} initial states", sweep.ics()),
            allowed: format!(
                "at most {} columns and {} instances",
                crate::sweep::MAX_COLUMNS,
                crate::sweep::MAX_INSTANCES
            ),
        });
    }
    let measure = &OrbitMeasure {
        observable: sweep.observable,
        ..*measure
    };
    measure.validate("measure", m, columns as u32)?;
    // The forcing table holds 2 N half-step values in a fixed-size uniform buffer.
    crate::model::check_range(
        "measure.steps_per_period",
        measure.strobe.steps_per_period as f64,
        4.0,
        crate::gpu::layout::TABLE_LEN as f64,
    )
    .map_err(|e| e.map_allowed(|a| format!("{a} on the GPU backend (the CPU has no limit)")))?;
    if precision == Precision::F64 && !ctx.summary.f64 {
        return Err(Error::Unsupported(format!(
            "--precision f64 needs SHADER_F64, which adapter '{}' lacks; use --precision f32 \
             or --backend cpu",
            ctx.summary.name
        )));
    }
    let folded = kernel_model(m, sweep.columns)?;
    let sweep = &ModelSweep {
        model: folded.as_ref().unwrap_or(m),
        ..*sweep
    };
    let records = column_records(
        sweep.model,
        sweep.columns,
        measure.strobe.steps_per_period,
        sweep.sample_interval,
    )?;
    let shape = tuning.check(ctx, MAX_STEPS_PER_DISPATCH)?;
    let pipes = pipelines(ctx, precision, sweep.model, shape)?;
    plan::Run::new(ctx, precision, tuning, sweep, &records, measure, pipes)?.execute(progress)
}

//! The plan of a GPU orbit run: the per-instance buffers and batches (`gpu::kernel`), the
//! histogram, and the uploads of constants, column records, forcing table and initial
//! states.

use super::{ModelSweep, MAX_STEPS_PER_DISPATCH};
use crate::backend::Precision;
use crate::error::{Error, Result};
use crate::gpu::kernel::{
    check_fits, encode, forcing_tables, real_bytes, Batches, Pipelines, Shape, Slot, Tuning,
    STORAGE_RW,
};
use crate::gpu::layout::{
    column_len, Header, Track, MODE_RECORD, R_LEN, R_ONE, R_Y_HI, R_Y_LO, R_Y_SCALE,
};
use crate::gpu::Context;
use crate::model::Model;
use crate::sweep::OrbitMeasure;
use std::sync::Arc;

/// Per-instance buffers, in the order of `Batches::buffers`.
pub(super) const STATE: usize = 0;
pub(super) const TRACK: usize = 1;
pub(super) const EXTENT: usize = 2;
pub(super) const PILOT: usize = 3;
pub(super) const TAIL: usize = 4;
pub(super) const POINTS: usize = 5;

/// What the errors for exceeded adapter limits say.
const LIMIT_WORDS: (&str, &str) = (
    "sweep",
    "use fewer columns, initial states, bins or tail samples, or --backend cpu",
);

/// The per-instance buffers of a run of a model with `ns` states under `measure` (with
/// `--points`: every sample's state): (label, bytes per instance), in the order of
/// `Batches::buffers`.
fn strides(
    precision: Precision,
    ns: u64,
    measure: &OrbitMeasure,
    points: bool,
) -> [(&'static str, u64); 6] {
    let real = real_bytes(precision);
    let s = &measure.strobe;
    // One state per sample and instance with `--points`, else a placeholder record.
    let point_stride = ns * real * if points { s.samples as u64 } else { 1 };
    [
        ("state", ns * real),
        ("track", std::mem::size_of::<Track>() as u64),
        ("extent", 2 * real),
        ("pilot", measure.pilot().max(1) as u64 * real),
        ("tail", measure.tail.max(1) as u64 * real),
        ("points", point_stride),
    ]
}

/// GPU memory of one column of a sweep of `model` with `ics` initial states under `measure`:
/// (the largest share of one binding: the widest per-instance buffer of its instances, its
/// record or its histogram column; all its buffers together). A run of n columns binds at
/// most n times the first and allocates n times the second.
pub fn column_bytes(
    precision: Precision,
    model: &Model,
    measure: &OrbitMeasure,
    ics: u64,
    points: bool,
) -> (u64, u64) {
    let per_instance = strides(precision, model.n_states() as u64, measure, points);
    let widest = per_instance.iter().map(|s| s.1).max().unwrap_or(0);
    let all: u64 = per_instance.iter().map(|s| s.1).sum();
    let record = column_len(model) as u64 * real_bytes(precision);
    let hist = measure.bins as u64 * 4;
    (
        (widest * ics).max(record).max(hist),
        all * ics + record + hist,
    )
}

/// The buffers shared by every batch.
pub(super) struct Buffers {
    pub(super) consts: wgpu::Buffer,
    pub(super) columns: wgpu::Buffer,
    pub(super) hist: wgpu::Buffer,
}

/// One run: the plan (batches, strides), the buffers and their bind groups.
pub(super) struct Run<'a> {
    pub(super) ctx: &'a Context,
    pub(super) precision: Precision,
    pub(super) sweep: &'a ModelSweep<'a>,
    pub(super) measure: &'a OrbitMeasure,
    pub(super) pipes: Arc<Pipelines>,
    pub(super) bufs: Buffers,
    pub(super) batches: Batches,
    pub(super) header: Header,
    pub(super) chunk: u32,
    pub(super) shape: Shape,
    pub(super) real: u64,
    /// Whether every sample's state is recorded (`--points`).
    pub(super) points: bool,
}

impl<'a> Run<'a> {
    pub(super) fn new(
        ctx: &'a Context,
        precision: Precision,
        tuning: &Tuning,
        sweep: &'a ModelSweep<'a>,
        records: &[f64],
        measure: &'a OrbitMeasure,
        pipes: Arc<Pipelines>,
    ) -> Result<Run<'a>> {
        let points = sweep.points;
        let real = real_bytes(precision);
        let n_inst = sweep.instances() as u64;
        let s = &measure.strobe;
        let ns = sweep.model.n_states() as u64;
        if points {
            let limit = ctx.summary.max_storage_binding;
            let n_points = n_inst * s.samples as u64;
            check_points_size(n_points, ns * real, limit, &ctx.summary.name)?;
        }
        let forced = sweep.model.is_forced();
        let [cos, sin] = forcing_tables(ctx, precision, s.steps_per_period, forced, LIMIT_WORDS)?;
        let limits = &ctx.summary;
        let column_bytes = records.len() as u64 * real;
        let limit = limits.max_storage_binding;
        check_fits(ctx, LIMIT_WORDS, "a column buffer", column_bytes, limit)?;
        let hist_bytes = measure.bins as u64 * sweep.n_columns() as u64 * 4;
        check_fits(ctx, LIMIT_WORDS, "a histogram", hist_bytes, limit)?;
        let bufs = Buffers {
            consts: ctx.buffer("consts", R_LEN as u64 * real, STORAGE_RW)?,
            columns: ctx.buffer("columns", column_bytes, STORAGE_RW)?,
            hist: ctx.buffer("histogram", hist_bytes, STORAGE_RW)?,
        };
        ctx.queue
            .write_buffer(&bufs.columns, 0, &encode(precision, records));
        let strides = strides(precision, ns, measure, points);
        let slots = [
            Slot::Header,
            Slot::Whole(&bufs.consts),
            Slot::Whole(&bufs.columns),
            Slot::Instances(STATE),
            Slot::Instances(TRACK),
            Slot::Instances(EXTENT),
            Slot::Instances(PILOT),
            Slot::Instances(TAIL),
            Slot::Whole(&bufs.hist),
            Slot::Whole(&cos),
            Slot::Whole(&sin),
            Slot::Instances(POINTS),
        ];
        let batches = Batches::new(
            ctx,
            tuning,
            &pipes.layout,
            n_inst,
            &strides,
            &slots,
            std::mem::size_of::<Header>() as u64,
            LIMIT_WORDS,
        )?;
        let header = Header {
            columns: sweep.n_columns() as u32,
            ics: sweep.ics() as u32,
            instances: 0,
            first: 0,
            steps_per_period: s.steps_per_period,
            transient_periods: s.transient_periods,
            samples: s.samples,
            pilot: measure.pilot(),
            tail: measure.tail,
            bins: measure.bins,
            observable: sweep.observable as u32,
            step_begin: 0,
            step_end: 0,
            mode: MODE_RECORD,
            points: u32::from(points),
            pad: 0,
        };
        Ok(Run {
            ctx,
            precision,
            sweep,
            measure,
            pipes,
            bufs,
            batches,
            header,
            chunk: tuning.chunk(n_inst, 1 << 27, MAX_STEPS_PER_DISPATCH),
            shape: tuning.shape(ctx),
            real,
            points,
        })
    }

    /// Uploads the constants (y range, 1) and the initial per-instance records.
    pub(super) fn upload(&self, y_range: (f64, f64)) {
        let sw = self.sweep;
        let mut c = vec![0.0; R_LEN];
        c[R_ONE] = 1.0;
        let q = &self.ctx.queue;
        q.write_buffer(&self.bufs.consts, 0, &encode(self.precision, &c));
        self.write_range(y_range);
        let n = sw.instances();
        let bufs = &self.batches.buffers;
        q.write_buffer(&bufs[STATE].buffer, 0, &self.initial_states());
        q.write_buffer(
            &bufs[TRACK].buffer,
            0,
            bytemuck::cast_slice(&vec![Track::default(); n]),
        );
        let big = match self.precision {
            Precision::F32 => f32::MAX as f64,
            Precision::F64 => f64::MAX,
        };
        let ext: Vec<f64> = (0..n).flat_map(|_| [big, -big]).collect();
        q.write_buffer(&bufs[EXTENT].buffer, 0, &encode(self.precision, &ext));
    }

    /// The initial state of every instance as `real` bytes.
    pub(super) fn initial_states(&self) -> Vec<u8> {
        let (x0, ns, ics) = (self.sweep.x0, self.sweep.model.n_states(), self.sweep.ics());
        let states: Vec<f64> = (0..self.sweep.instances())
            .flat_map(|i| &x0[(i % ics) * ns..(i % ics + 1) * ns])
            .copied()
            .collect();
        encode(self.precision, &states)
    }

    pub(super) fn write_range(&self, (lo, hi): (f64, f64)) {
        let scale = self.measure.bins as f64 / (hi - lo);
        let bytes = encode(self.precision, &[lo, hi, scale]);
        const { assert!(R_Y_HI == R_Y_LO + 1 && R_Y_SCALE == R_Y_LO + 2) };
        self.ctx
            .queue
            .write_buffer(&self.bufs.consts, R_Y_LO as u64 * self.real, &bytes);
    }
}

/// Refuses `--points` when `points` stroboscopic states of `per_point` bytes each exceed
/// `limit`, adapter `adapter`'s storage-binding size, naming the allowed number.
fn check_points_size(points: u64, per_point: u64, limit: u64, adapter: &str) -> Result<()> {
    if points * per_point <= limit {
        return Ok(());
    }
    Err(Error::invalid(
        "--points",
        format!(
            "{points} stroboscopic states need {} bytes on the GPU, above adapter \
             '{adapter}''s storage-binding limit of {limit} bytes (at most {} points); reduce \
             plot.x.steps, the initial states or plot.samples, or use --backend cpu",
            points * per_point,
            limit / per_point,
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the arithmetic by hand: 1000 f64 states of 4 values are 32 000 bytes.
    #[test]
    fn points_beyond_the_binding_limit_are_refused_naming_the_flag_and_the_allowed_count() {
        assert!(check_points_size(1000, 32, 32_000, "a").is_ok());
        let e = check_points_size(1001, 32, 32_000, "a")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--points") && e.contains("at most 1000 points") && e.contains("32032"),
            "{e}"
        );
    }
}

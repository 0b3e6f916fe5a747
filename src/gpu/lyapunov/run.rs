//! Executing a GPU Lyapunov run: buffers and batches (`gpu::kernel`), uploads, chunked
//! dispatches and the readback into classified instances.

use super::{ring, ModelCells, ModelTangent};
use crate::analysis::lyapunov::{Class, Lyapunov, LyapunovResult, LyapunovSpec};
use crate::analysis::orbit::sample_period;
use crate::backend::Precision;
use crate::error::Result;
use crate::gpu::kernel::{
    check_fits, decode, encode, forcing_tables, real_bytes, Batches, Pipelines, Shape, Slot, Tuning,
};
use crate::gpu::layout::{
    column_len, rec_len, LyapHeader, TangentTrack, R_LEN, R_ONE, STATUS_DIVERGED, STATUS_RUNNING,
};
use crate::gpu::orbit::column_records;
use crate::gpu::Context;
use crate::model::{Model, Stop};
use crate::sweep::Progress;
use std::sync::Arc;

/// Per-instance buffers, in the order of `Batches::buffers`.
const REC: usize = 0;
const TRACK: usize = 1;
const RING: usize = 2;
const DEV: usize = 3;

/// What the errors for exceeded adapter limits say.
const LIMIT_WORDS: (&str, &str) = (
    "Lyapunov run",
    "use fewer cells or initial states, a smaller max_period, or --backend cpu",
);

/// Refuses `cells` records of `model` that the adapter cannot bind in one buffer, before
/// anything is allocated for them.
///
/// # Errors
/// [`crate::Error::Unsupported`] naming the bytes and the adapter's limit.
pub fn check_cells_fit(
    ctx: &Context,
    precision: Precision,
    model: &Model,
    cells: usize,
) -> Result<()> {
    let cell_bytes = (cells * column_len(model)) as u64 * real_bytes(precision);
    let limit = ctx.summary.max_storage_binding;
    check_fits(ctx, LIMIT_WORDS, "a parameter buffer", cell_bytes, limit)
}

/// The per-instance buffers of a run of `model` under `spec`: (label, bytes per instance),
/// in the order of `Batches::buffers`.
fn strides(precision: Precision, model: &Model, spec: &LyapunovSpec) -> [(&'static str, u64); 4] {
    let real = real_bytes(precision);
    let m = ring(spec).max(1) as u64;
    let ns = model.n_states() as u64;
    [
        ("record", rec_len(ns as usize) as u64 * real),
        ("track", std::mem::size_of::<TangentTrack>() as u64),
        ("ring", m * ns * real),
        ("dev", m * real),
    ]
}

/// GPU memory of one cell of `model` with `ics` initial states under `spec`: (the largest
/// share of one binding: the widest per-instance buffer of its instances, or its parameter
/// record; all its buffers together). A tile of n cells binds at most n times the first
/// and allocates n times the second.
pub fn cell_bytes(
    precision: Precision,
    model: &Model,
    spec: &LyapunovSpec,
    ics: u64,
) -> (u64, u64) {
    let per_instance = strides(precision, model, spec);
    let widest = per_instance.iter().map(|s| s.1).max().unwrap_or(0);
    let all: u64 = per_instance.iter().map(|s| s.1).sum();
    let column = column_len(model) as u64 * real_bytes(precision);
    ((widest * ics).max(column), all * ics + column)
}

/// One run: the batches, the shared buffers and the header.
pub(super) struct Run<'a> {
    ctx: &'a Context,
    precision: Precision,
    job: &'a ModelCells<'a>,
    pipes: Arc<Pipelines>,
    batches: Batches,
    header: LyapHeader,
    chunk: u32,
    shape: Shape,
}

impl<'a> Run<'a> {
    /// Allocates and uploads everything: constants, cell parameters, forcing table and the
    /// initial per-instance records.
    pub(super) fn new(
        ctx: &'a Context,
        precision: Precision,
        tuning: &Tuning,
        job: &'a ModelCells<'a>,
        pipes: Arc<Pipelines>,
        shape: Shape,
        max_steps: u32,
    ) -> Result<Run<'a>> {
        let real = real_bytes(precision);
        let s = &job.spec.strobe;
        let forced = job.model.is_forced();
        let [cos, sin] = forcing_tables(ctx, precision, s.steps_per_period, forced, LIMIT_WORDS)?;
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let mut c = vec![0.0; R_LEN];
        c[R_ONE] = 1.0;
        let consts = ctx.buffer("consts", R_LEN as u64 * real, usage)?;
        ctx.queue.write_buffer(&consts, 0, &encode(precision, &c));
        check_cells_fit(ctx, precision, job.model, job.n_cells())?;
        let cell_values = column_records(
            job.model,
            job.cells,
            s.steps_per_period,
            job.sample_interval,
        )?;
        let cell_bytes = cell_values.len() as u64 * real;
        let cells = ctx.buffer("cells", cell_bytes, usage)?;
        ctx.queue
            .write_buffer(&cells, 0, &encode(precision, &cell_values));
        let strides = strides(precision, job.model, job.spec);
        let slots = [
            Slot::Header,
            Slot::Whole(&consts),
            Slot::Whole(&cells),
            Slot::Instances(REC),
            Slot::Instances(TRACK),
            Slot::Instances(RING),
            Slot::Instances(DEV),
            Slot::Whole(&cos),
            Slot::Whole(&sin),
        ];
        let n_inst = job.n_cells() as u64 * job.ics() as u64;
        let batches = Batches::new(
            ctx,
            tuning,
            &pipes.layout,
            n_inst,
            &strides,
            &slots,
            std::mem::size_of::<LyapHeader>() as u64,
            LIMIT_WORDS,
        )?;
        let header = LyapHeader {
            ics: job.ics() as u32,
            steps_per_period: s.steps_per_period,
            transient_periods: s.transient_periods,
            samples: s.samples,
            ring: ring(job.spec),
            ..LyapHeader::default()
        };
        let run = Run {
            ctx,
            precision,
            job,
            pipes,
            batches,
            header,
            chunk: tuning.chunk(n_inst, 1 << 26, max_steps),
            shape,
        };
        run.upload_records();
        Ok(run)
    }

    /// Initial records: the state, the tangent along the first state, an empty sample
    /// range, no compensation and a norm product of 1; every track running.
    fn upload_records(&self) {
        let big = match self.precision {
            Precision::F32 => f32::MAX as f64,
            Precision::F64 => f64::MAX,
        };
        let (x0, ns, ics) = (self.job.x0, self.job.model.n_states(), self.job.ics());
        let n = self.batches.instances as usize;
        let len = rec_len(ns);
        let recs: Vec<f64> = (0..n)
            .flat_map(|i| {
                let mut r = vec![0.0; len];
                r[..ns].copy_from_slice(&x0[(i % ics) * ns..(i % ics + 1) * ns]);
                r[ns] = 1.0;
                r[2 * ns..3 * ns].fill(big);
                r[3 * ns..4 * ns].fill(-big);
                r[5 * ns] = 1.0;
                r
            })
            .collect();
        let bufs = &self.batches.buffers;
        let q = &self.ctx.queue;
        q.write_buffer(&bufs[REC].buffer, 0, &encode(self.precision, &recs));
        let tracks = vec![TangentTrack::default(); n];
        q.write_buffer(&bufs[TRACK].buffer, 0, bytemuck::cast_slice(&tracks));
    }

    /// Integrates every instance over transient and window, then classifies them.
    pub(super) fn execute(self, progress: &Progress) -> Result<Vec<ModelTangent>> {
        let s = &self.job.spec.strobe;
        let end = (s.transient_periods + s.samples) * s.steps_per_period;
        let bar = progress.bar(self.batches.instances * end as u64, "gpu");
        let header = self.header;
        self.batches.advance(
            self.ctx,
            &self.pipes.entries[0],
            self.shape,
            (0, end),
            self.chunk,
            progress,
            Some(&bar),
            |b, begin, end| LyapHeader {
                instances: b.count,
                first: b.first,
                step_begin: begin,
                step_end: end,
                ..header
            },
        )?;
        bar.finish_and_clear();
        self.collect()
    }

    /// Reads the records back: exponent from the norm product, period from the streamed
    /// differences (`period_of`), class, or the stop.
    fn collect(&self) -> Result<Vec<ModelTangent>> {
        let recs = decode(self.precision, &self.batches.read(self.ctx, REC)?);
        let tracks: Vec<TangentTrack> =
            bytemuck::pod_collect_to_vec(&self.batches.read(self.ctx, TRACK)?);
        let dev = decode(self.precision, &self.batches.read(self.ctx, DEV)?);
        let spec = self.job.spec;
        let s = &spec.strobe;
        let (model, ics) = (self.job.model, self.job.ics());
        let ns = model.n_states();
        let len = rec_len(ns);
        let m = ring(spec) as usize;
        let stride = m.max(1);
        // (period T, model time units per second) of every cell, in f64 as the CPU has them.
        let np = model.n_params();
        let cells: Vec<(f64, f64)> = (0..self.job.n_cells())
            .map(|c| {
                let v = &self.job.cells[c * np..(c + 1) * np];
                let ev = model.evaluator(v);
                let t = sample_period(&ev, self.job.sample_interval)?;
                Ok((t, ev.time_scale()))
            })
            .collect::<Result<_>>()?;
        let mut out = Vec::with_capacity(tracks.len());
        for b in &self.batches.list {
            let (first, count) = (b.first as usize, b.count as usize);
            for local in 0..count {
                let i = first + local;
                let (period, scale) = cells[i / ics];
                let t = tracks[i];
                if t.status != STATUS_RUNNING {
                    // Every event of a model reads as `Contact` (the maglev models' one
                    // event) until the analyses carry the model's own status codes.
                    let stop = match t.status {
                        STATUS_DIVERGED => Stop::Diverged,
                        _ => Stop::Contact,
                    };
                    let h = period / s.steps_per_period as f64;
                    out.push(ModelTangent {
                        lyapunov: Lyapunov::Stopped {
                            stop,
                            t: t.steps as f64 * h,
                        },
                        lo: vec![0.0; ns],
                        hi: vec![0.0; ns],
                    });
                    continue;
                }
                let r = &recs[i * len..(i + 1) * len];
                let (lo, hi) = (r[2 * ns..3 * ns].to_vec(), r[3 * ns..4 * ns].to_vec());
                let log_growth = r[5 * ns].ln() + t.exponent as f64 * std::f64::consts::LN_2;
                let lle = log_growth / (s.samples as f64 * period);
                let at = |q: usize| dev[first * stride + (q - 1) * count + local];
                let found = period_of(at, m, &lo, &hi, spec.period_tol);
                out.push(ModelTangent {
                    lyapunov: Lyapunov::Bounded(LyapunovResult {
                        lle,
                        lle_per_s: lle * scale,
                        period: found,
                        class: Class::of(found, lle, spec.dead_band),
                    }),
                    lo,
                    hi,
                });
            }
        }
        Ok(out)
    }
}

/// `detect_period` from streamed maxima: `dev(q)` = max over the window of
/// amax(X_j - X_{j-q}) for q = 1..=`ring`, and the attractor size max |X| from the sample
/// range [lo, hi]; the smallest q with `dev(q) < tol * size`.
fn period_of(
    dev: impl Fn(usize) -> f64,
    ring: usize,
    lo: &[f64],
    hi: &[f64],
    tol: f64,
) -> Option<usize> {
    let amax = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let size = amax(lo).max(amax(hi));
    let eps = tol * size.max(f64::MIN_POSITIVE);
    (1..=ring).find(|&q| dev(q) < eps)
}

//! Executing a GPU Lyapunov run: buffers and batches (`gpu::kernel`), uploads, chunked
//! dispatches and the readback into classified instances.

use super::{ring, LyapunovRun, TangentInstance};
use crate::analysis::lyapunov::{Class, Lyapunov, LyapunovResult};
use crate::engine::Precision;
use crate::error::Result;
use crate::gpu::kernel::{
    decode, encode, forcing_table, real_bytes, too_big, Batches, Pipelines, Slot, Tuning,
};
use crate::gpu::layout::{
    LyapHeader, TangentTrack, CELL_LEN, REC_LEN, R_LEN, R_MU0, R_ONE, R_TWO_PI, STATUS_CONTACT,
    STATUS_RUNNING,
};
use crate::gpu::Context;
use crate::model::{Derived, Maglev, State, Stop, MU0, NP};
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

/// Refuses `cells` parameter rows that the adapter cannot bind in one buffer, before
/// anything is allocated for them.
///
/// # Errors
/// [`crate::Error::Unsupported`] naming the bytes and the adapter's limit.
pub fn check_cells_fit(ctx: &Context, precision: Precision, cells: usize) -> Result<()> {
    let (run, remedy) = LIMIT_WORDS;
    let cell_bytes = (cells * CELL_LEN) as u64 * real_bytes(precision);
    let binding_limit = ctx.summary.max_storage_binding;
    if cell_bytes > binding_limit {
        let what = "a parameter buffer";
        return Err(too_big(ctx, run, what, cell_bytes, binding_limit, remedy));
    }
    Ok(())
}

/// One run: the batches, the shared buffers and the header.
pub(super) struct Run<'a> {
    ctx: &'a Context,
    precision: Precision,
    job: &'a LyapunovRun<'a>,
    pipes: Arc<Pipelines>,
    batches: Batches,
    header: LyapHeader,
    chunk: u32,
    lanes: u32,
}

impl<'a> Run<'a> {
    /// Allocates and uploads everything: constants, cell parameters, forcing table and the
    /// initial per-instance records.
    pub(super) fn new(
        ctx: &'a Context,
        precision: Precision,
        tuning: &Tuning,
        job: &'a LyapunovRun<'a>,
        pipes: Arc<Pipelines>,
        lanes: u32,
        max_steps: u32,
    ) -> Result<Run<'a>> {
        let real = real_bytes(precision);
        let s = &job.spec.strobe;
        let (run, remedy) = LIMIT_WORDS;
        let table = forcing_table(ctx, precision, s.steps_per_period, run, remedy)?;
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let mut c = vec![0.0; R_LEN];
        c[R_MU0] = MU0;
        c[R_TWO_PI] = 2.0 * std::f64::consts::PI;
        c[R_ONE] = 1.0;
        let consts = ctx.buffer("consts", R_LEN as u64 * real, usage)?;
        ctx.queue.write_buffer(&consts, 0, &encode(precision, &c));
        check_cells_fit(ctx, precision, job.cells.len())?;
        let cell_values: Vec<f64> = job
            .cells
            .iter()
            .flat_map(|p| {
                let mut v = [0.0; CELL_LEN];
                v[..NP].copy_from_slice(&p.values);
                if let Some(i0) = p.i0 {
                    v[NP] = i0;
                    v[NP + 1] = 1.0;
                }
                v
            })
            .collect();
        let cell_bytes = cell_values.len() as u64 * real;
        let cells = ctx.buffer("cells", cell_bytes, usage)?;
        ctx.queue
            .write_buffer(&cells, 0, &encode(precision, &cell_values));
        let m = ring(job.spec).max(1) as u64;
        let strides = [
            ("record", REC_LEN as u64 * 4 * real),
            ("track", std::mem::size_of::<TangentTrack>() as u64),
            ("ring", m * 4 * real),
            ("dev", m * real),
        ];
        let slots = [
            Slot::Header,
            Slot::Whole(&consts),
            Slot::Whole(&cells),
            Slot::Instances(REC),
            Slot::Instances(TRACK),
            Slot::Instances(RING),
            Slot::Instances(DEV),
            Slot::Whole(&table),
        ];
        let n_inst = job.cells.len() as u64 * job.x0.len() as u64;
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
            ics: job.x0.len() as u32,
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
            lanes,
        };
        run.upload_records();
        Ok(run)
    }

    /// Initial records: the state, the tangent along u, an empty sample range and a norm
    /// product of 1; every track running.
    fn upload_records(&self) {
        let big = match self.precision {
            Precision::F32 => f32::MAX as f64,
            Precision::F64 => f64::MAX,
        };
        let x0 = self.job.x0;
        let n = self.batches.instances as usize;
        let recs: Vec<f64> = (0..n)
            .flat_map(|i| {
                let s = x0[i % x0.len()];
                let mut r = [0.0; REC_LEN * 4];
                r[..4].copy_from_slice(s.as_slice());
                r[4] = 1.0;
                r[8..12].fill(big);
                r[12..16].fill(-big);
                r[16] = 1.0;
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
    pub(super) fn execute(self, progress: &Progress) -> Result<Vec<TangentInstance>> {
        let s = &self.job.spec.strobe;
        let end = (s.transient_periods + s.samples) * s.steps_per_period;
        let bar = progress.bar(self.batches.instances * end as u64, "gpu");
        let header = self.header;
        self.batches.advance(
            self.ctx,
            &self.pipes.entries[0],
            self.lanes,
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
    fn collect(&self) -> Result<Vec<TangentInstance>> {
        let recs = decode(self.precision, &self.batches.read(self.ctx, REC)?);
        let tracks: Vec<TangentTrack> =
            bytemuck::pod_collect_to_vec(&self.batches.read(self.ctx, TRACK)?);
        let dev = decode(self.precision, &self.batches.read(self.ctx, DEV)?);
        let spec = self.job.spec;
        let s = &spec.strobe;
        let ics = self.job.x0.len();
        let m = ring(spec) as usize;
        let stride = m.max(1);
        // (period T, w0) of every cell, from the f64 model as the CPU has it.
        let cells: Vec<(f64, f64)> = self
            .job
            .cells
            .iter()
            .map(|p| {
                (
                    Maglev::new(self.job.variant, p).c.period(),
                    Derived::new(p).w0,
                )
            })
            .collect();
        let mut out = Vec::with_capacity(tracks.len());
        for b in &self.batches.list {
            let (first, count) = (b.first as usize, b.count as usize);
            for local in 0..count {
                let i = first + local;
                let (period, w0) = cells[i / ics];
                let t = tracks[i];
                if t.status != STATUS_RUNNING {
                    let stop = match t.status {
                        STATUS_CONTACT => Stop::Contact,
                        _ => Stop::Diverged,
                    };
                    let h = period / s.steps_per_period as f64;
                    out.push(TangentInstance {
                        lyapunov: Lyapunov::Stopped {
                            stop,
                            t: t.steps as f64 * h,
                        },
                        lo: State::zeros(),
                        hi: State::zeros(),
                    });
                    continue;
                }
                let r = &recs[i * REC_LEN * 4..(i + 1) * REC_LEN * 4];
                let lo = State::from_column_slice(&r[8..12]);
                let hi = State::from_column_slice(&r[12..16]);
                let log_growth = r[16].ln() + t.exponent as f64 * std::f64::consts::LN_2;
                let lle = log_growth / (s.samples as f64 * period);
                let at = |q: usize| dev[first * stride + (q - 1) * count + local];
                let found = period_of(at, m, &lo, &hi, spec.period_tol);
                out.push(TangentInstance {
                    lyapunov: Lyapunov::Bounded(LyapunovResult {
                        lle,
                        lle_per_s: lle * w0,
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
    lo: &State,
    hi: &State,
    tol: f64,
) -> Option<usize> {
    let size = lo.amax().max(hi.amax());
    let eps = tol * size.max(f64::MIN_POSITIVE);
    (1..=ring).find(|&q| dev(q) < eps)
}

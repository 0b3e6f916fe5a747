//! GPU backend of orbit sweeps: uploads the instances, runs `shaders/orbit.wgsl` in bounded
//! dispatches and reads the histogram and the per-instance records back.
//!
//! The protocol is the CPU's (`sweep::cpu`): transient, `pilot` leading samples (when the
//! y range is automatic), the range from the extremes of the instances still running, their
//! pilot samples binned, then the remaining samples binned as they come; finally the samples
//! of instances that stopped later are taken back out (`subtract_stopped`).

use super::layout::{
    Header, Track, MODE_RECORD, MODE_SUBTRACT, R_I0, R_LEN, R_MU0, R_TWO_PI, R_X_HI, R_X_LO,
    R_Y_HI, R_Y_LO, R_Y_SCALE, STATUS_CONTACT, STATUS_DIVERGED, STATUS_RUNNING, STATUS_SKIP,
    TABLE_LEN,
};
use super::shader::orbit_source;
use super::Context;
use crate::analysis::orbit::{cos_table, step_cosines};
use crate::engine::Precision;
use crate::error::{Error, Result};
use crate::model::{Variant, MU0, NP};
use crate::sweep::{auto_range, OrbitMeasure, OrbitResult, Progress, Status, Sweep, X0};
use std::num::NonZeroU64;
use std::sync::Arc;

/// Most RK4 steps one invocation takes per dispatch. lavapipe silently ends every loop after
/// 65 535 iterations per invocation (GPU_NOTES.md); with the outer per-period loop and the
/// set-up loops an invocation stays near 30 100 iterations (count in `shaders/orbit.wgsl`),
/// and `bin_pilot` runs at most `PILOT_MAX`.
pub const MAX_STEPS_PER_DISPATCH: u32 = 24_000;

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
    fn lanes(&self, ctx: &Context) -> u32 {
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
fn encode(precision: Precision, values: &[f64]) -> Vec<u8> {
    match precision {
        Precision::F32 => values
            .iter()
            .flat_map(|&v| (v as f32).to_le_bytes())
            .collect(),
        Precision::F64 => values.iter().flat_map(|&v| v.to_le_bytes()).collect(),
    }
}

/// `real` values of the given precision from bytes.
fn decode(precision: Precision, bytes: &[u8]) -> Vec<f64> {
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

/// Per-instance buffers (one allocation each, bound per batch) and the shared ones.
struct Buffers {
    consts: wgpu::Buffer,
    per_instance: [(wgpu::Buffer, u64); 5],
    hist: wgpu::Buffer,
    table: wgpu::Buffer,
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
    Run::new(ctx, precision, tuning, sweep, measure, pipes)?.execute(progress)
}

/// One run: the plan (batches, strides), the buffers and their bind groups.
struct Run<'a> {
    ctx: &'a Context,
    precision: Precision,
    sweep: &'a Sweep,
    measure: &'a OrbitMeasure,
    pipes: Arc<OrbitPipelines>,
    bufs: Buffers,
    /// (first instance, count, header buffer, bind group) per batch.
    batches: Vec<(u32, u32, wgpu::Buffer, wgpu::BindGroup)>,
    header: Header,
    chunk: u32,
    lanes: u32,
    max_dim: u32,
    real: u64,
}

impl<'a> Run<'a> {
    fn new(
        ctx: &'a Context,
        precision: Precision,
        tuning: &Tuning,
        sweep: &'a Sweep,
        measure: &'a OrbitMeasure,
        pipes: Arc<OrbitPipelines>,
    ) -> Result<Run<'a>> {
        let real: u64 = match precision {
            Precision::F32 => 4,
            Precision::F64 => 8,
        };
        let n_inst = sweep.instances() as u64;
        let pilot = measure.pilot();
        let s = &measure.strobe;
        // Strides of state, track, extent, pilot and tail records.
        let strides = [
            4 * real,
            std::mem::size_of::<Track>() as u64,
            2 * real,
            pilot.max(1) as u64 * real,
            measure.tail.max(1) as u64 * real,
        ];
        let limits = &ctx.summary;
        let widest = strides.iter().copied().max().unwrap_or(16);
        let by_limit = (limits.max_storage_binding / widest) / WORKGROUP as u64 * WORKGROUP as u64;
        let wanted = tuning.batch.map_or(u64::MAX, |b| {
            (b.max(1) as u64).next_multiple_of(WORKGROUP as u64)
        });
        let batch = by_limit
            .min(wanted)
            .min(n_inst.next_multiple_of(WORKGROUP as u64));
        let too_big = |what: &str, bytes: u64, limit: u64| {
            Error::Unsupported(format!(
                "the sweep needs {what} of {bytes} bytes, above adapter '{}''s limit of {limit}; \
                 use fewer columns, initial states, bins or tail samples, or --backend cpu",
                limits.name
            ))
        };
        if batch == 0 {
            return Err(too_big(
                "a per-instance record",
                widest,
                limits.max_storage_binding,
            ));
        }
        for &st in &strides {
            if st * n_inst > limits.max_buffer {
                return Err(too_big("a buffer", st * n_inst, limits.max_buffer));
            }
        }
        let table_bytes = TABLE_LEN as u64 * 4 * real;
        let uniform_limit = ctx.device.limits().max_uniform_buffer_binding_size;
        if table_bytes > uniform_limit {
            return Err(too_big(
                "a uniform forcing table",
                table_bytes,
                uniform_limit,
            ));
        }
        let hist_bytes = measure.bins as u64 * sweep.x.steps as u64 * 4;
        if hist_bytes > limits.max_storage_binding {
            return Err(too_big(
                "a histogram",
                hist_bytes,
                limits.max_storage_binding,
            ));
        }
        let usage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST
            | wgpu::BufferUsages::COPY_SRC;
        let make = |label: &str, stride: u64| -> Result<(wgpu::Buffer, u64)> {
            Ok((ctx.buffer(label, stride * n_inst, usage)?, stride))
        };
        let per_instance = [
            make("state", strides[0])?,
            make("track", strides[1])?,
            make("extent", strides[2])?,
            make("pilot", strides[3])?,
            make("tail", strides[4])?,
        ];
        let bufs = Buffers {
            consts: ctx.buffer("consts", R_LEN as u64 * real, usage)?,
            per_instance,
            hist: ctx.buffer("histogram", hist_bytes, usage)?,
            table: ctx.buffer(
                "table",
                table_bytes,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            )?,
        };
        let header = Header {
            columns: sweep.x.steps,
            ics: sweep.ics() as u32,
            instances: 0,
            first: 0,
            param: sweep.x.param as u32,
            steps_per_period: s.steps_per_period,
            transient_periods: s.transient_periods,
            samples: s.samples,
            pilot,
            tail: measure.tail,
            bins: measure.bins,
            observable: measure.observable.code(),
            i0_given: u32::from(sweep.base.i0.is_some()),
            step_begin: 0,
            step_end: 0,
            mode: MODE_RECORD,
        };
        let chunk = tuning.steps_per_dispatch.unwrap_or_else(|| {
            ((1u64 << 27) / n_inst.max(1)).clamp(128, MAX_STEPS_PER_DISPATCH as u64) as u32
        });
        let mut run = Run {
            ctx,
            precision,
            sweep,
            measure,
            pipes,
            bufs,
            batches: Vec::new(),
            header,
            chunk,
            lanes: tuning.lanes(ctx),
            max_dim: tuning
                .workgroups_per_dim
                .unwrap_or(u32::MAX)
                .clamp(1, ctx.summary.max_workgroups_per_dim.max(1)),
            real,
        };
        let mut first = 0u64;
        while first < n_inst {
            let count = batch.min(n_inst - first);
            run.add_batch(first, count)?;
            first += count;
        }
        Ok(run)
    }

    fn add_batch(&mut self, first: u64, count: u64) -> Result<()> {
        let ctx = self.ctx;
        let header = ctx.buffer(
            "header",
            std::mem::size_of::<Header>() as u64,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )?;
        let b = &self.bufs;
        let mut entries = vec![
            wgpu::BindGroupEntry {
                binding: 0,
                resource: header.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: b.consts.as_entire_binding(),
            },
        ];
        for (k, (buf, stride)) in b.per_instance.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: 2 + k as u32,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: buf,
                    offset: first * stride,
                    size: NonZeroU64::new(count * stride),
                }),
            });
        }
        entries.push(wgpu::BindGroupEntry {
            binding: 7,
            resource: b.hist.as_entire_binding(),
        });
        entries.push(wgpu::BindGroupEntry {
            binding: 8,
            resource: b.table.as_entire_binding(),
        });
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("orbit batch"),
            layout: &self.pipes.layout,
            entries: &entries,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "cannot bind batch at instance {first}: {e}"
            )));
        }
        self.batches
            .push((first as u32, count as u32, header, group));
        Ok(())
    }

    /// Uploads the constants (parameters, axis, y range, forcing table) and the initial
    /// per-instance records.
    fn upload(&self, y_range: (f64, f64)) {
        let sw = self.sweep;
        let mut c = vec![0.0; R_LEN];
        c[..NP].copy_from_slice(&sw.base.values);
        c[R_I0] = sw.base.i0.unwrap_or(0.0);
        c[R_MU0] = MU0;
        c[R_TWO_PI] = 2.0 * std::f64::consts::PI;
        c[R_X_LO] = sw.x.lo;
        c[R_X_HI] = sw.x.hi;
        let q = &self.ctx.queue;
        q.write_buffer(&self.bufs.consts, 0, &encode(self.precision, &c));
        let table = cos_table(self.measure.strobe.steps_per_period);
        let entries: Vec<f64> = (0..table.len() / 2)
            .flat_map(|k| {
                let [a, b, c] = step_cosines(&table, k);
                [a, b, c, 0.0]
            })
            .collect();
        q.write_buffer(&self.bufs.table, 0, &encode(self.precision, &entries));
        self.write_range(y_range);
        let n = sw.instances();
        let [state, track, extent, _, _] = &self.bufs.per_instance;
        q.write_buffer(&state.0, 0, &self.initial_states());
        q.write_buffer(
            &track.0,
            0,
            bytemuck::cast_slice(&vec![Track::default(); n]),
        );
        let big = match self.precision {
            Precision::F32 => f32::MAX as f64,
            Precision::F64 => f64::MAX,
        };
        let ext: Vec<f64> = (0..n).flat_map(|_| [big, -big]).collect();
        q.write_buffer(&extent.0, 0, &encode(self.precision, &ext));
    }

    /// The initial state of every instance as `real` bytes.
    fn initial_states(&self) -> Vec<u8> {
        let ics = self.sweep.x0.states();
        let states: Vec<f64> = (0..self.sweep.instances())
            .flat_map(|i| ics[i % ics.len()].iter().copied().collect::<Vec<_>>())
            .collect();
        encode(self.precision, &states)
    }

    fn write_range(&self, (lo, hi): (f64, f64)) {
        let scale = self.measure.bins as f64 / (hi - lo);
        let bytes = encode(self.precision, &[lo, hi, scale]);
        const { assert!(R_Y_HI == R_Y_LO + 1 && R_Y_SCALE == R_Y_LO + 2) };
        self.ctx
            .queue
            .write_buffer(&self.bufs.consts, R_Y_LO as u64 * self.real, &bytes);
    }

    /// One dispatch of `pipeline` (`lanes` instances per invocation) with `header` over every
    /// batch for global steps [begin, end).
    fn dispatch(
        &self,
        pipeline: &wgpu::ComputePipeline,
        lanes: u32,
        header: Header,
        begin: u32,
        end: u32,
    ) -> Result<()> {
        let ctx = self.ctx;
        let max_dim = self.max_dim.max(1);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for (first, count, uniform, group) in &self.batches {
            let h = Header {
                instances: *count,
                first: *first,
                step_begin: begin,
                step_end: end,
                ..header
            };
            ctx.queue.write_buffer(uniform, 0, bytemuck::bytes_of(&h));
            let groups = count.div_ceil(lanes).div_ceil(WORKGROUP);
            let y = groups.div_ceil(max_dim);
            let x = groups.div_ceil(y);
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait()
    }

    fn read_per_instance(&self, k: usize) -> Result<Vec<u8>> {
        let (buf, stride) = &self.bufs.per_instance[k];
        self.ctx
            .read(buf, 0, stride * self.sweep.instances() as u64)
    }

    fn tracks(&self) -> Result<Vec<Track>> {
        Ok(bytemuck::pod_collect_to_vec(&self.read_per_instance(1)?))
    }

    fn execute(self, progress: &Progress) -> Result<OrbitResult> {
        let s = self.measure.strobe;
        let n = s.steps_per_period;
        let pilot = self.measure.pilot();
        let boundary = (s.transient_periods + pilot) * n;
        let end = (s.transient_periods + s.samples) * n;
        self.upload(self.measure.y_range.unwrap_or((-1.0, 1.0)));
        let n_inst = self.sweep.instances() as u64;
        let bar = progress.bar(n_inst * end as u64, "gpu");
        let mut range = self.measure.y_range.unwrap_or((-1.0, 1.0));
        let segments: &[(u32, u32)] = if pilot > 0 {
            &[(0, boundary), (boundary, end)]
        } else {
            &[(0, end)]
        };
        for (i, &(a, b)) in segments.iter().enumerate() {
            if i == 1 {
                range = self.pilot_range()?;
                self.write_range(range);
                self.dispatch(&self.pipes.bin_pilot, 1, self.header, 0, 0)?;
            }
            self.advance(self.header, a, b, progress, Some(&bar))?;
        }
        bar.finish_and_clear();
        let tracks = self.tracks()?;
        self.subtract_stopped(&tracks, progress)?;
        self.collect(range, tracks)
    }

    /// Dispatches `advance` with `header` over global steps [a, b) in chunks.
    fn advance(
        &self,
        header: Header,
        a: u32,
        b: u32,
        progress: &Progress,
        bar: Option<&indicatif::ProgressBar>,
    ) -> Result<()> {
        let n_inst = self.sweep.instances() as u64;
        let mut g = a;
        while g < b {
            progress.check()?;
            let stop = b.min(g.saturating_add(self.chunk));
            self.dispatch(&self.pipes.advance, self.lanes, header, g, stop)?;
            if let Some(bar) = bar {
                bar.inc(n_inst * (stop - g) as u64);
            }
            g = stop;
        }
        Ok(())
    }

    /// Samples of instances that stop are never drawn. Those that stopped before the pilot
    /// samples were binned never reached the histogram; the others are run again from their
    /// initial state (the same operations, so the same samples) in `MODE_SUBTRACT`, which
    /// takes each of their samples back out. Every other instance is skipped.
    fn subtract_stopped(&self, tracks: &[Track], progress: &Progress) -> Result<()> {
        let s = self.measure.strobe;
        let binned_from = s.transient_periods + self.measure.pilot();
        let again =
            |t: &Track| t.status != STATUS_RUNNING && t.taken > 0 && t.period >= binned_from;
        if !tracks.iter().any(again) {
            return Ok(());
        }
        let reset: Vec<Track> = tracks
            .iter()
            .map(|t| match again(t) {
                true => Track::default(),
                false => Track {
                    status: STATUS_SKIP,
                    ..*t
                },
            })
            .collect();
        let q = &self.ctx.queue;
        q.write_buffer(
            &self.bufs.per_instance[1].0,
            0,
            bytemuck::cast_slice(&reset),
        );
        q.write_buffer(&self.bufs.per_instance[0].0, 0, &self.initial_states());
        let header = Header {
            mode: MODE_SUBTRACT,
            ..self.header
        };
        self.advance(
            header,
            0,
            (s.transient_periods + s.samples) * s.steps_per_period,
            progress,
            None,
        )
    }

    /// The automatic range from the pilot samples (the only samples taken so far) of the
    /// instances still running.
    fn pilot_range(&self) -> Result<(f64, f64)> {
        let tracks = self.tracks()?;
        let ext = decode(self.precision, &self.read_per_instance(2)?);
        Ok(auto_range(
            tracks
                .iter()
                .enumerate()
                .filter(|(_, t)| t.taken > 0 && t.status == STATUS_RUNNING)
                .map(|(i, _)| (ext[2 * i], ext[2 * i + 1])),
        ))
    }

    /// The result, from `tracks` as they were before `subtract_stopped`.
    fn collect(&self, y_range: (f64, f64), tracks: Vec<Track>) -> Result<OrbitResult> {
        let ext = decode(self.precision, &self.read_per_instance(2)?);
        let tails = decode(self.precision, &self.read_per_instance(4)?);
        let hist_len = self.measure.bins as u64 * self.sweep.x.steps as u64;
        let hist: Vec<u32> =
            bytemuck::pod_collect_to_vec(&self.ctx.read(&self.bufs.hist, 0, hist_len * 4)?);
        let s = self.measure.strobe;
        let n = s.steps_per_period as u64;
        let stride = self.measure.tail.max(1) as usize;
        let tail_from = s.samples - self.measure.tail;
        let status: Vec<Status> = tracks
            .iter()
            .map(|t| match t.status {
                STATUS_DIVERGED => Status::Diverged { period: t.period },
                STATUS_CONTACT => Status::Contact { period: t.period },
                _ => Status::Ok,
            })
            .collect();
        let full = n * (s.transient_periods + s.samples) as u64;
        Ok(OrbitResult {
            columns: self.sweep.x.steps,
            ics: self.sweep.ics(),
            bins: self.measure.bins,
            histogram: hist,
            by_direction: None,
            y_range,
            steps: tracks
                .iter()
                .zip(&status)
                .map(|(t, st)| {
                    if *st == Status::Ok {
                        full
                    } else {
                        (t.period as u64 + 1) * n
                    }
                })
                .sum(),
            status,
            samples_taken: tracks.iter().map(|t| t.taken).collect(),
            out_of_range: tracks
                .iter()
                .map(|t| match t.status {
                    STATUS_RUNNING => t.out_of_range,
                    _ => 0,
                })
                .collect(),
            extent: tracks
                .iter()
                .enumerate()
                .map(|(i, t)| (t.taken > 0).then(|| (ext[2 * i], ext[2 * i + 1])))
                .collect(),
            tail: tracks
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let valid = t.taken.saturating_sub(tail_from) as usize;
                    tails[i * stride..i * stride + valid].to_vec()
                })
                .collect(),
        })
    }
}

//! The plan of a GPU orbit run: batches within the binding limits, buffers, bind groups
//! and the uploads of constants, forcing table and initial states.

use super::{encode, OrbitPipelines, Tuning, MAX_STEPS_PER_DISPATCH, WORKGROUP};
use crate::analysis::orbit::{cos_table, step_cosines};
use crate::engine::Precision;
use crate::error::{Error, Result};
use crate::gpu::layout::{
    Header, Track, MODE_RECORD, R_I0, R_LEN, R_MU0, R_TWO_PI, R_X_HI, R_X_LO, R_Y_HI, R_Y_LO,
    R_Y_SCALE, TABLE_LEN,
};
use crate::gpu::Context;
use crate::model::{MU0, NP};
use crate::sweep::{OrbitMeasure, Sweep};
use std::num::NonZeroU64;
use std::sync::Arc;

/// Per-instance buffers (one allocation each, bound per batch) and the shared ones.
pub(super) struct Buffers {
    pub(super) consts: wgpu::Buffer,
    pub(super) per_instance: [(wgpu::Buffer, u64); 5],
    pub(super) hist: wgpu::Buffer,
    pub(super) table: wgpu::Buffer,
}

/// One run: the plan (batches, strides), the buffers and their bind groups.
pub(super) struct Run<'a> {
    pub(super) ctx: &'a Context,
    pub(super) precision: Precision,
    pub(super) sweep: &'a Sweep,
    pub(super) measure: &'a OrbitMeasure,
    pub(super) pipes: Arc<OrbitPipelines>,
    pub(super) bufs: Buffers,
    /// (first instance, count, header buffer, bind group) per batch.
    pub(super) batches: Vec<(u32, u32, wgpu::Buffer, wgpu::BindGroup)>,
    pub(super) header: Header,
    pub(super) chunk: u32,
    pub(super) lanes: u32,
    pub(super) max_dim: u32,
    pub(super) real: u64,
}

impl<'a> Run<'a> {
    pub(super) fn new(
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
    pub(super) fn upload(&self, y_range: (f64, f64)) {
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
    pub(super) fn initial_states(&self) -> Vec<u8> {
        let ics = self.sweep.x0.states();
        let states: Vec<f64> = (0..self.sweep.instances())
            .flat_map(|i| ics[i % ics.len()].iter().copied().collect::<Vec<_>>())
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

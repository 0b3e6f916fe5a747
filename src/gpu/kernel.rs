//! Host machinery shared by the GPU kernels (orbit, Lyapunov): tuning knobs, cached
//! pipelines, batches within the binding limits with their bind groups, chunked dispatches
//! folded into two dimensions with progress and cancellation, the forcing table and the
//! encoding of `real` values.

use super::Context;
use crate::analysis::orbit::{step_trig, trig_table};
use crate::backend::Precision;
use crate::error::{Error, Result};
use crate::gpu::layout::TABLE_LEN;
use crate::sweep::Progress;
use std::num::NonZeroU64;
use std::sync::Arc;

/// Instances per invocation the kernels support.
pub const LANES: [u32; 3] = [1, 2, 4];

/// Invocations per workgroup the kernels support (`@workgroup_size`; the default is 64 on
/// every adapter type).
pub const WORKGROUPS: [u32; 4] = [32, 64, 128, 256];

/// Batches are multiples of this many instances, so that their offsets into the
/// per-instance buffers meet the binding alignment whatever the workgroup size.
const BATCH_QUANTUM: u64 = 64;

/// What a compiled kernel is built for: instances per invocation and invocations per
/// workgroup (both fixed in the shader source).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shape {
    /// Instances per invocation, one of [`LANES`].
    pub lanes: u32,
    /// Invocations per workgroup, one of [`WORKGROUPS`].
    pub workgroup: u32,
}

impl Shape {
    /// Every supported shape.
    pub fn all() -> impl Iterator<Item = Shape> {
        LANES.into_iter().flat_map(|lanes| {
            WORKGROUPS
                .into_iter()
                .map(move |workgroup| Shape { lanes, workgroup })
        })
    }
}

impl std::fmt::Display for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "lanes {} workgroup {}", self.lanes, self.workgroup)
    }
}

/// Knobs of a GPU run that do not change its results (tests prove it).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tuning {
    /// Instances per batch (rounded up to a multiple of 64; default: as many as the
    /// storage-binding limit allows).
    pub batch: Option<u32>,
    /// RK4 steps per dispatch (default: about 2^27 instance-steps per dispatch for the orbit
    /// kernel, 2^26 for the Lyapunov kernel, so a dispatch lasts well under a second on
    /// lavapipe; each kernel states its maximum).
    pub steps_per_dispatch: Option<u32>,
    /// Instances per invocation, 1, 2 or 4 (default: 4 on CPU adapters, 1 on GPUs).
    pub lanes: Option<u32>,
    /// Invocations per workgroup, 32, 64, 128 or 256 within the adapter's limit (default 64).
    pub workgroup: Option<u32>,
    /// Workgroups per dispatch dimension before folding into the second (default and
    /// maximum: the adapter's limit, 65 535 on lavapipe).
    pub workgroups_per_dim: Option<u32>,
}

/// The environment variable that sets the GPU [`Tuning`] of every run, e.g.
/// `lanes=4,workgroup=128,steps_per_dispatch=1000` (what `bench --tune` found fastest).
pub const TUNING_ENV: &str = "MAGLEV_TUNING";

impl Tuning {
    /// The tuning `$MAGLEV_TUNING` sets (the default where it is unset or empty): comma-
    /// separated `key=value` pairs with keys `lanes`, `workgroup`, `steps_per_dispatch`,
    /// `batch` and `workgroups_per_dim` (values are checked against the adapter when a
    /// kernel runs).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] naming the variable for an unknown key or a value that is not
    /// a positive integer.
    pub fn from_env() -> Result<Tuning> {
        match std::env::var(TUNING_ENV) {
            Ok(s) if !s.trim().is_empty() => Tuning::parse(&s),
            _ => Ok(Tuning::default()),
        }
    }

    /// Parses the `key=value,...` form of [`Tuning::from_env`].
    ///
    /// # Errors
    /// As [`Tuning::from_env`].
    pub fn parse(text: &str) -> Result<Tuning> {
        let keys = "lanes, workgroup, steps_per_dispatch, batch, workgroups_per_dim";
        let mut t = Tuning::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let bad = |allowed: String| Error::OutOfRange {
                field: format!("${TUNING_ENV} ({item})"),
                value: text.to_string(),
                allowed,
            };
            let (key, value) = item
                .split_once('=')
                .ok_or_else(|| bad(format!("key=value pairs with keys {keys}")))?;
            let v: u32 = value
                .trim()
                .parse()
                .ok()
                .filter(|&v| v > 0)
                .ok_or_else(|| bad(format!("a positive integer for {}", key.trim())))?;
            let slot = match key.trim() {
                "lanes" => &mut t.lanes,
                "workgroup" => &mut t.workgroup,
                "steps_per_dispatch" => &mut t.steps_per_dispatch,
                "batch" => &mut t.batch,
                "workgroups_per_dim" => &mut t.workgroups_per_dim,
                _ => return Err(bad(format!("keys {keys}"))),
            };
            *slot = Some(v);
        }
        Ok(t)
    }

    /// The `key=value,...` form of the knobs that are set ([`Tuning::parse`] reads it back).
    pub fn spec(&self) -> String {
        [
            ("lanes", self.lanes),
            ("workgroup", self.workgroup),
            ("steps_per_dispatch", self.steps_per_dispatch),
            ("batch", self.batch),
            ("workgroups_per_dim", self.workgroups_per_dim),
        ]
        .iter()
        .filter_map(|(k, v)| v.map(|v| format!("{k}={v}")))
        .collect::<Vec<_>>()
        .join(",")
    }

    /// Instances per invocation on `ctx`.
    pub(crate) fn lanes(&self, ctx: &Context) -> u32 {
        self.lanes.unwrap_or(if ctx.summary.device_type == "Cpu" {
            4
        } else {
            1
        })
    }

    /// Invocations per workgroup on `ctx`.
    pub(crate) fn workgroup(&self) -> u32 {
        self.workgroup.unwrap_or(64)
    }

    /// The kernel shape on `ctx`.
    pub(crate) fn shape(&self, ctx: &Context) -> Shape {
        Shape {
            lanes: self.lanes(ctx),
            workgroup: self.workgroup(),
        }
    }

    /// Checks `steps_per_dispatch` against `max`, the lane count and the workgroup size
    /// (against [`WORKGROUPS`] and the adapter's limit); returns the shape.
    pub(crate) fn check(&self, ctx: &Context, max_steps: u32) -> Result<Shape> {
        if let Some(s) = self.steps_per_dispatch {
            crate::model::check_range(
                "tuning.steps_per_dispatch",
                s as f64,
                1.0,
                max_steps as f64,
            )?;
        }
        let shape = self.shape(ctx);
        if !LANES.contains(&shape.lanes) {
            return Err(Error::OutOfRange {
                field: "tuning.lanes".into(),
                value: shape.lanes.to_string(),
                allowed: "1, 2 or 4".into(),
            });
        }
        let max = ctx.summary.max_invocations;
        if !WORKGROUPS.contains(&shape.workgroup) || shape.workgroup > max {
            return Err(Error::OutOfRange {
                field: "tuning.workgroup".into(),
                value: shape.workgroup.to_string(),
                allowed: format!("32, 64, 128 or 256, at most {max} on this adapter"),
            });
        }
        Ok(shape)
    }

    /// Steps per dispatch: the tuning's, else about `budget` instance-steps per dispatch,
    /// between 128 and `max_steps`.
    pub(crate) fn chunk(&self, instances: u64, budget: u64, max_steps: u32) -> u32 {
        self.steps_per_dispatch.unwrap_or_else(|| {
            (budget / instances.max(1)).clamp(128.min(max_steps as u64), max_steps as u64) as u32
        })
    }
}

/// Bytes of one `real` of `precision`.
pub(crate) fn real_bytes(precision: Precision) -> u64 {
    match precision {
        Precision::F32 => 4,
        Precision::F64 => 8,
    }
}

/// Bytes of `values` as `real` of the given precision.
pub(crate) fn encode(precision: Precision, values: &[f64]) -> Vec<u8> {
    match precision {
        Precision::F32 => values
            .iter()
            .flat_map(|&v| (v as f32).to_le_bytes())
            .collect(),
        Precision::F64 => values.iter().flat_map(|&v| v.to_le_bytes()).collect(),
    }
}

/// `real` values of the given precision from bytes.
pub(crate) fn decode(precision: Precision, bytes: &[u8]) -> Vec<f64> {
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

/// The compiled entry points of one kernel configuration and their bind-group layout.
pub(crate) struct Pipelines {
    pub(crate) layout: wgpu::BindGroupLayout,
    /// One pipeline per entry point, in the order they were asked for.
    pub(crate) entries: Vec<wgpu::ComputePipeline>,
}

/// The pipelines cached under `key`, else compiled from `source()` (assembled from the files
/// `file` names) with binding k of group 0 of type `bindings[k]`, one per entry point.
pub(crate) fn pipelines(
    ctx: &Context,
    key: &str,
    file: &str,
    source: impl FnOnce() -> String,
    bindings: &[wgpu::BufferBindingType],
    entry_points: &[&str],
) -> Result<Arc<Pipelines>> {
    let mut cache = ctx.pipelines.lock().unwrap_or_else(|p| p.into_inner());
    if let Some((_, p)) = cache.iter().find(|(k, _)| k == key) {
        return Ok(p.clone());
    }
    let module = ctx.shader_module(file, &source())?;
    let entries: Vec<wgpu::BindGroupLayoutEntry> = bindings
        .iter()
        .enumerate()
        .map(|(binding, &ty)| wgpu::BindGroupLayoutEntry {
            binding: binding as u32,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    let layout = ctx
        .device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(key),
            entries: &entries,
        });
    let pipeline_layout = ctx
        .device
        .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(key),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
    let entries = entry_points
        .iter()
        .map(|e| ctx.compute_pipeline(file, &module, &pipeline_layout, e))
        .collect::<Result<Vec<_>>>()?;
    let p = Arc::new(Pipelines { layout, entries });
    cache.push((key.to_string(), p.clone()));
    Ok(p)
}

/// Usage of the storage buffers the host writes and reads back.
pub(crate) const STORAGE_RW: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC);

/// The error for a record or buffer of `bytes` above the adapter's `limit`; `what` says
/// which, `run` names the run and `remedy` says how to shrink it.
fn too_big(
    ctx: &Context,
    (run, remedy): (&str, &str),
    what: &str,
    bytes: u64,
    limit: u64,
) -> Error {
    Error::Unsupported(format!(
        "the {run} needs {what} of {bytes} bytes, above adapter '{}''s limit of {limit}; \
         {remedy}",
        ctx.summary.name
    ))
}

/// Refuses `what` of `bytes` above the adapter's `limit`, worded by `words` (run, remedy).
///
/// # Errors
/// [`Error::Unsupported`] naming the bytes, the adapter and its limit.
pub(crate) fn check_fits(
    ctx: &Context,
    words: (&str, &str),
    what: &str,
    bytes: u64,
    limit: u64,
) -> Result<()> {
    match bytes > limit {
        true => Err(too_big(ctx, words, what, bytes, limit)),
        false => Ok(()),
    }
}

/// The uniform forcing tables for `steps_per_period` (at most `TABLE_LEN`) steps, cosine
/// and sine: entry k of each holds the cosine (sine) column of the CPU's [`trig_table`] at
/// the start, middle and end of step k of a period ([`step_trig`]), uploaded; for an
/// unforced model (`forced` false) cos 1 and sin 0 throughout, as the CPU's evaluator has
/// them. Two tables, so that a model that reads no sine loads nothing for it.
pub(crate) fn forcing_tables(
    ctx: &Context,
    precision: Precision,
    steps_per_period: u32,
    forced: bool,
    words: (&str, &str),
) -> Result<[wgpu::Buffer; 2]> {
    let bytes = TABLE_LEN as u64 * 4 * real_bytes(precision);
    let uniform_limit = ctx.device.limits().max_uniform_buffer_binding_size;
    check_fits(ctx, words, "a uniform forcing table", bytes, uniform_limit)?;
    let table = trig_table(steps_per_period, forced);
    // `part` 0: the cosines, 1: the sines.
    let upload = |label: &str, part: usize| -> Result<wgpu::Buffer> {
        let buffer = ctx.buffer(
            label,
            bytes,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )?;
        let entries: Vec<f64> = (0..table.len() / 2)
            .flat_map(|k| {
                let [a, b, c] = step_trig(&table, k);
                [a[part], b[part], c[part], 0.0]
            })
            .collect();
        ctx.queue
            .write_buffer(&buffer, 0, &encode(precision, &entries));
        Ok(buffer)
    };
    Ok([upload("cos table", 0)?, upload("sin table", 1)?])
}

/// What one binding of a kernel's bind group holds, in binding order.
pub(crate) enum Slot<'a> {
    /// The batch's own header (a uniform record).
    Header,
    /// A buffer bound whole, shared by every batch.
    Whole(&'a wgpu::Buffer),
    /// Per-instance buffer k (of [`Batches::buffers`]), bound at the batch's records.
    Instances(usize),
}

/// A buffer with `stride` bytes per instance, one allocation for the whole run.
pub(crate) struct PerInstance {
    pub(crate) buffer: wgpu::Buffer,
    pub(crate) stride: u64,
}

/// Consecutive instances dispatched together: their bind group and header buffer.
pub(crate) struct Batch {
    /// Global index of the first instance.
    pub(crate) first: u32,
    /// Instances in the batch.
    pub(crate) count: u32,
    header: wgpu::Buffer,
    group: wgpu::BindGroup,
}

/// The per-instance buffers of a run and its batches.
pub(crate) struct Batches {
    pub(crate) list: Vec<Batch>,
    pub(crate) buffers: Vec<PerInstance>,
    pub(crate) instances: u64,
    max_dim: u32,
}

impl Batches {
    /// Allocates one buffer per `strides` entry (label, bytes per instance) for `instances`,
    /// splits them into batches as large as the storage-binding limit allows for the widest
    /// record (or `tuning.batch`, a multiple of 64) and binds each batch by `slots` with a
    /// header buffer of `header_bytes`. `run` and `remedy` word the errors for exceeded
    /// limits.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        ctx: &Context,
        tuning: &Tuning,
        layout: &wgpu::BindGroupLayout,
        instances: u64,
        strides: &[(&str, u64)],
        slots: &[Slot],
        header_bytes: u64,
        words: (&str, &str),
    ) -> Result<Batches> {
        let limits = &ctx.summary;
        let wg = BATCH_QUANTUM;
        let widest = strides.iter().map(|s| s.1).max().unwrap_or(16);
        // One batch when the whole run fits a binding, else multiples of a workgroup (their
        // offsets then meet the binding alignment).
        let by_limit = if instances * widest <= limits.max_storage_binding {
            instances.next_multiple_of(wg)
        } else {
            (limits.max_storage_binding / widest) / wg * wg
        };
        let wanted = tuning
            .batch
            .map_or(u64::MAX, |b| (b.max(1) as u64).next_multiple_of(wg));
        let batch = by_limit.min(wanted).min(instances.next_multiple_of(wg));
        if batch == 0 {
            let what = "a per-instance record";
            return Err(too_big(
                ctx,
                words,
                what,
                widest,
                limits.max_storage_binding,
            ));
        }
        for &(_, st) in strides {
            check_fits(ctx, words, "a buffer", st * instances, limits.max_buffer)?;
        }
        let buffers = strides
            .iter()
            .map(|&(label, stride)| {
                Ok(PerInstance {
                    buffer: ctx.buffer(label, stride * instances, STORAGE_RW)?,
                    stride,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut batches = Batches {
            list: Vec::new(),
            buffers,
            instances,
            max_dim: tuning
                .workgroups_per_dim
                .unwrap_or(u32::MAX)
                .clamp(1, limits.max_workgroups_per_dim.max(1)),
        };
        let mut first = 0u64;
        while first < instances {
            let count = batch.min(instances - first);
            let b = batches.bind(ctx, layout, slots, header_bytes, first, count)?;
            batches.list.push(b);
            first += count;
        }
        Ok(batches)
    }

    fn bind(
        &self,
        ctx: &Context,
        layout: &wgpu::BindGroupLayout,
        slots: &[Slot],
        header_bytes: u64,
        first: u64,
        count: u64,
    ) -> Result<Batch> {
        let header = ctx.buffer(
            "header",
            header_bytes,
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )?;
        let entries: Vec<wgpu::BindGroupEntry> = slots
            .iter()
            .enumerate()
            .map(|(k, slot)| wgpu::BindGroupEntry {
                binding: k as u32,
                resource: match slot {
                    Slot::Header => header.as_entire_binding(),
                    Slot::Whole(b) => b.as_entire_binding(),
                    Slot::Instances(i) => {
                        let PerInstance { buffer, stride } = &self.buffers[*i];
                        wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                            buffer,
                            offset: first * stride,
                            size: NonZeroU64::new(count * stride),
                        })
                    }
                },
            })
            .collect();
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("batch"),
            layout,
            entries: &entries,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "cannot bind batch at instance {first}: {e}"
            )));
        }
        Ok(Batch {
            first: first as u32,
            count: count as u32,
            header,
            group,
        })
    }

    /// Every record of per-instance buffer `k`.
    pub(crate) fn read(&self, ctx: &Context, k: usize) -> Result<Vec<u8>> {
        let b = &self.buffers[k];
        ctx.read(&b.buffer, 0, b.stride * self.instances)
    }

    /// One dispatch of `pipeline`, a kernel of `shape`, over every batch, each
    /// with the header `header(batch)`; workgroups beyond the per-dimension limit fold into
    /// the second dimension.
    pub(crate) fn dispatch<H: bytemuck::Pod>(
        &self,
        ctx: &Context,
        pipeline: &wgpu::ComputePipeline,
        shape: Shape,
        header: impl Fn(&Batch) -> H,
    ) -> Result<()> {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for b in &self.list {
            ctx.queue
                .write_buffer(&b.header, 0, bytemuck::bytes_of(&header(b)));
            let groups = b.count.div_ceil(shape.lanes).div_ceil(shape.workgroup);
            let y = groups.div_ceil(self.max_dim);
            let x = groups.div_ceil(y);
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &b.group, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        ctx.queue.submit([enc.finish()]);
        ctx.wait()
    }

    /// Dispatches `pipeline` over global steps [a, b) in chunks of `chunk` steps, each batch
    /// with the header `header(batch, begin, end)`; checks `progress` for cancellation before
    /// every chunk and advances `bar` by the instance-steps done.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn advance<H: bytemuck::Pod>(
        &self,
        ctx: &Context,
        pipeline: &wgpu::ComputePipeline,
        shape: Shape,
        (a, b): (u32, u32),
        chunk: u32,
        progress: &Progress,
        bar: Option<&indicatif::ProgressBar>,
        header: impl Fn(&Batch, u32, u32) -> H,
    ) -> Result<()> {
        let mut g = a;
        while g < b {
            progress.check()?;
            let stop = b.min(g.saturating_add(chunk.max(1)));
            self.dispatch(ctx, pipeline, shape, |batch| header(batch, g, stop))?;
            if let Some(bar) = bar {
                bar.inc(self.instances * (stop - g) as u64);
            }
            g = stop;
        }
        Ok(())
    }
}

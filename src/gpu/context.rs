//! The one place that opens the wgpu instance, adapter, device and queue.

use crate::error::{Error, Result};
use std::fmt;
use std::sync::{Arc, Mutex};

/// Environment variable naming the adapter to use (a case-insensitive substring of its name);
/// the `--adapter` flag takes precedence.
pub const ADAPTER_ENV: &str = "MAGLEV_ADAPTER";

/// Test support: a number of bytes in this variable lowers the device's storage-binding
/// limit to it (the device enforces it), so that tests can run maps larger than one
/// binding on any adapter.
pub const TEST_STORAGE_BINDING_ENV: &str = "MAGLEV_BIF_TEST_MAX_STORAGE_BINDING";

/// The lowered storage-binding limit of [`TEST_STORAGE_BINDING_ENV`], if set to a number.
fn test_storage_binding() -> Option<u64> {
    std::env::var(TEST_STORAGE_BINDING_ENV)
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// What an adapter is and what it can do, for `maglev-bif devices` and provenance.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// Graphics API backend (Vulkan, Metal, ...).
    pub backend: String,
    /// Discrete GPU, integrated GPU, CPU (software), ...
    pub device_type: String,
    /// Driver name and version.
    pub driver: String,
    /// Whether the adapter offers `SHADER_F64` (needed for `--precision f64`).
    pub f64: bool,
    /// Whether the adapter offers timestamp queries.
    pub timestamps: bool,
    /// Largest storage-buffer binding, bytes.
    pub max_storage_binding: u64,
    /// Largest buffer, bytes.
    pub max_buffer: u64,
    /// Storage buffers per shader stage.
    pub max_storage_buffers: u32,
    /// Workgroups per dispatch dimension.
    pub max_workgroups_per_dim: u32,
    /// Invocations per workgroup.
    pub max_invocations: u32,
}

impl AdapterSummary {
    fn of(adapter: &wgpu::Adapter) -> AdapterSummary {
        let info = adapter.get_info();
        let features = adapter.features();
        let limits = adapter.limits();
        AdapterSummary {
            name: info.name,
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: format!("{} {}", info.driver, info.driver_info)
                .trim()
                .to_string(),
            f64: features.contains(wgpu::Features::SHADER_F64),
            timestamps: features.contains(wgpu::Features::TIMESTAMP_QUERY),
            max_storage_binding: limits.max_storage_buffer_binding_size,
            max_buffer: limits.max_buffer_size,
            max_storage_buffers: limits.max_storage_buffers_per_shader_stage,
            max_workgroups_per_dim: limits.max_compute_workgroups_per_dimension,
            max_invocations: limits.max_compute_invocations_per_workgroup,
        }
    }
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let yes = |b: bool| if b { "yes" } else { "no" };
        writeln!(f, "{}", self.name)?;
        writeln!(
            f,
            "  backend {}, type {}, driver {}",
            self.backend, self.device_type, self.driver
        )?;
        writeln!(
            f,
            "  f64 (SHADER_F64): {}, timestamps: {}",
            yes(self.f64),
            yes(self.timestamps)
        )?;
        write!(
            f,
            "  limits: storage binding {} MiB, buffer {} MiB, {} storage buffers/stage, \
             {} workgroups/dim, {} invocations/workgroup",
            self.max_storage_binding >> 20,
            self.max_buffer >> 20,
            self.max_storage_buffers,
            self.max_workgroups_per_dim,
            self.max_invocations
        )
    }
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Every adapter wgpu can see (Vulkan, Metal, DX12, GL), in enumeration order.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let adapters = pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()));
    adapters.iter().map(AdapterSummary::of).collect()
}

/// How much the default choice (no adapter named) prefers an adapter, higher first: hardware
/// GPUs before software ones, native APIs (Vulkan, Metal, DX12) before GL. `None` for a
/// software adapter on GL (llvmpipe through EGL: no f64, not tested here), which only
/// `--adapter NAME` picks; so a machine without a Vulkan driver has no default adapter rather
/// than that one.
fn preference(info: &wgpu::AdapterInfo) -> Option<(u8, u8)> {
    use wgpu::DeviceType as T;
    let native = info.backend != wgpu::Backend::Gl;
    let kind = match info.device_type {
        T::DiscreteGpu => 4,
        T::IntegratedGpu => 3,
        T::VirtualGpu => 2,
        T::Other => 1,
        T::Cpu if native => 0,
        T::Cpu => return None,
    };
    Some((kind, u8::from(native)))
}

/// Compiled pipelines by configuration key.
pub(crate) type PipelineCache = Vec<(String, Arc<super::kernel::Pipelines>)>;

/// An opened GPU: instance, adapter, device and queue, created once per process and shared
/// (cheap to clone). Every wgpu call of the crate goes through `src/gpu/`.
#[derive(Clone)]
pub struct Context {
    /// The adapter that was opened.
    pub summary: AdapterSummary,
    pub(crate) device: wgpu::Device,
    pub(crate) queue: wgpu::Queue,
    /// First uncaptured device error (device lost, validation outside a scope).
    lost: Arc<Mutex<Option<String>>>,
    /// Compiled pipelines, keyed by shader configuration.
    pub(crate) pipelines: Arc<Mutex<PipelineCache>>,
}

impl fmt::Debug for Context {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Context")
            .field("adapter", &self.summary.name)
            .finish()
    }
}

impl Context {
    /// Opens the adapter whose name contains `filter` (case-insensitive), else the one named
    /// by `$MAGLEV_ADAPTER`, else the first of the most preferred ([`preference`]). Requests
    /// `SHADER_F64` when the adapter has it, and the adapter's own limits (the storage binding
    /// lowered by [`TEST_STORAGE_BINDING_ENV`]).
    ///
    /// # Errors
    /// [`Error::NoAdapter`] when no adapter exists or none matches (the message lists the
    /// available ones and names the remedy); [`Error::Gpu`] when the device cannot be opened.
    pub fn open(filter: Option<&str>) -> Result<Context> {
        let env = std::env::var(ADAPTER_ENV).ok().filter(|s| !s.is_empty());
        let filter = filter.map(str::to_string).or(env);
        let instance = instance();
        let adapter = match &filter {
            Some(name) => {
                let all = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
                let names: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
                let want = name.to_lowercase();
                let pos = names.iter().position(|n| n.to_lowercase().contains(&want));
                match pos {
                    Some(i) => all.into_iter().nth(i).expect("index from position"),
                    None => {
                        let avail = if names.is_empty() {
                            "none".to_string()
                        } else {
                            names.join(", ")
                        };
                        return Err(Error::NoAdapter {
                            detail: format!(
                                "; no adapter name contains '{name}' (available: {avail}); \
                                 change --adapter or ${ADAPTER_ENV}"
                            ),
                        });
                    }
                }
            }
            None => {
                let all = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
                let mut best: Option<((u8, u8), wgpu::Adapter)> = None;
                for a in all {
                    let rank = preference(&a.get_info());
                    if rank.is_some_and(|r| best.as_ref().is_none_or(|(b, _)| r > *b)) {
                        best = rank.map(|r| (r, a));
                    }
                }
                best.map(|(_, a)| a).ok_or(Error::NoAdapter {
                    detail: String::new(),
                })?
            }
        };
        let mut summary = AdapterSummary::of(&adapter);
        let mut limits = adapter.limits();
        if let Some(bytes) = test_storage_binding() {
            let lowered = limits.max_storage_buffer_binding_size.min(bytes);
            limits.max_storage_buffer_binding_size = lowered;
            summary.max_storage_binding = lowered;
        }
        let mut features = wgpu::Features::empty();
        if summary.f64 {
            features |= wgpu::Features::SHADER_F64;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("maglev-bif"),
            required_features: features,
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open a device on '{}': {e}", summary.name)))?;
        let lost = Arc::new(Mutex::new(None));
        let slot = lost.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            let mut s = slot.lock().unwrap_or_else(|p| p.into_inner());
            s.get_or_insert_with(|| e.to_string());
        }));
        Ok(Context {
            summary,
            device,
            queue,
            lost,
            pipelines: Arc::new(Mutex::new(Vec::new())),
        })
    }

    /// One line naming the adapter, for provenance.
    pub fn describe(&self) -> String {
        format!(
            "{} ({}, {})",
            self.summary.name, self.summary.backend, self.summary.device_type
        )
    }

    /// Fails with [`Error::Gpu`] if the device reported an error outside an error scope.
    pub(crate) fn check(&self) -> Result<()> {
        let s = self.lost.lock().unwrap_or_else(|p| p.into_inner());
        match &*s {
            Some(msg) => Err(Error::Gpu(msg.clone())),
            None => Ok(()),
        }
    }

    /// Builds the compute pipeline of `entry` in `module` (assembled from the files `file`
    /// names), turning validation errors into [`Error::Shader`].
    pub(crate) fn compute_pipeline(
        &self,
        file: &str,
        module: &wgpu::ShaderModule,
        layout: &wgpu::PipelineLayout,
        entry: &str,
    ) -> Result<wgpu::ComputePipeline> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(layout),
                module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            });
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(Error::Shader {
                file: file.to_string(),
                message: format!("entry point {entry}: {e}"),
            }),
            None => Ok(pipeline),
        }
    }

    /// Compiles WGSL `source` into a module, turning parse and validation errors into
    /// [`Error::Shader`] naming `file`.
    pub(crate) fn shader_module(&self, file: &str, source: &str) -> Result<wgpu::ShaderModule> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = self
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(file),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(Error::Shader {
                file: file.to_string(),
                message: e.to_string(),
            }),
            None => Ok(module),
        }
    }

    /// A storage buffer of `size` bytes (at least 16), created inside an out-of-memory scope.
    pub(crate) fn buffer(
        &self,
        label: &str,
        size: u64,
        usage: wgpu::BufferUsages,
    ) -> Result<wgpu::Buffer> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: size.max(16).next_multiple_of(4),
            usage,
            mapped_at_creation: false,
        });
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(Error::Gpu(format!(
                "cannot allocate {label} ({size} bytes): {e}"
            ))),
            None => Ok(buffer),
        }
    }

    /// Waits for all submitted work, then reports any device error.
    pub(crate) fn wait(&self) -> Result<()> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the device: {e}")))?;
        self.check()
    }

    /// Copies `size` bytes from `src` at `offset` into a staging buffer and reads them back.
    pub(crate) fn read(&self, src: &wgpu::Buffer, offset: u64, size: u64) -> Result<Vec<u8>> {
        if size == 0 {
            return Ok(Vec::new());
        }
        let staging = self.buffer(
            "staging",
            size,
            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        )?;
        let mut enc = self.device.create_command_encoder(&Default::default());
        enc.copy_buffer_to_buffer(src, offset, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, 0..size, move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv()
            .map_err(|_| Error::Gpu("buffer mapping never completed".into()))?
            .map_err(|e| Error::Gpu(format!("cannot map a result buffer: {e}")))?;
        let bytes = staging
            .get_mapped_range(0..size)
            .map_err(|e| Error::Gpu(format!("cannot read a mapped buffer: {e}")))?
            .to_vec();
        staging.unmap();
        Ok(bytes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Broken WGSL and a missing entry point become `Error::Shader` naming the file, and an
    /// adapter filter that matches nothing becomes `Error::NoAdapter` naming the filter.
    #[test]
    fn shader_and_adapter_failures_are_typed_errors() {
        let e = Context::open(Some("no-such-adapter-xyz")).unwrap_err();
        assert!(
            matches!(&e, Error::NoAdapter { detail } if detail.contains("no-such-adapter-xyz")),
            "{e}"
        );
        let ctx = match Context::open(None) {
            Ok(c) => c,
            Err(e) => panic!("this test needs an adapter (lavapipe): {e}"),
        };
        let e = ctx.shader_module("broken.wgsl", "fn main( {").unwrap_err();
        assert!(
            matches!(&e, Error::Shader { file, .. } if file == "broken.wgsl"),
            "{e}"
        );
        let module = ctx
            .shader_module("empty.wgsl", "@compute @workgroup_size(1) fn main() {}")
            .unwrap();
        let layout = ctx
            .device
            .create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[],
                immediate_size: 0,
            });
        let e = ctx
            .compute_pipeline("empty.wgsl", &module, &layout, "missing")
            .unwrap_err();
        assert!(
            matches!(&e, Error::Shader { message, .. } if message.contains("missing")),
            "{e}"
        );
    }
}

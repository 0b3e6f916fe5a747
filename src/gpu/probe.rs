//! Evaluates a model's generated WGSL at given points on the GPU: derived quantities,
//! right-hand side, Jacobian, observables and stop status. The check that the generated
//! code computes what the CPU tape computes (tests), and a tool to inspect a model on an
//! adapter.

use super::kernel::{decode, encode, pipelines, STORAGE_RW};
use super::shader::float_of;
use super::Context;
use crate::backend::Precision;
use crate::error::{Error, Result};
use crate::expr::wgsl::Float;
use crate::model::Model;
use std::fmt::Write;
use std::hash::{Hash, Hasher};

/// One point: parameters, time, state and the forcing's cos(w t), sin(w t).
#[derive(Debug, Clone, PartialEq)]
pub struct ProbePoint {
    /// One value per parameter.
    pub params: Vec<f64>,
    /// Model time.
    pub t: f64,
    /// One value per state.
    pub x: Vec<f64>,
    /// cos(w t), sin(w t) (w the forcing frequency).
    pub trig: [f64; 2],
}

/// What the generated code computed at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeValues {
    /// Derived quantities.
    pub derived: Vec<f64>,
    /// Right-hand side.
    pub rhs: Vec<f64>,
    /// Jacobian, row-major.
    pub jacobian: Vec<f64>,
    /// Observables.
    pub observables: Vec<f64>,
    /// Stop status (`STATUS_*`).
    pub status: u32,
}

/// The probe shader: the model library and one entry point that reads `input` records
/// (params, x, t, fc, fs) and writes `output` records (derived, rhs, jacobian,
/// observables, status).
pub fn probe_source(m: &Model, float: Float) -> Result<String> {
    let ty = float.ty();
    let (np, ns, nd, no) = (
        m.n_params(),
        m.n_states(),
        m.derived().len(),
        m.observables().len(),
    );
    let (inp, out) = (np + ns + 3, nd + ns + ns * ns + no + 1);
    let mut s = m.wgsl(float)?.to_string();
    let w = &mut s;
    let _ = writeln!(w, "\n// ---- probe (src/gpu/probe.rs) ----");
    let _ = writeln!(
        w,
        "@group(0) @binding(0) var<storage, read> input: array<{ty}>;"
    );
    let _ = writeln!(
        w,
        "@group(0) @binding(1) var<storage, read_write> output: array<{ty}>;"
    );
    let _ = writeln!(
        w,
        "@compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) id: vec3<u32>) {{"
    );
    let _ = writeln!(
        w,
        "    let k = id.x;\n    if (k >= arrayLength(&output) / {out}u) {{ return; }}"
    );
    let _ = writeln!(w, "    let a = k * {inp}u;\n    let b = k * {out}u;\n    var p: ModelParams;\n    var x: ModelState;");
    for i in 0..np {
        let _ = writeln!(w, "    p[{i}] = input[a + {i}u];");
    }
    for i in 0..ns {
        let _ = writeln!(w, "    x[{i}] = input[a + {}u];", np + i);
    }
    let _ = writeln!(
        w,
        "    let t = input[a + {}u];\n    let fc = input[a + {}u];\n    let fs = input[a + {}u];",
        np + ns,
        np + ns + 1,
        np + ns + 2
    );
    let _ = writeln!(w, "    let q = model_instance(p);");
    // Copies `len` components of `v` to the output record from offset `o`, moving `o` on.
    let put = |w: &mut String, o: &mut usize, v: &str, len: usize| {
        for i in 0..len {
            let _ = writeln!(w, "    output[b + {}u] = {v}[{i}];", *o + i);
        }
        *o += len;
    };
    let mut o = 0;
    if nd > 0 {
        let _ = writeln!(w, "    let d = model_derived(q);");
    }
    put(w, &mut o, "d", nd);
    let _ = writeln!(
        w,
        "    let r = model_rhs(q, x, t, fc, fs);\n    let j = model_jacobian(q, x, t, fc, fs);"
    );
    put(w, &mut o, "r", ns);
    put(w, &mut o, "j", ns * ns);
    if no > 0 {
        let _ = writeln!(w, "    let v = model_observables(q, x, t, fc, fs);");
    }
    put(w, &mut o, "v", no);
    let _ = writeln!(
        w,
        "    output[b + {o}u] = {ty}(model_stop(q, x, t, fc, fs));\n}}"
    );
    Ok(s)
}

/// Evaluates the generated code of `m` in `precision` at `points`.
///
/// # Errors
/// [`Error::Unsupported`] for f64 on an adapter without it, [`Error::Invalid`] for points
/// of the wrong size, shader and GPU errors.
pub fn probe(
    ctx: &Context,
    m: &Model,
    precision: Precision,
    points: &[ProbePoint],
) -> Result<Vec<ProbeValues>> {
    if precision == Precision::F64 && !ctx.summary.f64 {
        return Err(Error::Unsupported(format!(
            "adapter '{}' has no SHADER_F64; use --precision f32 or the CPU",
            ctx.summary.name
        )));
    }
    let (np, ns, nd, no) = (
        m.n_params(),
        m.n_states(),
        m.derived().len(),
        m.observables().len(),
    );
    let out = nd + ns + ns * ns + no + 1;
    let mut input = Vec::new();
    for p in points {
        if p.params.len() != np || p.x.len() != ns {
            return Err(Error::invalid(
                "probe",
                format!(
                    "model {} needs {np} parameters and {ns} states per point",
                    m.name()
                ),
            ));
        }
        input.extend(&p.params);
        input.extend(&p.x);
        input.extend([p.t, p.trig[0], p.trig[1]]);
    }
    if points.is_empty() {
        return Ok(Vec::new());
    }
    let max = ctx.summary.max_workgroups_per_dim as usize * 64;
    if points.len() > max {
        return Err(Error::invalid(
            "probe",
            format!("{} points; at most {max} per call", points.len()),
        ));
    }
    let float = float_of(precision);
    let source = probe_source(m, float)?;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    source.hash(&mut h);
    let key = format!("probe {} {:?} {:x}", m.name(), precision, h.finish());
    let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
    let pipes = pipelines(
        ctx,
        &key,
        "probe.wgsl",
        || source,
        &[storage(true), storage(false)],
        &["main"],
    )?;
    let bytes_in = encode(precision, &input);
    let out_len = (points.len() * out) as u64 * super::kernel::real_bytes(precision);
    let ibuf = ctx.buffer("probe input", bytes_in.len() as u64, STORAGE_RW)?;
    let obuf = ctx.buffer("probe output", out_len, STORAGE_RW)?;
    ctx.queue.write_buffer(&ibuf, 0, &bytes_in);
    let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("probe"),
        layout: &pipes.layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &ibuf,
                    offset: 0,
                    size: std::num::NonZeroU64::new(bytes_in.len() as u64),
                }),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &obuf,
                    offset: 0,
                    size: std::num::NonZeroU64::new(out_len),
                }),
            },
        ],
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipes.entries[0]);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((points.len() as u32).div_ceil(64), 1, 1);
    }
    ctx.queue.submit([enc.finish()]);
    let values = decode(precision, &ctx.read(&obuf, 0, out_len)?);
    Ok(values
        .chunks_exact(out)
        .map(|c| ProbeValues {
            derived: c[..nd].to_vec(),
            rhs: c[nd..nd + ns].to_vec(),
            jacobian: c[nd + ns..nd + ns + ns * ns].to_vec(),
            observables: c[nd + ns + ns * ns..out - 1].to_vec(),
            status: c[out - 1] as u32,
        })
        .collect())
}

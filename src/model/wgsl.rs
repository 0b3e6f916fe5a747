//! WGSL generated from a compiled model: its constants (sizes, parameter, state and
//! observable indices, status codes, the divergence bound) and functions for the
//! per-instance values, the right-hand side, the Jacobian, the observables and the stop
//! status. Nothing is hand-copied: every number comes from the model's tape.
//!
//! ```text
//! fn model_instance(p: ModelParams) -> ModelInstance          // once per parameter point
//! fn model_derived(q: ModelInstance) -> array<T, MODEL_DERIVED>
//! fn model_frequency(q: ModelInstance) -> T                   // forcing w (0: unforced)
//! fn model_rhs(q, x: ModelState, t, fc, fs) -> ModelState      // fc, fs = cos(w t), sin(w t)
//! fn model_jacobian(q, x, t, fc, fs) -> array<T, MODEL_STATES * MODEL_STATES>  // row-major
//! fn model_rhs_tangent(q, x, t, fc, fs, y) -> array<ModelState, 2>  // dx/dt and J y
//! fn model_observables(q, x, t, fc, fs) -> array<T, MODEL_OBSERVABLES>
//! fn model_stop(q, x, t, fc, fs) -> u32                         // STATUS_*
//! ```

use super::compile::{
    G_DERIVED, G_EVENTS, G_INSTANCE, G_JACOBIAN, G_OBSERVABLES, G_RHS, G_RHS_JACOBIAN,
};
use super::generic::{Model, STATUS_DIVERGED, STATUS_RUNNING};
use crate::expr::wgsl::{needs_soft_library, soft_library, Emitter, Float};
use std::collections::HashMap;
use std::fmt::Write;

/// The model's WGSL library in `float`.
///
/// # Errors
/// A message when a constant does not fit the precision.
pub fn library(m: &Model, float: Float) -> Result<String, String> {
    let tape = m.tape();
    let slots = m.slots();
    let ty = float.ty();
    let instance = tape.instance_registers();
    let index: HashMap<u32, usize> = instance.iter().enumerate().map(|(i, &r)| (r, i)).collect();
    let (np, ns) = (m.n_params(), m.n_states());
    let mut s = String::new();
    let w = &mut s;
    let line = |w: &mut String, t: String| {
        w.push_str(&t);
        w.push('\n');
    };
    line(
        w,
        format!(
            "// generated from model '{}' ({}) by src/model/wgsl.rs",
            m.name(),
            m.file()
        ),
    );
    line(w, format!("const MODEL_PARAMS: u32 = {np}u;"));
    line(w, format!("const MODEL_STATES: u32 = {ns}u;"));
    line(
        w,
        format!("const MODEL_DERIVED: u32 = {}u;", m.derived().len()),
    );
    line(
        w,
        format!("const MODEL_OBSERVABLES: u32 = {}u;", m.observables().len()),
    );
    line(
        w,
        format!("const MODEL_INSTANCE: u32 = {}u;", instance.len().max(1)),
    );
    for (k, p) in m.params().iter().enumerate() {
        line(w, format!("const P_{}: u32 = {k}u;", p.name.name));
    }
    for (k, st) in m.states().iter().enumerate() {
        line(w, format!("const S_{}: u32 = {k}u;", st.name.name));
    }
    for (k, o) in m.observables().iter().enumerate() {
        line(w, format!("const OBS_{}: u32 = {k}u;", o.name.name));
    }
    line(w, format!("const STATUS_RUNNING: u32 = {STATUS_RUNNING}u;"));
    line(
        w,
        format!("const STATUS_DIVERGED: u32 = {STATUS_DIVERGED}u;"),
    );
    for (k, e) in m.events().iter().enumerate() {
        line(
            w,
            format!("const STATUS_{}: u32 = {}u;", e.status.name, k + 2),
        );
    }
    line(
        w,
        format!(
            "const MODEL_DIVERGENCE_BOUND: {ty} = {};",
            float.literal(m.divergence_bound())?
        ),
    );
    line(
        w,
        format!("alias ModelParams = array<{ty}, {}>;", np.max(1)),
    );
    line(w, format!("alias ModelState = array<{ty}, {ns}>;"));
    line(
        w,
        format!(
            "alias ModelInstance = array<{ty}, {}>;",
            instance.len().max(1)
        ),
    );
    if float == Float::F64 && needs_soft_library(tape) {
        w.push('\n');
        w.push_str(&soft_library());
    }

    // Per instance: the prelude reads parameters from p.
    let read_p = |r: u32| format!("p[{r}]");
    let mut e = Emitter::new(tape, float, &read_p);
    w.push_str("\nfn model_instance(p: ModelParams) -> ModelInstance {\n");
    w.push_str(&e.statements(&tape.prelude, &instance, "    ")?);
    w.push_str("    var q: ModelInstance;\n");
    for (i, &r) in instance.iter().enumerate() {
        writeln!(w, "    q[{i}] = {};", e.number(r)?).expect("write to a String");
    }
    w.push_str("    return q;\n}\n");

    // Everything else reads per-instance values from q and the point from x, t, fc, fs.
    let read_q = |r: u32| -> String {
        if slots.varying(r) && r < slots.count() {
            match r {
                _ if r == slots.time() => "t".into(),
                _ if r == slots.cos() => "fc".into(),
                _ if r == slots.sin() => "fs".into(),
                _ => format!("x[{}]", r - slots.params),
            }
        } else {
            format!("q[{}]", index.get(&r).copied().unwrap_or(usize::MAX))
        }
    };
    let args = format!("q: ModelInstance, x: ModelState, t: {ty}, fc: {ty}, fs: {ty}");
    let function = |w: &mut String, name: &str, group: usize, ret: String| -> Result<(), String> {
        let mut e = Emitter::new(tape, float, &read_q);
        let g = &tape.groups[group];
        writeln!(w, "\nfn {name}({args}) -> {ret} {{").expect("write to a String");
        w.push_str(&e.statements(&g.body, &g.outputs, "    ")?);
        let outs: Vec<String> = g
            .outputs
            .iter()
            .map(|&r| e.number(r))
            .collect::<Result<_, _>>()?;
        writeln!(w, "    return {ret}({});\n}}", outs.join(", ")).expect("write to a String");
        Ok(())
    };
    {
        let e = Emitter::new(tape, float, &read_q);
        let extra = &tape.groups[G_INSTANCE].outputs;
        // `fn name(q: ModelInstance) -> ret` returning the instance values `regs` as a `ret`.
        let of_instance = |w: &mut String, name: &str, ret: &str, regs: &[u32]| {
            let outs: Vec<String> = regs
                .iter()
                .map(|&r| e.number(r))
                .collect::<Result<_, _>>()?;
            writeln!(
                w,
                "\nfn {name}(q: ModelInstance) -> {ret} {{\n    return {ret}({});\n}}",
                outs.join(", ")
            )
            .expect("write to a String");
            Ok::<(), String>(())
        };
        if !m.derived().is_empty() {
            let ret = format!("array<{ty}, MODEL_DERIVED>");
            of_instance(w, "model_derived", &ret, &tape.groups[G_DERIVED].outputs)?;
        }
        writeln!(
            w,
            "\nfn model_frequency(q: ModelInstance) -> {ty} {{\n    return {};\n}}",
            e.number(extra[0])?
        )
        .expect("write to a String");
        of_instance(w, "model_equilibrium", "ModelState", &extra[2..])?;
    }
    function(w, "model_rhs", G_RHS, "ModelState".into())?;
    function(
        w,
        "model_jacobian",
        G_JACOBIAN,
        format!("array<{ty}, {}>", ns * ns),
    )?;
    rhs_tangent(w, m, float, &read_q, &args)?;
    if !m.observables().is_empty() {
        function(
            w,
            "model_observables",
            G_OBSERVABLES,
            format!("array<{ty}, MODEL_OBSERVABLES>"),
        )?;
    }
    let max = float.literal(match float {
        Float::F32 => f32::MAX as f64,
        Float::F64 => f64::MAX,
    })?;
    // Branch-free: the first event that holds, overridden by divergence (NaN fails every
    // comparison, so !(|x| <= bound) catches it).
    writeln!(w, "\nfn model_stop({args}) -> u32 {{").expect("write to a String");
    let mut e = Emitter::new(tape, float, &read_q);
    let g = &tape.groups[G_EVENTS];
    w.push_str(&e.statements(&g.body, &g.outputs, "    ")?);
    w.push_str("    var code = STATUS_RUNNING;\n");
    for (k, &r) in g.outputs.iter().enumerate().rev() {
        writeln!(w, "    code = select(code, {}u, {});", k + 2, e.operand(r)?)
            .expect("write to a String");
    }
    let within: Vec<String> = m
        .bounded()
        .iter()
        .enumerate()
        .map(|(i, &b)| {
            let lim = if b { "MODEL_DIVERGENCE_BOUND" } else { &max };
            format!("abs(x[{i}]) <= {lim}")
        })
        .collect();
    writeln!(
        w,
        "    return select(STATUS_DIVERGED, code, {});\n}}",
        within.join(" && ")
    )
    .expect("write to a String");

    Ok(s)
}

/// `model_rhs_tangent`: the right-hand side and the Jacobian times a tangent `y` from one
/// shared body (tape group `G_RHS_JACOBIAN`); row i of J y sums J_ij y_j over j in order,
/// leaving out the entries that are the constant 0 and multiplying by none that are 1.
fn rhs_tangent(
    w: &mut String,
    m: &Model,
    float: Float,
    read_q: &dyn Fn(u32) -> String,
    args: &str,
) -> Result<(), String> {
    let tape = m.tape();
    let ns = m.n_states();
    let g = &tape.groups[G_RHS_JACOBIAN];
    let mut e = Emitter::new(tape, float, read_q);
    writeln!(
        w,
        "\nfn model_rhs_tangent({args}, y: ModelState) -> array<ModelState, 2> {{"
    )
    .expect("write to a String");
    w.push_str(&e.statements(&g.body, &g.outputs, "    ")?);
    let rhs: Vec<String> = g.outputs[..ns]
        .iter()
        .map(|&r| e.number(r))
        .collect::<Result<_, _>>()?;
    let constant = |r: u32| tape.constants.iter().find(|c| c.0 == r).map(|c| c.1);
    let mut rows = Vec::with_capacity(ns);
    for i in 0..ns {
        let mut terms = Vec::new();
        for j in 0..ns {
            let r = g.outputs[ns + i * ns + j];
            match constant(r) {
                Some(0.0) => {}
                Some(1.0) => terms.push(format!("y[{j}]")),
                _ => terms.push(format!("{} * y[{j}]", e.number(r)?)),
            }
        }
        rows.push(match terms.is_empty() {
            true => float.literal(0.0)?,
            false => terms.join(" + "),
        });
    }
    writeln!(
        w,
        "    return array<ModelState, 2>(ModelState({}), ModelState({}));\n}}",
        rhs.join(", "),
        rows.join(", ")
    )
    .expect("write to a String");
    Ok(())
}

/// The per-instance values of parameter point `values` (one per parameter) in the order of
/// the generated `ModelInstance` (the `q` of every generated function): what
/// `model_instance` computes, here in f64 by the tape's prelude on the host, so that a
/// kernel never evaluates the prelude and an f64 kernel gets exactly the CPU's values.
///
/// # Panics
/// If `values` does not have one value per parameter.
pub fn instance_values(m: &Model, values: &[f64]) -> Vec<f64> {
    assert_eq!(values.len(), m.n_params(), "one value per parameter");
    let tape = m.tape();
    let mut regs = tape.register_file::<f64>();
    regs[..values.len()].copy_from_slice(values);
    tape.run_prelude(&mut regs);
    let instance = tape.instance_registers();
    let mut q: Vec<f64> = instance.iter().map(|&r| regs[r as usize]).collect();
    q.resize(q.len().max(1), 0.0);
    q
}

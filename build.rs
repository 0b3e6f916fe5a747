//! Build script: compiles every bundled model (`models/*.toml`) with the project's own model
//! compiler (`src/expr`, `src/model/definition.rs` and `src/model/compile.rs`, included
//! below as they are) and writes each right-hand side as straight-line Rust over lanes to
//! `$OUT_DIR/compiled_models.rs`, the kernels of `src/sweep/compiled.rs`. Per model: the
//! body specialised to the defaults' decided selections and, where it differs, the general
//! body. At run time a lane group uses a kernel only when its own specialised body is that
//! kernel's instruction for instruction, so the kernels compute exactly what the tape does.
//! The same for the right-hand side with its Jacobian (tangent kernels, [`tangent_source`]:
//! `$OUT_DIR/compiled_tangents.rs`, the kernels of `src/sweep/lanes/tangent/compiled.rs`).

// The included compiler is used here only in part (no WGSL, no evaluation API).
#![allow(dead_code, unused_imports)]

use std::fmt::Write;
use std::path::Path;

#[path = "src/expr/mod.rs"]
mod expr;

/// Stand-in for `crate::error`: the one error the model compiler returns.
mod error {
    /// A model file error at `file:line:col`.
    #[derive(Debug)]
    pub enum Error {
        Model { location: String, message: String },
    }
}

// The compiler's own modules sit at the root here, so that their `super::` paths (to
// `definition` and `generic`) resolve as in the library.
#[path = "src/model/compile.rs"]
mod compile;
#[path = "src/model/definition.rs"]
mod definition;

/// Stand-in for `crate::model`: what the definition reader names there.
mod model {
    /// Where a default value comes from (the reader's tags).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum Provenance {
        Paper,
        Derived,
        Assumed,
    }
}

/// Stand-in for `model::generic`: a `Model` that keeps what the compiler gives it.
mod generic {
    use crate::compile::Slots;
    use crate::definition::Definition;
    use crate::expr::Tape;

    /// What the compiler produces, as far as the kernels need it.
    pub struct Model {
        pub file: String,
        pub def: Definition,
        pub slots: Slots,
        pub tape: Tape,
    }

    impl Model {
        pub(super) fn new(
            file: &str,
            def: Definition,
            slots: Slots,
            tape: Tape,
            _bounded: Vec<bool>,
        ) -> Model {
            Model {
                file: file.to_string(),
                def,
                slots,
                tape,
            }
        }
        pub fn file(&self) -> &str {
            &self.file
        }
        pub fn definition(&self) -> &Definition {
            &self.def
        }
    }
}

use compile::{Slots, G_RHS, G_RHS_JACOBIAN};
use expr::{Instr, Op, Specialised};

fn main() {
    println!("cargo:rerun-if-changed=models");
    println!("cargo:rerun-if-changed=src/expr");
    println!("cargo:rerun-if-changed=src/model/compile.rs");
    println!("cargo:rerun-if-changed=src/model/definition.rs");
    let mut files: Vec<_> = std::fs::read_dir("models")
        .expect("models/ exists")
        .map(|e| e.expect("models/ is readable").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let (mut kernels, mut tangents) = (Vec::new(), Vec::new());
    for path in &files {
        kernels.extend(model_kernels(path, G_RHS));
        tangents.extend(model_kernels(path, G_RHS_JACOBIAN));
    }
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).to_path_buf();
    std::fs::write(out.join("compiled_models.rs"), source(&kernels)).expect("OUT_DIR is writable");
    std::fs::write(out.join("compiled_tangents.rs"), tangent_source(&tangents))
        .expect("OUT_DIR is writable");
}

/// One kernel: the model's name, whether it is the defaults' specialisation, the slots, the
/// register count, the body and the tape's constant registers.
struct Kernel {
    model: String,
    specialised: bool,
    slots: Slots,
    registers: u32,
    body: Specialised,
    constants: Vec<(u32, f64)>,
}

/// The kernels of tape group `group` of the model file at `path`: specialised at the
/// defaults, and the general body if that differs.
fn model_kernels(path: &Path, group: usize) -> Vec<Kernel> {
    let text = std::fs::read_to_string(path).expect("model file is readable");
    let name = path.file_stem().unwrap().to_string_lossy().to_string();
    let file = format!("<bundled>/{name}.toml");
    let src = definition::Source {
        file: &file,
        text: &text,
    };
    let def = definition::read(src).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let m = compile::compile(src, def).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let tape = &m.tape;
    let mut regs = tape.register_file::<f64>();
    for (k, p) in m.def.params.iter().enumerate() {
        regs[k] = p.default;
    }
    tape.run_prelude(&mut regs);
    let spec = tape.specialise(group, &mut regs);
    let general = Specialised {
        body: tape.groups[group].body.clone(),
        outputs: tape.groups[group].outputs.clone(),
    };
    let kernel = |specialised, body| Kernel {
        model: name.clone(),
        specialised,
        slots: m.slots,
        registers: tape.registers,
        body,
        constants: tape.constants.clone(),
    };
    let mut out = vec![kernel(true, spec.clone())];
    if general != spec {
        out.push(kernel(false, general));
    }
    out
}

/// `Op::...` as Rust (the `Debug` form names the variants and their payload types alike).
fn op_path(op: Op) -> String {
    let d = format!("{op:?}");
    match d.split_once('(') {
        Some((outer, inner)) => format!("Op::{outer}({outer}::{inner}"),
        None => format!("Op::{d}"),
    }
}

fn instr_literal(i: &Instr) -> String {
    format!(
        "Instr {{ op: {}, dst: {}, a: {}, b: {}, c: {} }}",
        op_path(i.op),
        i.dst,
        i.a,
        i.b,
        i.c
    )
}

/// The Rust expression of register `r` inside kernel `k`.
fn operand(k: &Kernel, computed: &[bool], r: u32) -> String {
    let s = k.slots;
    if computed[r as usize] {
        format!("r{r}")
    } else if r >= s.state(0) && r < s.time() {
        format!("y[{}]", r - s.params)
    } else if r == s.time() {
        "t".into()
    } else if r == s.cos() {
        "V::splat(trig[0])".into()
    } else if r == s.sin() {
        "V::splat(trig[1])".into()
    } else {
        format!("g[{r}]")
    }
}

/// Register `r` of tangent kernel `k` as Rust: a literal for a constant of the tape (the
/// kernel is used only where the register file holds it, [`tangent_source`]), else as
/// [`operand`] writes it.
fn tangent_operand(k: &Kernel, computed: &[bool], r: u32) -> String {
    match literal(k, r) {
        Some((_, v)) if v.is_finite() => format!("V::splat({v:?}_f64)"),
        Some((_, v)) => format!("V::splat(f64::from_bits({:#x}))", v.to_bits()),
        None => operand(k, computed, r),
    }
}

/// The constant of the tape in register `r` of kernel `k`, if it is one.
fn literal(k: &Kernel, r: u32) -> Option<(u32, f64)> {
    k.constants.iter().find(|&&(c, _)| c == r).copied()
}

/// How register operands are written (`computed`: the registers the body has set so far).
type Operand = fn(&Kernel, &[bool], u32) -> String;

/// Writes kernel `k` as type `name` implementing `Kernel` (`doc`: its doc line): the body as
/// one `let rN = ...;` per instruction with operands as `operand` writes them, then `tail`
/// (the outputs into `dy`); `width` values of `y` and `dy`.
fn emit_kernel(
    s: &mut String,
    name: &str,
    doc: &str,
    k: &Kernel,
    width: usize,
    operand: Operand,
    tail: &dyn Fn(&mut String, &[bool]),
) {
    let mut computed = vec![false; k.registers as usize];
    let mut body = String::new();
    for i in &k.body.body {
        let [a, b, c] = [i.a, i.b, i.c].map(|r| operand(k, &computed, r));
        let op = op_path(i.op);
        writeln!(body, "        let r{} = {op}.apply({a}, {b}, {c});", i.dst).unwrap();
        computed[i.dst as usize] = true;
    }
    tail(&mut body, &computed);
    let what = match k.specialised {
        true => "specialised to the selections decided at its defaults",
        false => "in general",
    };
    writeln!(
        s,
        "/// `{}`'s {doc}, {what}.\npub struct {name};\n\n\
         impl Kernel for {name} {{\n    #[inline(always)]\n    \
         fn rhs<V: Value>(g: &[V], t: V, y: &[V], trig: [f64; 2], dy: &mut [V]) {{\n        \
         let (g, y, dy) = (&g[..{}], &y[..{width}], &mut dy[..{width}]);\n        \
         // Silence \"unused\" for kernels that read no time, forcing or instance register.\n        \
         let _ = (t, trig, g);\n{body}    }}\n}}\n",
        k.model, k.registers,
    )
    .unwrap();
}

/// The table `table` of kernel descriptions (`Compiled`), one per kernel of `kernels`, and
/// the doc comment above it; a kernel lists the constants it reads as literals where
/// `literals`.
fn emit_table(s: &mut String, table: &str, doc: &str, kernels: &[Kernel], literals: bool) {
    writeln!(s, "/// {doc}\npub const {table}: &[Compiled] = &[").unwrap();
    for k in kernels {
        let body: Vec<String> = k.body.body.iter().map(instr_literal).collect();
        let mut read: Vec<u32> = k.body.body.iter().flat_map(|i| [i.a, i.b, i.c]).collect();
        read.extend(&k.body.outputs);
        read.sort_unstable();
        read.dedup();
        let constants: Vec<String> = read
            .iter()
            .filter(|_| literals)
            .filter_map(|&r| literal(k, r))
            .map(|(r, v)| format!("({r}, {:#x})", v.to_bits()))
            .collect();
        writeln!(
            s,
            "    Compiled {{ model: {:?}, specialised: {}, registers: {}, states: {}, \
             body: &[{}], outputs: &{:?}, literals: &[{}] }},",
            k.model,
            k.specialised,
            k.registers,
            k.slots.states,
            body.join(", "),
            k.body.outputs,
            constants.join(", ")
        )
        .unwrap();
    }
    s.push_str("];\n\n");
}

/// `visit`, which runs a `Visitor` with the kernel type `{prefix}{k}` for number `k` of
/// `table` (`count` kernels).
fn emit_visit(s: &mut String, table: &str, prefix: &str, count: usize) {
    writeln!(
        s,
        "/// Runs `v` with kernel number `k` of [`{table}`].\n\
         pub fn visit<F: Visitor>(k: usize, v: F) -> F::Output {{\n    match k {{"
    )
    .unwrap();
    for n in 0..count {
        writeln!(s, "        {n} => v.visit::<{prefix}{n}>(),").unwrap();
    }
    s.push_str("        _ => unreachable!(\"no compiled kernel {k}\"),\n    }\n}\n");
}

/// The orbit kernels (group `G_RHS`): each writes the derivatives of the state `y`.
fn source(kernels: &[Kernel]) -> String {
    let mut s = String::from("// Generated by build.rs from models/*.toml: do not edit.\n\n");
    let doc = "Every compiled kernel: the body it transcribes and its outputs.";
    emit_table(&mut s, "KERNELS", doc, kernels, false);
    for (n, k) in kernels.iter().enumerate() {
        let states = k.slots.states as usize;
        let tail = |s: &mut String, computed: &[bool]| {
            for (j, &r) in k.body.outputs.iter().enumerate() {
                writeln!(s, "        dy[{j}] = {};", operand(k, computed, r)).unwrap();
            }
        };
        emit_kernel(
            &mut s,
            &format!("K{n}"),
            "right-hand side",
            k,
            states,
            operand,
            &tail,
        );
    }
    emit_visit(&mut s, "KERNELS", "K", kernels.len());
    s
}

/// The tangent kernels (group `G_RHS_JACOBIAN`: the n derivatives, then the Jacobian
/// row-major): each writes the derivatives of the state `y[..n]` and the tangent
/// `J(x) y[n..]`, row i of J y summed over j in order from 0 as `analysis::tangent` does. The
/// tape's constants are literals (LLVM folds `1 * y` away), listed with their bits so that
/// `sweep::lanes::tangent::compiled::find` uses a kernel only where the register file holds
/// them; a term whose Jacobian entry is the constant 0 is left out, which leaves every
/// finite sum's bits unchanged (the sum starts at +0 and so is never -0, and adding +-0 to
/// it changes nothing); a tangent that is not finite is lost at the next renormalisation
/// either way.
fn tangent_source(kernels: &[Kernel]) -> String {
    let mut s = String::from("// Generated by build.rs from models/*.toml: do not edit.\n\n");
    let doc = "Every compiled tangent kernel: the body it transcribes, its outputs and the\n\
               /// constants it reads as literals.";
    emit_table(&mut s, "TANGENT_KERNELS", doc, kernels, true);
    for (m, k) in kernels.iter().enumerate() {
        let n = k.slots.states as usize;
        let tail = |s: &mut String, computed: &[bool]| {
            let out = &k.body.outputs;
            for (j, &r) in out[..n].iter().enumerate() {
                writeln!(s, "        dy[{j}] = {};", tangent_operand(k, computed, r)).unwrap();
            }
            for i in 0..n {
                s.push_str("        let acc = V::splat(0.0);\n");
                for j in 0..n {
                    let r = out[n + i * n + j];
                    if literal(k, r).is_some_and(|(_, v)| v == 0.0) {
                        continue;
                    }
                    let jij = tangent_operand(k, computed, r);
                    writeln!(
                        s,
                        "        let acc = Op::Add.apply(acc, Op::Mul.apply({jij}, y[{}], acc), acc);",
                        n + j
                    )
                    .unwrap();
                }
                writeln!(s, "        dy[{}] = acc;", n + i).unwrap();
            }
        };
        let doc = "right-hand side with its tangent";
        emit_kernel(
            &mut s,
            &format!("T{m}"),
            doc,
            k,
            2 * n,
            tangent_operand,
            &tail,
        );
    }
    emit_visit(&mut s, "TANGENT_KERNELS", "T", kernels.len());
    s
}

//! WGSL emission of a tape: straight-line `let` statements in `f32` or `f64`.
//!
//! In `f64`, no transcendental built-in is called (lavapipe's f64 `sin`, `cos`, `exp`, `log`
//! and `pow` return garbage, see GPU_NOTES.md): `sin cos exp log tanh` and real powers call
//! the software implementations of [`soft_library`] (argument reduction by exact operations,
//! then a polynomial; only `+ - * /`, `floor`, `abs`, comparisons and `select` appear).
//! Integer powers are multiplications already in the graph.

use super::tape::{Instr, Op, Tape};
use std::collections::HashSet;
use std::fmt::Write;

/// The floating-point type of the emitted code.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Float {
    /// 32-bit, built-in functions.
    F32,
    /// 64-bit, software transcendentals.
    F64,
}

impl Float {
    /// The WGSL type name.
    pub fn ty(self) -> &'static str {
        match self {
            Float::F32 => "f32",
            Float::F64 => "f64",
        }
    }

    /// `x` as a WGSL literal of this type, parenthesised when negative.
    ///
    /// # Errors
    /// A message when `x` is not finite in this type.
    pub fn literal(self, x: f64) -> Result<String, String> {
        let text = match self {
            Float::F32 => {
                let y = x as f32;
                if !y.is_finite() {
                    return Err(format!("the constant {x:e} does not fit in f32"));
                }
                format!("{y:?}f")
            }
            Float::F64 => {
                if !x.is_finite() {
                    return Err(format!("the constant {x} is not finite"));
                }
                format!("{x:?}lf")
            }
        };
        Ok(if text.starts_with('-') {
            format!("({text})")
        } else {
            text
        })
    }
}

/// Writes WGSL for parts of one tape. Registers computed by the emitted instructions are
/// named `r<index>`; constants become literals; every other register (inputs, per-instance
/// values) is read through the caller's `read`.
pub struct Emitter<'a> {
    tape: &'a Tape,
    float: Float,
    read: &'a dyn Fn(u32) -> String,
    computed: HashSet<u32>,
    conditions: HashSet<u32>,
}

impl<'a> Emitter<'a> {
    /// An emitter for `tape` in `float`; `read(r)` is the WGSL expression of register `r`
    /// when it is not computed by the statements emitted (conditions are read as numbers,
    /// nonzero meaning true).
    pub fn new(tape: &'a Tape, float: Float, read: &'a dyn Fn(u32) -> String) -> Emitter<'a> {
        let conditions = tape
            .prelude
            .iter()
            .chain(tape.groups.iter().flat_map(|g| &g.body))
            .filter(|i| i.op.is_condition())
            .map(|i| i.dst)
            .collect();
        Emitter {
            tape,
            float,
            read,
            computed: HashSet::new(),
            conditions,
        }
    }

    /// Whether register `r` holds a condition.
    pub fn is_condition(&self, r: u32) -> bool {
        self.conditions.contains(&r)
    }

    /// The WGSL expression of register `r` as a value of its kind (a `bool` for conditions).
    ///
    /// # Errors
    /// A constant that is not finite in the chosen type.
    pub fn operand(&self, r: u32) -> Result<String, String> {
        if self.computed.contains(&r) {
            return Ok(format!("r{r}"));
        }
        if let Some(&(_, x)) = self.tape.constants.iter().find(|&&(c, _)| c == r) {
            return self.float.literal(x);
        }
        let v = (self.read)(r);
        Ok(if self.is_condition(r) {
            format!("({v} != {})", self.float.literal(0.0)?)
        } else {
            v
        })
    }

    /// The expression of register `r` as a number (conditions as 1 or 0).
    ///
    /// # Errors
    /// As [`Emitter::operand`].
    pub fn number(&self, r: u32) -> Result<String, String> {
        let v = self.operand(r)?;
        if self.is_condition(r) && self.computed.contains(&r) {
            let (zero, one) = (self.float.literal(0.0)?, self.float.literal(1.0)?);
            return Ok(format!("select({zero}, {one}, {v})"));
        }
        Ok(v)
    }

    /// Statements for `instrs` whose registers `live_out` are read afterwards, each line
    /// prefixed by `indent`; afterwards their registers are named `r<index>`.
    ///
    /// Straight-line `let`s, except for work that only one arm of `if(c, a, b)` reads: the
    /// tape evaluates both arms and selects, but a kernel must not pay per step for, say,
    /// the software cosine of a track bump that is switched off. Such instructions are
    /// guarded: a `var` assigned inside `if (c)` (or `if (!c)`), in runs of at least
    /// [`BRANCH_COST`]. A guarded value is read only where its guard holds, so the results
    /// are those of the tape.
    ///
    /// # Errors
    /// As [`Emitter::operand`].
    pub fn statements(
        &mut self,
        instrs: &[Instr],
        live_out: &[u32],
        indent: &str,
    ) -> Result<String, String> {
        let guard = guards(instrs, live_out, &|r| self.is_condition(r));
        let mut out = String::new();
        let mut k = 0;
        while k < instrs.len() {
            let run = guard[k..].iter().take_while(|g| **g == guard[k]).count();
            let part = &instrs[k..k + run];
            let cost: u32 = part.iter().map(|i| cost(i.op)).sum();
            match guard[k] {
                Some((c, holds)) if cost >= BRANCH_COST => {
                    for i in part {
                        writeln!(out, "{indent}var r{}: {};", i.dst, self.type_of(i))
                            .expect("write to a String");
                    }
                    let c = self.operand(c)?;
                    let test = if holds { c } else { format!("!({c})") };
                    writeln!(out, "{indent}if ({test}) {{").expect("write to a String");
                    for i in part {
                        let e = self.expression(i)?;
                        writeln!(out, "{indent}    r{} = {e};", i.dst).expect("write");
                        self.computed.insert(i.dst);
                    }
                    writeln!(out, "{indent}}}").expect("write to a String");
                }
                _ => {
                    for i in part {
                        let e = self.expression(i)?;
                        writeln!(out, "{indent}let r{}: {} = {e};", i.dst, self.type_of(i))
                            .expect("write to a String");
                        self.computed.insert(i.dst);
                    }
                }
            }
            k += run;
        }
        Ok(out)
    }

    /// Whether register `r` is a per-instance value read through `read` (a parameter or a
    /// prelude result), not a constant, a varying input or a computed register.
    fn invariant(&self, r: u32) -> bool {
        let t = self.tape;
        !self.computed.contains(&r)
            && !t.constants.iter().any(|c| c.0 == r)
            && (r >= t.inputs || !t.varying[r as usize])
    }

    /// The WGSL type of an instruction's result.
    fn type_of(&self, i: &Instr) -> &'static str {
        if i.op.is_condition() {
            "bool"
        } else {
            self.float.ty()
        }
    }

    /// The WGSL expression of one instruction.
    fn expression(&self, i: &Instr) -> Result<String, String> {
        let (a, b, c) = (self.operand(i.a)?, self.operand(i.b)?, self.operand(i.c)?);
        let soft = self.float == Float::F64;
        Ok(match i.op {
            Op::Neg => format!("-{a}"),
            Op::Add => format!("{a} + {b}"),
            Op::Sub => format!("{a} - {b}"),
            Op::Mul => format!("{a} * {b}"),
            // f32: x * (1 / q) for a per-instance q, which the compiler hoists out of the
            // step loop (one more rounding, far below f32's own error; a division costs
            // ~15 % of the kernel on lavapipe). f64 divides, operation for operation as
            // the CPU.
            Op::Div if !soft && self.invariant(i.b) => format!("{a} * (1.0f / {b})"),
            Op::Div => format!("{a} / {b}"),
            Op::Pow if soft => format!("soft_pow({a}, {b})"),
            Op::Pow => format!("pow({a}, {b})"),
            Op::Unary(f) if soft && f.is_transcendental() => format!("soft_{}({a})", f.name()),
            Op::Unary(f) => format!("{}({a})", f.name()),
            Op::Min => format!("min({a}, {b})"),
            Op::Max => format!("max({a}, {b})"),
            Op::Cmp(op) => format!("{a} {} {b}", op.symbol()),
            Op::And => format!("{a} && {b}"),
            Op::Or => format!("{a} || {b}"),
            Op::Not => format!("!{a}"),
            Op::Select => format!("select({c}, {b}, {a})"),
        })
    }
}

/// Least cost of a run of guarded instructions for it to become a WGSL `if` (a software
/// transcendental alone qualifies; a multiply-add stays branch-free).
pub const BRANCH_COST: u32 = 8;

/// When an instruction is needed: always (`None`), or only while condition register `c`
/// is `true` (`Some((c, true))`) or `false`.
type Guard = Option<(u32, bool)>;

/// Rough cost of one instruction in a kernel.
fn cost(op: Op) -> u32 {
    match op {
        Op::Pow => 40,
        Op::Unary(f) if f.is_transcendental() => 20,
        Op::Unary(_) | Op::Div => 4,
        _ => 1,
    }
}

/// The guard of every instruction: the one all its readers share, where a select needs
/// its arms only under its condition (`condition(c)`: c is a bool register) and any other
/// reader under its own guard; `live_out` registers are always needed. A guard's condition
/// is computed before the instruction it guards.
fn guards(instrs: &[Instr], live_out: &[u32], condition: &dyn Fn(u32) -> bool) -> Vec<Guard> {
    let index: std::collections::HashMap<u32, usize> =
        instrs.iter().enumerate().map(|(k, i)| (i.dst, k)).collect();
    let mut needed: Vec<Vec<Guard>> = vec![Vec::new(); instrs.len()];
    for &r in live_out {
        if let Some(&k) = index.get(&r) {
            needed[k].push(None);
        }
    }
    let mut guard: Vec<Guard> = vec![None; instrs.len()];
    for k in (0..instrs.len()).rev() {
        let shared = needed[k]
            .iter()
            .copied()
            .reduce(|a, b| if a == b { a } else { None })
            .flatten();
        let before = |c: u32| index.get(&c).is_none_or(|&j| j < k);
        guard[k] = shared.filter(|&(c, _)| before(c));
        let i = &instrs[k];
        let g = guard[k];
        let reads = if i.op == Op::Select && condition(i.a) {
            [
                (i.a, g),
                (i.b, Some((i.a, true))),
                (i.c, Some((i.a, false))),
            ]
        } else {
            [(i.a, g), (i.b, g), (i.c, g)]
        };
        for (r, at) in reads {
            if let Some(&j) = index.get(&r) {
                needed[j].push(at);
            }
        }
    }
    guard
}

/// Whether the f64 code of `tape` calls a software transcendental (and needs
/// [`soft_library`]).
pub fn needs_soft_library(tape: &Tape) -> bool {
    tape.prelude
        .iter()
        .chain(tape.groups.iter().flat_map(|g| &g.body))
        .any(|i| matches!(i.op, Op::Pow) || matches!(i.op, Op::Unary(f) if f.is_transcendental()))
}

fn lit(x: f64) -> String {
    format!("{x:e}lf")
}

fn factorial(n: u32) -> f64 {
    (1..=n).map(f64::from).product()
}

/// Horner steps `acc = acc * v + c_k` from the highest coefficient down, one line each
/// indented by `indent`.
fn horner(coeffs: &[f64], v: &str, acc: &str, indent: &str) -> String {
    let mut s = format!("{indent}var {acc} = {};\n", lit(coeffs[coeffs.len() - 1]));
    for &c in coeffs[..coeffs.len() - 1].iter().rev() {
        writeln!(s, "{indent}{acc} = {acc} * {v} + {};", lit(c)).expect("write to a String");
    }
    s
}

/// The f64 software functions `soft_sin`, `soft_cos`, `soft_exp`, `soft_log`, `soft_tanh`,
/// `soft_pow` (and their helpers), accurate to a few units in the last place for
/// arguments of moderate size (|x| < 1e6 for sin and cos).
pub fn soft_library() -> String {
    let mut s = String::from(
        "// ---- software f64 transcendentals (generated by src/expr/wgsl.rs) ----\n\
         // Only + - * /, floor, abs, comparisons and select: exact on every adapter.\n\n\
         // 2^n for an integer-valued n with |n| <= 1023, as a product of exact powers of two.\n\
         fn soft_pow2i(n: f64) -> f64 {\n    var k = abs(n);\n    var r = 1.0lf;\n    let up = n >= 0.0lf;\n",
    );
    for b in (0..10).rev() {
        let e = 1i32 << b;
        writeln!(
            s,
            "    if (k >= {e}.0lf) {{ k = k - {e}.0lf; r = r * select({}, {}, up); }}",
            lit(2f64.powi(-e)),
            lit(2f64.powi(e))
        )
        .expect("write to a String");
    }
    s.push_str("    return r;\n}\n\n");
    // exp: x = n ln2 + r, |r| <= ln2/2, Taylor to degree 13 (remainder < 5e-18).
    let exp_c: Vec<f64> = (0..=13).map(|k| 1.0 / factorial(k)).collect();
    s.push_str(
        "// e^x: x = n ln2 + r with ln2 split in two (exact n ln2_hi), Taylor series of e^r.\n\
         fn soft_exp(x: f64) -> f64 {\n    if (x > 709.782712893384lf) { return x * 1.7976931348623157e308lf; }\n    \
         if (x < -745.1332191019412lf) { return 0.0lf; }\n    \
         let n = floor(x * 1.4426950408889634lf + 0.5lf);\n    \
         let r = (x - n * 6.93147180369123816490e-1lf) - n * 1.90821492927058770002e-10lf;\n",
    );
    s.push_str(&horner(&exp_c, "r", "p", "    "));
    s.push_str(
        "    let h = floor(n * 0.5lf);\n    return (p * soft_pow2i(h)) * soft_pow2i(n - h);\n}\n\n",
    );
    // expm1 for |y| < 0.5: Taylor to degree 18.
    let em1: Vec<f64> = (1..=18).map(|k| 1.0 / factorial(k)).collect();
    s.push_str("// e^y - 1 without cancellation for small |y|.\nfn soft_expm1(y: f64) -> f64 {\n    if (abs(y) < 0.5lf) {\n");
    s.push_str(&horner(&em1, "y", "p", "        "));
    s.push_str("        return p * y;\n    }\n    return soft_exp(y) - 1.0lf;\n}\n\n");
    // log: x = m 2^e, m in [sqrt(1/2), sqrt(2)], log m = 2 atanh(s), s = (m-1)/(m+1).
    s.push_str(
        "// ln x: x = m 2^e by exact scalings, ln m = 2 atanh((m-1)/(m+1)) by its series.\n\
         fn soft_log(x: f64) -> f64 {\n    if (!(x > 0.0lf)) {\n        if (x == 0.0lf) { return -1.0lf / abs(x); }\n        \
         return (x - x) / (x - x);\n    }\n    if (x > 1.7976931348623157e308lf) { return x; }\n    \
         var m = x;\n    var e = 0.0lf;\n    \
         if (m < 2.2250738585072014e-308lf) { m = m * 18014398509481984.0lf; e = -54.0lf; }\n",
    );
    for b in (0..10).rev() {
        let k = 1i32 << b;
        writeln!(
            s,
            "    if (m >= {}) {{ m = m * {}; e = e + {k}.0lf; }}",
            lit(2f64.powi(k)),
            lit(2f64.powi(-k))
        )
        .expect("write to a String");
    }
    for b in (0..10).rev() {
        let k = 1i32 << b;
        writeln!(
            s,
            "    if (m * {} < 2.0lf) {{ m = m * {}; e = e - {k}.0lf; }}",
            lit(2f64.powi(k)),
            lit(2f64.powi(k))
        )
        .expect("write to a String");
    }
    let log_c: Vec<f64> = (0..=12).map(|k| 1.0 / f64::from(2 * k + 1)).collect();
    s.push_str(
        "    if (m > 1.4142135623730951lf) { m = m * 0.5lf; e = e + 1.0lf; }\n    \
         let s = (m - 1.0lf) / (m + 1.0lf);\n    let z = s * s;\n",
    );
    s.push_str(&horner(&log_c, "z", "p", "    "));
    s.push_str(
        "    return e * 6.93147180369123816490e-1lf + (2.0lf * s * p + e * 1.90821492927058770002e-10lf);\n}\n\n",
    );
    // sin and cos: x = k pi/2 + r (pi/2 in three parts), Taylor on |r| <= pi/4.
    let sin_c: Vec<f64> = (1..=9)
        .map(|j| (-1f64).powi(j) / factorial(2 * j as u32 + 1))
        .collect();
    let cos_c: Vec<f64> = (1..=10)
        .map(|j| (-1f64).powi(j) / factorial(2 * j as u32))
        .collect();
    s.push_str(
        "// (sin x, cos x): x = k pi/2 + r with pi/2 in three parts, Taylor series on |r| <= pi/4,\n\
         // then the quadrant k mod 4.\nfn soft_sincos(x: f64) -> vec2<f64> {\n    \
         let k = floor(x * 6.36619772367581382433e-1lf + 0.5lf);\n    \
         let r = ((x - k * 1.57079632673412561417e0lf) - k * 6.07710050630396597660e-11lf) - k * 2.02226624871116645580e-21lf;\n    \
         let z = r * r;\n",
    );
    s.push_str(&horner(&sin_c, "z", "p", "    "));
    s.push_str("    let sn = r + r * z * p;\n");
    s.push_str(&horner(&cos_c, "z", "q", "    "));
    s.push_str(
        "    let cs = 1.0lf + z * q;\n    let quadrant = k - 4.0lf * floor(k * 0.25lf);\n    \
         var out = vec2<f64>(sn, cs);\n    \
         if (quadrant == 1.0lf) { out = vec2<f64>(cs, -sn); }\n    \
         if (quadrant == 2.0lf) { out = vec2<f64>(-sn, -cs); }\n    \
         if (quadrant == 3.0lf) { out = vec2<f64>(-cs, sn); }\n    return out;\n}\n\n\
         fn soft_sin(x: f64) -> f64 {\n    return soft_sincos(x).x;\n}\n\n\
         fn soft_cos(x: f64) -> f64 {\n    return soft_sincos(x).y;\n}\n\n\
         // tanh x = -expm1(-2|x|) / (2 + expm1(-2|x|)), signed; 1 beyond |x| = 22.\n\
         fn soft_tanh(x: f64) -> f64 {\n    let a = abs(x);\n    \
         if (a > 22.0lf) { return select(-1.0lf, 1.0lf, x > 0.0lf); }\n    \
         let e = soft_expm1(-2.0lf * a);\n    let t = -e / (2.0lf + e);\n    return select(-t, t, x >= 0.0lf);\n}\n\n\
         // a^b = e^(b ln a) (NaN for a < 0, as powf with a non-integer b).\n\
         fn soft_pow(a: f64, b: f64) -> f64 {\n    return soft_exp(b * soft_log(a));\n}\n",
    );
    s
}

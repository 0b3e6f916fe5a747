//! The model compiler: a [`Definition`] becomes one expression graph (parameters, states,
//! time and the forcing's cos/sin as input slots), its exact Jacobian by symbolic
//! differentiation, and one register tape whose groups serve every consumer.

use super::definition::{Definition, ExprDef, Name, Source, Text};
use super::generic::Model;
use crate::error::Error;
use crate::expr::{parse, Ast, ExprError, Func, Graph, Id, Kind, Tape};
use std::collections::HashMap;

/// Tape group of the derived quantities (per instance).
pub const G_DERIVED: usize = 0;
/// Tape group of the right-hand side.
pub const G_RHS: usize = 1;
/// Tape group of the Jacobian, row-major (d rhs_i / d state_j at i * n + j).
pub const G_JACOBIAN: usize = 2;
/// Tape group of the right-hand side followed by the Jacobian (shared work).
pub const G_RHS_JACOBIAN: usize = 3;
/// Tape group of the observables.
pub const G_OBSERVABLES: usize = 4;
/// Tape group of the event conditions.
pub const G_EVENTS: usize = 5;
/// Tape group of per-instance extras: forcing frequency (0 when unforced), time scale
/// (1 when not given), then one equilibrium guess per state (0 when not given).
pub const G_INSTANCE: usize = 6;

/// Internal names of cos(phase) and sin(phase) after the rewrite (not valid identifiers).
const COS: &str = "\u{1}cos";
const SIN: &str = "\u{1}sin";

/// Input slots: parameters, then states, then t, cos(w t) and sin(w t).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slots {
    /// Number of parameters.
    pub params: u32,
    /// Number of states.
    pub states: u32,
}

impl Slots {
    /// Slot of state `i`.
    pub fn state(self, i: usize) -> u32 {
        self.params + i as u32
    }
    /// Slot of time.
    pub fn time(self) -> u32 {
        self.params + self.states
    }
    /// Slot of cos(w t) (w the forcing frequency, without the phase offset).
    pub fn cos(self) -> u32 {
        self.time() + 1
    }
    /// Slot of sin(w t).
    pub fn sin(self) -> u32 {
        self.time() + 2
    }
    /// Number of slots.
    pub fn count(self) -> u32 {
        self.time() + 3
    }
    /// Whether slot `k` changes per point (state, time, forcing) rather than per instance.
    pub fn varying(self, k: u32) -> bool {
        k >= self.params
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Param,
    Derived,
    State,
    Phase,
    Intermediate,
    Time,
}

impl Role {
    fn word(self) -> &'static str {
        match self {
            Role::Param => "a parameter",
            Role::Derived => "a derived quantity",
            Role::State => "a state",
            Role::Phase => "the forcing phase",
            Role::Intermediate => "an intermediate",
            Role::Time => "the time",
        }
    }
}

struct Symbol {
    role: Role,
    at: usize,
    node: Option<Id>,
}

struct Compiler<'s> {
    src: Source<'s>,
    g: Graph,
    syms: HashMap<String, Symbol>,
    /// The forcing phase symbol, if the model is forced.
    phase: Option<String>,
}

impl Compiler<'_> {
    fn declare(&mut self, n: &Name, role: Role) -> Result<(), Error> {
        if let Some(old) = self.syms.get(&n.name) {
            // Reported at the later of the two declarations in the file.
            let (first, first_role, second, second_role) = if old.at < n.at {
                (old.at, old.role, n.at, role)
            } else {
                (n.at, role, old.at, old.role)
            };
            return Err(self.src.error(
                second,
                format!(
                    "duplicate name '{}': this {} is already declared as {} at {}",
                    n.name,
                    second_role
                        .word()
                        .trim_start_matches("a ")
                        .trim_start_matches("an ")
                        .trim_start_matches("the "),
                    first_role.word(),
                    self.src.location(first)
                ),
            ));
        }
        self.syms.insert(
            n.name.clone(),
            Symbol {
                role,
                at: n.at,
                node: None,
            },
        );
        Ok(())
    }

    fn expr_error(&self, text: &Text, e: ExprError) -> Error {
        let symbol = if e.symbol.is_empty() {
            "end of expression".to_string()
        } else {
            format!("'{}'", e.symbol)
        };
        self.src.error(
            text.at + e.span.start,
            format!("{} (at {symbol} in \"{}\")", e.message, text.text),
        )
    }

    /// Parses, checks and builds `text`; `allowed` are the roles it may read, `place` names
    /// the section for messages, `condition` whether it must be a condition.
    fn build(
        &mut self,
        text: &Text,
        allowed: &[Role],
        place: &str,
        condition: bool,
    ) -> Result<Id, Error> {
        let ast = parse(&text.text).map_err(|e| self.expr_error(text, e))?;
        let ast = match &self.phase {
            Some(p) => rewrite_phase(&text.text, ast, p).map_err(|e| self.expr_error(text, e))?,
            None => ast,
        };
        let allowed_words: Vec<&str> = allowed.iter().map(|r| r.word()).collect();
        let src_text = text.text.clone();
        let syms = &self.syms;
        let mut resolve = |name: &str, span: &std::ops::Range<usize>| -> Result<Id, ExprError> {
            let err = |m: String| ExprError::at(&src_text, span.clone(), m);
            if name == COS || name == SIN {
                if !allowed.contains(&Role::Phase) {
                    return Err(err(format!("the forcing phase cannot appear in {place}")));
                }
                return Ok(syms[name].node.expect("set with the forcing"));
            }
            match syms.get(name) {
                None => Err(err(format!("unknown name '{name}'"))),
                Some(s) if !allowed.contains(&s.role) => Err(err(format!(
                    "'{name}' is {}; {place} may use only {}",
                    s.role.word(),
                    allowed_words.join(", ")
                ))),
                Some(s) => s.node.ok_or_else(|| {
                    err(format!(
                        "'{name}' is defined later; {place} may use only earlier ones"
                    ))
                }),
            }
        };
        self.g
            .lower(&text.text, &ast, condition, &mut resolve)
            .map_err(|e| self.expr_error(text, e))
    }

    fn set(&mut self, name: &str, node: Id) {
        self.syms.get_mut(name).expect("declared").node = Some(node);
    }
}

/// Replaces `cos(phase)` and `sin(phase)` by the internal names; any other use of the phase
/// is an error at its span.
fn rewrite_phase(text: &str, ast: Ast, phase: &str) -> Result<Ast, ExprError> {
    let Ast { kind, span } = ast;
    let is_phase = |a: &Ast| matches!(&a.kind, Kind::Var(n) if n == phase);
    let kind = match kind {
        Kind::Call(f @ (Func::Cos | Func::Sin), args) if is_phase(&args[0]) => {
            Kind::Var(if f == Func::Cos { COS } else { SIN }.to_string())
        }
        Kind::Var(n) if n == phase => {
            return Err(ExprError::at(
                text,
                span,
                format!(
                    "the forcing phase '{phase}' may appear only as cos({phase}) or sin({phase}) \
                     (so that GPU kernels can take it from a table)"
                ),
            ))
        }
        Kind::Neg(a) => Kind::Neg(Box::new(rewrite_phase(text, *a, phase)?)),
        Kind::Not(a) => Kind::Not(Box::new(rewrite_phase(text, *a, phase)?)),
        Kind::Bin(op, a, b) => Kind::Bin(
            op,
            Box::new(rewrite_phase(text, *a, phase)?),
            Box::new(rewrite_phase(text, *b, phase)?),
        ),
        Kind::Call(f, args) => Kind::Call(
            f,
            args.into_iter()
                .map(|a| rewrite_phase(text, a, phase))
                .collect::<Result<_, _>>()?,
        ),
        k => k,
    };
    Ok(Ast { kind, span })
}

/// Compiles a definition read from `src`.
///
/// # Errors
/// [`Error::Model`] at `file:line:col` naming the symbol: syntax errors, unknown names,
/// names used where their kind is not allowed or before their definition, duplicate names,
/// a state without a derivative (or a derivative of something that is not a state), a
/// misused forcing phase, an unknown state in `[divergence]`, an unknown parameter in `[stability]`.
pub fn compile(src: Source, def: Definition) -> Result<Model, Error> {
    compile_fixed(src, def, &[])
}

/// `model` compiled again with parameters `fixed` (index, value) as constants, folded into
/// every expression: the same parameters, states and outputs, values equal to the
/// original's at points with those parameter values (up to the sign of a zero), and less
/// work where a value switches a term off (a GPU kernel specialises on the parameters that
/// are zero in every instance).
pub fn specialize(model: &Model, fixed: &[(usize, f64)]) -> Result<Model, Error> {
    let src = Source {
        file: model.file(),
        text: "",
    };
    compile_fixed(src, model.definition().clone(), fixed)
}

/// [`compile`], with parameters `fixed` as constants.
fn compile_fixed(src: Source, def: Definition, fixed: &[(usize, f64)]) -> Result<Model, Error> {
    let mut c = Compiler {
        src,
        g: Graph::new(),
        syms: HashMap::new(),
        phase: def.forcing.as_ref().map(|f| f.phase.name.clone()),
    };
    if def.states.len() > MAX_STATES {
        return Err(src.error(
            def.states[MAX_STATES].name.at,
            format!("at most {MAX_STATES} state variables"),
        ));
    }
    let slots = Slots {
        params: def.params.len() as u32,
        states: def.states.len() as u32,
    };
    for (k, p) in def.params.iter().enumerate() {
        c.declare(&p.name, Role::Param)?;
        let id = match fixed.iter().find(|f| f.0 == k) {
            Some(&(_, v)) => c.g.num(v),
            None => c.g.input(k as u32),
        };
        c.set(&p.name.name, id);
    }
    for (i, s) in def.states.iter().enumerate() {
        c.declare(&s.name, Role::State)?;
        let id = c.g.input(slots.state(i));
        c.set(&s.name.name, id);
    }
    for d in &def.derived {
        c.declare(&d.name, Role::Derived)?;
    }
    if let Some(f) = &def.forcing {
        c.declare(&f.phase, Role::Phase)?;
    }
    for d in &def.intermediates {
        c.declare(&d.name, Role::Intermediate)?;
    }
    let t = c.g.input(slots.time());
    c.syms.insert(
        "t".into(),
        Symbol {
            role: Role::Time,
            at: 0,
            node: Some(t),
        },
    );
    let instance = [Role::Param, Role::Derived];
    let mut derived = Vec::new();
    for d in &def.derived {
        let id = c.build(&d.expr, &instance, "[derived]", false)?;
        c.set(&d.name.name, id);
        derived.push(id);
    }
    let mut frequency = c.g.num(0.0);
    if let Some(f) = &def.forcing {
        frequency = c.build(&f.frequency, &instance, "forcing.frequency", false)?;
        let (cw, sw) = (c.g.input(slots.cos()), c.g.input(slots.sin()));
        let (cos, sin) = match &f.offset {
            None => (cw, sw),
            Some(o) => {
                let off = c.build(o, &instance, "forcing.offset", false)?;
                let (co, so) = (
                    c.g.unary(crate::expr::Unary::Cos, off),
                    c.g.unary(crate::expr::Unary::Sin, off),
                );
                // cos(wt + o) = cos wt cos o - sin wt sin o; sin(wt + o) = sin wt cos o + cos wt sin o
                let (a, b) = (c.g.mul(cw, co), c.g.mul(sw, so));
                let (d, e) = (c.g.mul(sw, co), c.g.mul(cw, so));
                (c.g.sub(a, b), c.g.add(d, e))
            }
        };
        c.syms.insert(
            COS.into(),
            Symbol {
                role: Role::Phase,
                at: 0,
                node: Some(cos),
            },
        );
        c.syms.insert(
            SIN.into(),
            Symbol {
                role: Role::Phase,
                at: 0,
                node: Some(sin),
            },
        );
    }
    let point = [
        Role::Param,
        Role::Derived,
        Role::State,
        Role::Time,
        Role::Phase,
        Role::Intermediate,
    ];
    for d in &def.intermediates {
        let text = &d.expr;
        // An intermediate may be a condition: try a number first, then a condition.
        let id = match c.build(text, &point, "[intermediates]", false) {
            Ok(id) => id,
            Err(e) => c
                .build(text, &point, "[intermediates]", true)
                .map_err(|_| e)?,
        };
        c.set(&d.name.name, id);
    }
    let mut rhs = vec![None; def.states.len()];
    for r in &def.rhs {
        let Some(i) = def.states.iter().position(|s| s.name.name == r.name.name) else {
            return Err(src.error(
                r.name.at,
                format!("[rhs] entry '{}' is not a state variable", r.name.name),
            ));
        };
        rhs[i] = Some(c.build(&r.expr, &point, "[rhs]", false)?);
    }
    let mut rhs_ids = Vec::new();
    for (s, r) in def.states.iter().zip(&rhs) {
        match r {
            Some(id) => rhs_ids.push(*id),
            None => {
                return Err(src.error(
                    s.name.at,
                    format!(
                        "state '{}' has no derivative: add {} = \"...\" to [rhs]",
                        s.name.name, s.name.name
                    ),
                ))
            }
        }
    }
    let mut jac = Vec::new();
    for &r in &rhs_ids {
        for j in 0..def.states.len() {
            jac.push(c.g.diff(r, slots.state(j)));
        }
    }
    let observables = exprs(&mut c, &def.observables, &point, "[observables]", false)?;
    let events: Vec<Id> = def
        .events
        .iter()
        .map(|e| c.build(&e.when, &point, "an event condition", true))
        .collect::<Result<_, _>>()?;
    let mut extras = vec![frequency];
    extras.push(match &def.time {
        Some(tdef) => c.build(&tdef.scale, &instance, "time.scale", false)?,
        None => c.g.num(1.0),
    });
    let mut guess = vec![c.g.num(0.0); def.states.len()];
    for e in &def.equilibrium {
        let Some(i) = def.states.iter().position(|s| s.name.name == e.name.name) else {
            return Err(src.error(
                e.name.at,
                format!(
                    "[equilibrium] entry '{}' is not a state variable",
                    e.name.name
                ),
            ));
        };
        guess[i] = c.build(&e.expr, &instance, "[equilibrium]", false)?;
    }
    extras.extend(guess);
    let mut bounded = vec![def.divergence.states.is_empty(); def.states.len()];
    for n in &def.divergence.states {
        let Some(i) = def.states.iter().position(|s| s.name.name == n.name) else {
            return Err(src.error(
                n.at,
                format!("divergence.states: '{}' is not a state variable", n.name),
            ));
        };
        bounded[i] = true;
    }
    if let Some(h) = &def.hopf {
        if !def.params.iter().any(|p| p.name.name == h.name) {
            return Err(src.error(
                h.at,
                format!("stability.hopf: '{}' is not a parameter", h.name),
            ));
        }
    }
    let rhs_jac: Vec<Id> = rhs_ids.iter().chain(&jac).copied().collect();
    let tape = Tape::compile(
        &c.g,
        slots.count(),
        &|k| slots.varying(k),
        &[derived, rhs_ids, jac, rhs_jac, observables, events, extras],
    );
    Ok(Model::new(src.file, def, slots, tape, bounded))
}

/// Most state variables a model may declare.
pub const MAX_STATES: usize = 32;

fn exprs(
    c: &mut Compiler,
    defs: &[ExprDef],
    allowed: &[Role],
    place: &str,
    condition: bool,
) -> Result<Vec<Id>, Error> {
    defs.iter()
        .map(|d| c.build(&d.expr, allowed, place, condition))
        .collect()
}

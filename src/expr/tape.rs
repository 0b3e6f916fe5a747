//! A register tape compiled from a set of output expressions: straight-line instructions on
//! a flat register file, split into a per-instance prelude (everything that depends only on
//! the instance inputs, such as parameters) and one body per output group (what depends on
//! the point inputs, such as state and time). Shared subexpressions are computed once
//! (the graph is interned); nothing allocates while evaluating.
//!
//! Evaluation is generic over [`Value`]: `f64` for one point, `[f64; L]` for L points at once
//! (structure of arrays: each register holds L lanes, and each instruction is a plain loop
//! over them that LLVM vectorises).

use super::graph::{Cmp, Graph, Id, Node, Unary};

/// What an instruction computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    /// `-a`
    Neg,
    /// `a + b`
    Add,
    /// `a - b`
    Sub,
    /// `a * b`
    Mul,
    /// `a / b`
    Div,
    /// `a ^ b` (real exponent)
    Pow,
    /// `f(a)`
    Unary(Unary),
    /// `min(a, b)`
    Min,
    /// `max(a, b)`
    Max,
    /// `a op b` as 1 or 0
    Cmp(Cmp),
    /// `a && b` as 1 or 0
    And,
    /// `a || b` as 1 or 0
    Or,
    /// `!a` as 1 or 0
    Not,
    /// `a` where `c` (nonzero), else `b`
    Select,
}

impl Op {
    /// Whether the result is a condition (1 or 0).
    pub fn is_condition(self) -> bool {
        matches!(self, Op::Cmp(_) | Op::And | Op::Or | Op::Not)
    }
}

/// One instruction: `dst = op(a, b, c)` on registers (unused operands repeat `a`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Instr {
    /// The operation.
    pub op: Op,
    /// Register written.
    pub dst: u32,
    /// First operand (for `Select`: the condition).
    pub a: u32,
    /// Second operand.
    pub b: u32,
    /// Third operand (`Select` only).
    pub c: u32,
}

/// The instructions and outputs of one output group.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// Instructions that depend on the point inputs, in order.
    pub body: Vec<Instr>,
    /// Register of each output.
    pub outputs: Vec<u32>,
}

/// A compiled tape. Registers `0..inputs` hold the input slots; then the constants, the
/// prelude results and the body results.
#[derive(Debug, Clone, PartialEq)]
pub struct Tape {
    /// Number of input slots (registers `0..inputs`).
    pub inputs: u32,
    /// Which input slots vary per point (the others are per instance).
    pub varying: Vec<bool>,
    /// Constant registers and their values.
    pub constants: Vec<(u32, f64)>,
    /// Size of the register file.
    pub registers: u32,
    /// Per-instance instructions (read only instance inputs and constants).
    pub prelude: Vec<Instr>,
    /// Output groups, in the order given to [`Tape::compile`].
    pub groups: Vec<Group>,
}

/// A register value: one f64, or L lanes of them.
pub trait Value: Copy {
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// `f` lane by lane.
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// `f` lane by lane on two values.
    fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self;
    /// `f` lane by lane on three values.
    fn zip3(self, b: Self, c: Self, f: impl Fn(f64, f64, f64) -> f64) -> Self;
    /// The lanes.
    fn lanes(&self) -> &[f64];
}

impl Value for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> f64 {
        f(self)
    }
    #[inline(always)]
    fn zip(self, b: f64, f: impl Fn(f64, f64) -> f64) -> f64 {
        f(self, b)
    }
    #[inline(always)]
    fn zip3(self, b: f64, c: f64, f: impl Fn(f64, f64, f64) -> f64) -> f64 {
        f(self, b, c)
    }
    #[inline(always)]
    fn lanes(&self) -> &[f64] {
        std::slice::from_ref(self)
    }
}

impl<const L: usize> Value for [f64; L] {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        [x; L]
    }
    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut out = self;
        for v in &mut out {
            *v = f(*v);
        }
        out
    }
    #[inline(always)]
    fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut out = self;
        for l in 0..L {
            out[l] = f(self[l], b[l]);
        }
        out
    }
    #[inline(always)]
    fn zip3(self, b: Self, c: Self, f: impl Fn(f64, f64, f64) -> f64) -> Self {
        let mut out = self;
        for l in 0..L {
            out[l] = f(self[l], b[l], c[l]);
        }
        out
    }
    #[inline(always)]
    fn lanes(&self) -> &[f64] {
        self
    }
}

#[inline(always)]
fn truth(x: bool) -> f64 {
    if x {
        1.0
    } else {
        0.0
    }
}

impl Op {
    /// The value of the operation on `a`, `b` and `c` (operands it does not use are
    /// ignored), lane by lane: what the interpreter runs per instruction and the compiled
    /// kernels (`sweep::compiled`) call with a constant `self`.
    #[inline(always)]
    pub fn apply<V: Value>(self, a: V, b: V, c: V) -> V {
        match self {
            Op::Neg => a.map(|x| -x),
            Op::Add => a.zip(b, |x, y| x + y),
            Op::Sub => a.zip(b, |x, y| x - y),
            Op::Mul => a.zip(b, |x, y| x * y),
            Op::Div => a.zip(b, |x, y| x / y),
            Op::Pow => a.zip(b, f64::powf),
            Op::Unary(f) => a.map(|x| f.apply(x)),
            Op::Min => a.zip(b, f64::min),
            Op::Max => a.zip(b, f64::max),
            Op::Cmp(c) => a.zip(b, |x, y| truth(c.apply(x, y))),
            Op::And => a.zip(b, |x, y| truth(x != 0.0 && y != 0.0)),
            Op::Or => a.zip(b, |x, y| truth(x != 0.0 || y != 0.0)),
            Op::Not => a.map(|x| truth(x == 0.0)),
            Op::Select => a.zip3(b, c, |k, x, y| if k != 0.0 { x } else { y }),
        }
    }
}

#[inline(always)]
fn run<V: Value>(instrs: &[Instr], regs: &mut [V]) {
    for i in instrs {
        let (a, b) = (regs[i.a as usize], regs[i.b as usize]);
        let c = match i.op {
            Op::Select => regs[i.c as usize],
            _ => a,
        };
        regs[i.dst as usize] = i.op.apply(a, b, c);
    }
}

/// The body of one group specialised to the instance registers of a set of instances
/// ([`Tape::specialise`]): the same values with less work.
#[derive(Debug, Clone, PartialEq)]
pub struct Specialised {
    /// Instructions, in order.
    pub body: Vec<Instr>,
    /// Register of each output.
    pub outputs: Vec<u32>,
}

impl Specialised {
    /// Runs the body (after the point inputs were written); the outputs are then at the
    /// registers `outputs`.
    #[inline(always)]
    pub fn run<V: Value>(&self, regs: &mut [V]) {
        run(&self.body, regs);
    }
}

impl Tape {
    /// The body of `group` specialised to the instance registers in `regs` (after the
    /// prelude): instructions whose operands are all per instance are computed now (their
    /// results written into `regs`), `if(c, a, b)` with a condition of one truth in every
    /// lane becomes the chosen arm (the other arm's work goes), `a || b` and `a && b` with
    /// one operand of one truth in every lane are decided, and instructions no output needs
    /// are dropped. Every output keeps its value bit for bit: only work whose result is not
    /// used is skipped, and what is computed is computed by the same operations.
    pub fn specialise<V: Value>(&self, group: usize, regs: &mut [V]) -> Specialised {
        let n = self.registers as usize;
        let mut known = vec![false; n];
        for (k, &v) in self.varying.iter().enumerate() {
            known[k] = !v;
        }
        for &(r, _) in &self.constants {
            known[r as usize] = true;
        }
        for i in &self.prelude {
            known[i.dst as usize] = true;
        }
        let truth = |known: &[bool], regs: &[V], r: u32| -> Option<bool> {
            if !known[r as usize] {
                return None;
            }
            let lanes = regs[r as usize].lanes();
            let t = lanes[0] != 0.0;
            lanes.iter().all(|&x| (x != 0.0) == t).then_some(t)
        };
        let mut alias: Vec<u32> = (0..self.registers).collect();
        let mut body = Vec::new();
        for i in &self.groups[group].body {
            let ins = Instr {
                a: alias[i.a as usize],
                b: alias[i.b as usize],
                c: alias[i.c as usize],
                ..*i
            };
            let (ta, tb) = (truth(&known, regs, ins.a), truth(&known, regs, ins.b));
            let decided = match ins.op {
                Op::Select => {
                    if let Some(t) = ta {
                        alias[i.dst as usize] = if t { ins.b } else { ins.c };
                        continue;
                    }
                    None
                }
                Op::Or if ta == Some(true) || tb == Some(true) => Some(1.0),
                Op::And if ta == Some(false) || tb == Some(false) => Some(0.0),
                _ => None,
            };
            if let Some(v) = decided {
                regs[i.dst as usize] = V::splat(v);
                known[i.dst as usize] = true;
                continue;
            }
            let all_known = known[ins.a as usize]
                && known[ins.b as usize]
                && (ins.op != Op::Select || known[ins.c as usize]);
            if all_known {
                run(std::slice::from_ref(&ins), regs);
                known[i.dst as usize] = true;
                continue;
            }
            body.push(ins);
        }
        let outputs: Vec<u32> = self.groups[group]
            .outputs
            .iter()
            .map(|&r| alias[r as usize])
            .collect();
        let mut need = vec![false; n];
        for &o in &outputs {
            need[o as usize] = true;
        }
        let mut kept = Vec::with_capacity(body.len());
        for ins in body.into_iter().rev() {
            if need[ins.dst as usize] {
                need[ins.a as usize] = true;
                need[ins.b as usize] = true;
                need[ins.c as usize] = true;
                kept.push(ins);
            }
        }
        kept.reverse();
        Specialised {
            body: kept,
            outputs,
        }
    }

    /// Compiles `groups` of output nodes of `graph`, whose input slots are `0..inputs`;
    /// `varying(k)` says whether slot k changes per point (state, time) or per instance.
    pub fn compile(
        graph: &Graph,
        inputs: u32,
        varying: &dyn Fn(u32) -> bool,
        groups: &[Vec<Id>],
    ) -> Tape {
        // Post-order (topological) list of every node the outputs need.
        let mut order = Vec::new();
        let mut state = vec![0u8; graph.len()]; // 0 new, 1 open, 2 done
        for &root in groups.iter().flatten() {
            let mut stack = vec![(root, false)];
            while let Some((n, expanded)) = stack.pop() {
                if expanded {
                    state[n as usize] = 2;
                    order.push(n);
                    continue;
                }
                if state[n as usize] != 0 {
                    continue;
                }
                state[n as usize] = 1;
                stack.push((n, true));
                for a in graph.node(n).args().into_iter().rev() {
                    if state[a as usize] == 0 {
                        stack.push((a, false));
                    }
                }
            }
        }
        let mut varies = vec![false; graph.len()];
        let mut reg = vec![u32::MAX; graph.len()];
        let mut next = inputs;
        let mut constants = Vec::new();
        for &n in &order {
            let node = graph.node(n);
            varies[n as usize] = match node {
                Node::Input(k) => varying(k),
                _ => node.args().iter().any(|&a| varies[a as usize]),
            };
            reg[n as usize] = match node {
                Node::Input(k) => k,
                _ => {
                    next += 1;
                    next - 1
                }
            };
            if let Node::Const(bits) = node {
                constants.push((reg[n as usize], f64::from_bits(bits)));
            }
        }
        let instr = |n: Id| -> Option<Instr> {
            let r = |a: Id| reg[a as usize];
            let (op, args) = match graph.node(n) {
                Node::Const(_) | Node::Input(_) => return None,
                Node::Neg(a) => (Op::Neg, [a, a, a]),
                Node::Add(a, b) => (Op::Add, [a, b, a]),
                Node::Sub(a, b) => (Op::Sub, [a, b, a]),
                Node::Mul(a, b) => (Op::Mul, [a, b, a]),
                Node::Div(a, b) => (Op::Div, [a, b, a]),
                Node::Pow(a, b) => (Op::Pow, [a, b, a]),
                Node::Unary(f, a) => (Op::Unary(f), [a, a, a]),
                Node::Min(a, b) => (Op::Min, [a, b, a]),
                Node::Max(a, b) => (Op::Max, [a, b, a]),
                Node::Cmp(c, a, b) => (Op::Cmp(c), [a, b, a]),
                Node::And(a, b) => (Op::And, [a, b, a]),
                Node::Or(a, b) => (Op::Or, [a, b, a]),
                Node::Not(a) => (Op::Not, [a, a, a]),
                Node::Select(c, a, b) => (Op::Select, [c, a, b]),
            };
            Some(Instr {
                op,
                dst: r(n),
                a: r(args[0]),
                b: r(args[1]),
                c: r(args[2]),
            })
        };
        let prelude = order
            .iter()
            .filter(|&&n| !varies[n as usize])
            .filter_map(|&n| instr(n))
            .collect();
        let position: Vec<usize> = {
            let mut p = vec![usize::MAX; graph.len()];
            for (i, &n) in order.iter().enumerate() {
                p[n as usize] = i;
            }
            p
        };
        let groups = groups
            .iter()
            .map(|outs| {
                let mut mark = vec![false; graph.len()];
                let mut stack: Vec<Id> = outs.clone();
                let mut members = Vec::new();
                while let Some(n) = stack.pop() {
                    if !varies[n as usize] || std::mem::replace(&mut mark[n as usize], true) {
                        continue;
                    }
                    members.push(n);
                    stack.extend(graph.node(n).args());
                }
                members.sort_by_key(|&n| position[n as usize]);
                Group {
                    body: members.into_iter().filter_map(instr).collect(),
                    outputs: outs.iter().map(|&n| reg[n as usize]).collect(),
                }
            })
            .collect();
        Tape {
            inputs,
            varying: (0..inputs).map(varying).collect(),
            constants,
            registers: next.max(1),
            prelude,
            groups,
        }
    }

    /// A register file with the constants in place (inputs zero): allocate once, reuse.
    pub fn register_file<V: Value>(&self) -> Vec<V> {
        let mut regs = vec![V::splat(0.0); self.registers as usize];
        for &(r, x) in &self.constants {
            regs[r as usize] = V::splat(x);
        }
        regs
    }

    /// Runs the prelude (after the instance inputs were written into their registers).
    #[inline]
    pub fn run_prelude<V: Value>(&self, regs: &mut [V]) {
        run(&self.prelude, regs);
    }

    /// Runs the body of `group` (after the prelude and the point inputs); its outputs are
    /// then at the registers `groups[group].outputs`.
    #[inline]
    pub fn run<V: Value>(&self, group: usize, regs: &mut [V]) {
        run(&self.groups[group].body, regs);
    }

    /// Every register that a body or an output reads but that is not computed per point
    /// (instance inputs and prelude results, not constants), in increasing order: what a
    /// GPU kernel keeps per instance.
    pub fn instance_registers(&self) -> Vec<u32> {
        let is_const = |r: u32| self.constants.iter().any(|&(c, _)| c == r);
        let body_dst: std::collections::HashSet<u32> = self
            .groups
            .iter()
            .flat_map(|g| g.body.iter().map(|i| i.dst))
            .collect();
        let mut regs: Vec<u32> = self
            .groups
            .iter()
            .flat_map(|g| {
                g.body
                    .iter()
                    .flat_map(|i| [i.a, i.b, i.c])
                    .chain(g.outputs.iter().copied())
            })
            .filter(|&r| !body_dst.contains(&r) && !is_const(r))
            .filter(|&r| r >= self.inputs || !self.varying[r as usize])
            .collect();
        regs.sort_unstable();
        regs.dedup();
        regs
    }

    /// Number of instructions: prelude and every body.
    pub fn len(&self) -> usize {
        self.prelude.len() + self.groups.iter().map(|g| g.body.len()).sum::<usize>()
    }

    /// Whether the tape has no instructions.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

//! Expressions as one shared, interned graph: every node exists once (structurally equal
//! subexpressions are the same node, which is common-subexpression elimination for free),
//! and the constructors simplify as they build (constant folding, `x*0`, `x*1`, `x+0`,
//! integer powers as multiplications), so that derivatives stay small.

use super::ast::{Ast, BinOp, Func, Kind, Span};
use super::parse::ExprError;
use std::collections::HashMap;

/// Index of a node in a [`Graph`].
pub type Id = u32;

/// One-argument functions of a node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unary {
    /// Square root.
    Sqrt,
    /// Absolute value.
    Abs,
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Log,
    /// Hyperbolic tangent.
    Tanh,
}

impl Unary {
    /// The f64 value (Rust's std).
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Unary::Sqrt => x.sqrt(),
            Unary::Abs => x.abs(),
            Unary::Sin => x.sin(),
            Unary::Cos => x.cos(),
            Unary::Exp => x.exp(),
            Unary::Log => x.ln(),
            Unary::Tanh => x.tanh(),
        }
    }

    /// Name as written in expressions (and in WGSL).
    pub fn name(self) -> &'static str {
        match self {
            Unary::Sqrt => "sqrt",
            Unary::Abs => "abs",
            Unary::Sin => "sin",
            Unary::Cos => "cos",
            Unary::Exp => "exp",
            Unary::Log => "log",
            Unary::Tanh => "tanh",
        }
    }

    /// Whether this is a transcendental function (no exact f64 built-in on every GPU).
    pub fn is_transcendental(self) -> bool {
        !matches!(self, Unary::Sqrt | Unary::Abs)
    }
}

/// Comparisons.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Cmp {
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `==`
    Eq,
    /// `!=`
    Ne,
}

impl Cmp {
    /// The comparison of two f64 (false whenever one is NaN, except `!=`).
    pub fn apply(self, a: f64, b: f64) -> bool {
        match self {
            Cmp::Lt => a < b,
            Cmp::Le => a <= b,
            Cmp::Eq => a == b,
            Cmp::Ne => a != b,
        }
    }

    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            Cmp::Lt => "<",
            Cmp::Le => "<=",
            Cmp::Eq => "==",
            Cmp::Ne => "!=",
        }
    }
}

/// A node: a constant, an input slot or an operation on earlier nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Node {
    /// A number (its bits, so that nodes hash).
    Const(u64),
    /// Input slot k (a parameter, a state variable, time, ...: the caller decides).
    Input(u32),
    /// `-a`
    Neg(Id),
    /// `a + b`
    Add(Id, Id),
    /// `a - b`
    Sub(Id, Id),
    /// `a * b`
    Mul(Id, Id),
    /// `a / b`
    Div(Id, Id),
    /// `a ^ b` with a real exponent.
    Pow(Id, Id),
    /// `f(a)`
    Unary(Unary, Id),
    /// `min(a, b)`
    Min(Id, Id),
    /// `max(a, b)`
    Max(Id, Id),
    /// Condition `a op b`.
    Cmp(Cmp, Id, Id),
    /// Condition `a && b`.
    And(Id, Id),
    /// Condition `a || b`.
    Or(Id, Id),
    /// Condition `!a`.
    Not(Id),
    /// `if(c, a, b)`
    Select(Id, Id, Id),
}

impl Node {
    /// Whether the node is a condition (true/false) rather than a number.
    pub fn is_condition(&self) -> bool {
        matches!(
            self,
            Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(_)
        )
    }

    /// The nodes this one reads.
    pub fn args(&self) -> Vec<Id> {
        match *self {
            Node::Const(_) | Node::Input(_) => vec![],
            Node::Neg(a) | Node::Unary(_, a) | Node::Not(a) => vec![a],
            Node::Add(a, b)
            | Node::Sub(a, b)
            | Node::Mul(a, b)
            | Node::Div(a, b)
            | Node::Pow(a, b)
            | Node::Min(a, b)
            | Node::Max(a, b)
            | Node::Cmp(_, a, b)
            | Node::And(a, b)
            | Node::Or(a, b) => vec![a, b],
            Node::Select(c, a, b) => vec![c, a, b],
        }
    }
}

/// Largest integer exponent that `^` turns into multiplications.
pub const MAX_INT_POWER: i32 = 64;

/// The interned expression graph.
#[derive(Debug, Clone, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    derivatives: HashMap<(Id, u32), Id>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Graph {
        Graph::default()
    }

    /// The node `id`.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id as usize]
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the graph has no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The value of `id` if it is a constant.
    pub fn constant(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = self.nodes.len() as Id;
        self.nodes.push(n);
        self.index.insert(n, id);
        id
    }

    /// The constant `x` (-0 becomes 0, so that `x*0` and `0` are one node).
    pub fn num(&mut self, x: f64) -> Id {
        let x = if x == 0.0 { 0.0 } else { x };
        self.intern(Node::Const(x.to_bits()))
    }

    /// Input slot `k`.
    pub fn input(&mut self, k: u32) -> Id {
        self.intern(Node::Input(k))
    }

    fn is(&self, id: Id, x: f64) -> bool {
        self.constant(id) == Some(x)
    }

    /// `-a`
    pub fn neg(&mut self, a: Id) -> Id {
        if let Some(x) = self.constant(a) {
            return self.num(-x);
        }
        if let Node::Neg(inner) = self.node(a) {
            return inner;
        }
        self.intern(Node::Neg(a))
    }

    /// `a + b`
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x + y);
        }
        if self.is(a, 0.0) {
            return b;
        }
        if self.is(b, 0.0) {
            return a;
        }
        if let Node::Neg(nb) = self.node(b) {
            return self.sub(a, nb);
        }
        self.intern(Node::Add(a.min(b), a.max(b)))
    }

    /// `a - b`
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x - y);
        }
        if self.is(a, 0.0) {
            return self.neg(b);
        }
        if self.is(b, 0.0) {
            return a;
        }
        if let Node::Neg(nb) = self.node(b) {
            return self.add(a, nb);
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x * y);
        }
        for (k, other) in [(a, b), (b, a)] {
            if self.is(k, 0.0) {
                return self.num(0.0);
            }
            if self.is(k, 1.0) {
                return other;
            }
            if self.is(k, -1.0) {
                return self.neg(other);
            }
        }
        self.intern(Node::Mul(a.min(b), a.max(b)))
    }

    /// `a / b`
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x / y);
        }
        if self.is(a, 0.0) {
            return self.num(0.0);
        }
        if self.is(b, 1.0) {
            return a;
        }
        self.intern(Node::Div(a, b))
    }

    /// `a ^ b`: an integer constant exponent up to [`MAX_INT_POWER`] in size becomes
    /// multiplications (square and multiply; a negative one a reciprocal), others `Pow`.
    pub fn pow(&mut self, a: Id, b: Id) -> Id {
        if let Some(y) = self.constant(b) {
            if y.fract() == 0.0 && y.abs() <= MAX_INT_POWER as f64 {
                let n = y as i32;
                let p = self.powi(a, n.unsigned_abs());
                let one = self.num(1.0);
                return if n < 0 { self.div(one, p) } else { p };
            }
        }
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x.powf(y));
        }
        self.intern(Node::Pow(a, b))
    }

    fn powi(&mut self, a: Id, n: u32) -> Id {
        match n {
            0 => self.num(1.0),
            1 => a,
            _ => {
                let half = self.powi(a, n / 2);
                let sq = self.mul(half, half);
                if n % 2 == 1 {
                    self.mul(sq, a)
                } else {
                    sq
                }
            }
        }
    }

    /// `f(a)`
    pub fn unary(&mut self, f: Unary, a: Id) -> Id {
        if let Some(x) = self.constant(a) {
            return self.num(f.apply(x));
        }
        self.intern(Node::Unary(f, a))
    }

    /// `min(a, b)`
    pub fn min(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x.min(y));
        }
        if a == b {
            return a;
        }
        self.intern(Node::Min(a, b))
    }

    /// `max(a, b)`
    pub fn max(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.constant(a), self.constant(b)) {
            return self.num(x.max(y));
        }
        if a == b {
            return a;
        }
        self.intern(Node::Max(a, b))
    }

    /// The value of condition `c` when it does not depend on any input (comparisons of
    /// constants, and what `!`, `&&`, `||` make of them).
    fn truth(&self, c: Id) -> Option<bool> {
        match self.node(c) {
            Node::Cmp(op, a, b) => Some(op.apply(self.constant(a)?, self.constant(b)?)),
            Node::Not(a) => self.truth(a).map(|x| !x),
            _ => None,
        }
    }

    /// The condition `a op b` (`>` and `>=` are stored with swapped operands).
    pub fn cmp(&mut self, op: Cmp, a: Id, b: Id) -> Id {
        self.intern(Node::Cmp(op, a, b))
    }

    /// `a && b` (an operand of known value decides or drops out).
    pub fn and(&mut self, a: Id, b: Id) -> Id {
        for (k, other) in [(a, b), (b, a)] {
            match self.truth(k) {
                Some(true) => return other,
                Some(false) => return k,
                None => {}
            }
        }
        self.intern(Node::And(a, b))
    }

    /// `a || b` (an operand of known value decides or drops out).
    pub fn or(&mut self, a: Id, b: Id) -> Id {
        for (k, other) in [(a, b), (b, a)] {
            match self.truth(k) {
                Some(true) => return k,
                Some(false) => return other,
                None => {}
            }
        }
        self.intern(Node::Or(a, b))
    }

    /// `!a`
    pub fn not(&mut self, a: Id) -> Id {
        if let Node::Not(inner) = self.node(a) {
            return inner;
        }
        self.intern(Node::Not(a))
    }

    /// `if(c, a, b)` (one branch when both are the same node or `c` has a known value).
    pub fn select(&mut self, c: Id, a: Id, b: Id) -> Id {
        match self.truth(c) {
            Some(true) => return a,
            Some(false) => return b,
            None => {}
        }
        if a == b {
            return a;
        }
        self.intern(Node::Select(c, a, b))
    }

    /// Builds the nodes of `ast` (parsed from `text`); `resolve` maps each name to a node
    /// (an input, or an already built expression such as a derived quantity). `pi` is the
    /// constant. `condition` says whether the whole expression must be a condition.
    ///
    /// # Errors
    /// What `resolve` returns for a name, or a condition used as a number (and the reverse).
    pub fn lower(
        &mut self,
        text: &str,
        ast: &Ast,
        condition: bool,
        resolve: &mut dyn FnMut(&str, &Span) -> Result<Id, ExprError>,
    ) -> Result<Id, ExprError> {
        let id = match &ast.kind {
            Kind::Num(x) => self.num(*x),
            Kind::Var(n) if n == "pi" => self.num(std::f64::consts::PI),
            Kind::Var(n) => resolve(n, &ast.span)?,
            Kind::Neg(a) => {
                let a = self.lower(text, a, false, resolve)?;
                self.neg(a)
            }
            Kind::Not(a) => {
                let a = self.lower(text, a, true, resolve)?;
                self.not(a)
            }
            Kind::Bin(op, l, r) => {
                let logic = matches!(op, BinOp::And | BinOp::Or);
                let a = self.lower(text, l, logic, resolve)?;
                let b = self.lower(text, r, logic, resolve)?;
                match op {
                    BinOp::Or => self.or(a, b),
                    BinOp::And => self.and(a, b),
                    BinOp::Lt => self.cmp(Cmp::Lt, a, b),
                    BinOp::Le => self.cmp(Cmp::Le, a, b),
                    BinOp::Gt => self.cmp(Cmp::Lt, b, a),
                    BinOp::Ge => self.cmp(Cmp::Le, b, a),
                    BinOp::Eq => self.cmp(Cmp::Eq, a, b),
                    BinOp::Ne => self.cmp(Cmp::Ne, a, b),
                    BinOp::Add => self.add(a, b),
                    BinOp::Sub => self.sub(a, b),
                    BinOp::Mul => self.mul(a, b),
                    BinOp::Div => self.div(a, b),
                    BinOp::Pow => self.pow(a, b),
                }
            }
            Kind::Call(f, args) => {
                let mut arg =
                    |k: usize, cond: bool, g: &mut Graph| g.lower(text, &args[k], cond, resolve);
                match f {
                    Func::If => {
                        let c = arg(0, true, self)?;
                        let a = arg(1, false, self)?;
                        let b = arg(2, false, self)?;
                        self.select(c, a, b)
                    }
                    Func::Min => {
                        let (a, b) = (arg(0, false, self)?, arg(1, false, self)?);
                        self.min(a, b)
                    }
                    Func::Max => {
                        let (a, b) = (arg(0, false, self)?, arg(1, false, self)?);
                        self.max(a, b)
                    }
                    _ => {
                        let a = arg(0, false, self)?;
                        let u = match f {
                            Func::Sqrt => Unary::Sqrt,
                            Func::Abs => Unary::Abs,
                            Func::Sin => Unary::Sin,
                            Func::Cos => Unary::Cos,
                            Func::Exp => Unary::Exp,
                            Func::Log => Unary::Log,
                            _ => Unary::Tanh,
                        };
                        self.unary(u, a)
                    }
                }
            }
        };
        let is_cond = self.node(id).is_condition();
        if is_cond != condition {
            let message = if condition {
                "expected a condition (a comparison such as x > 0), found a number"
            } else {
                "expected a number, found a condition; use if(condition, a, b)"
            };
            return Err(ExprError::at(text, ast.span.clone(), message));
        }
        Ok(id)
    }

    /// The partial derivative of `id` with respect to input slot `k`, exact and symbolic:
    /// piecewise through `if`, `min`, `max` and `abs` (the branch that the value takes; at
    /// a tie `min`/`max` take the second argument's, `abs` at 0 that of `+x`). Memoised.
    pub fn diff(&mut self, id: Id, k: u32) -> Id {
        if let Some(&d) = self.derivatives.get(&(id, k)) {
            return d;
        }
        let zero = self.num(0.0);
        let d = match self.node(id) {
            Node::Const(_) => zero,
            Node::Input(j) => self.num(if j == k { 1.0 } else { 0.0 }),
            Node::Cmp(..) | Node::And(..) | Node::Or(..) | Node::Not(_) => zero,
            Node::Neg(a) => {
                let da = self.diff(a, k);
                self.neg(da)
            }
            Node::Add(a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                self.add(da, db)
            }
            Node::Sub(a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                self.sub(da, db)
            }
            Node::Mul(a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                let (x, y) = (self.mul(da, b), self.mul(a, db));
                self.add(x, y)
            }
            Node::Div(a, b) => {
                // (da - (a/b) db) / b
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                let q = self.mul(id, db);
                let num = self.sub(da, q);
                self.div(num, b)
            }
            Node::Pow(a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                // b a^(b-1) da + a^b log(a) db
                let one = self.num(1.0);
                let bm1 = self.sub(b, one);
                let p = self.pow(a, bm1);
                let t1 = self.mul(b, p);
                let t1 = self.mul(t1, da);
                let t2 = if self.is(db, 0.0) {
                    zero
                } else {
                    let l = self.unary(Unary::Log, a);
                    let t = self.mul(id, l);
                    self.mul(t, db)
                };
                self.add(t1, t2)
            }
            Node::Unary(f, a) => {
                let da = self.diff(a, k);
                if self.is(da, 0.0) {
                    zero
                } else {
                    let outer = match f {
                        Unary::Sqrt => {
                            let two = self.num(2.0);
                            let den = self.mul(two, id);
                            let one = self.num(1.0);
                            self.div(one, den)
                        }
                        Unary::Abs => {
                            let (one, m1) = (self.num(1.0), self.num(-1.0));
                            let neg = self.cmp(Cmp::Lt, a, zero);
                            self.select(neg, m1, one)
                        }
                        Unary::Sin => self.unary(Unary::Cos, a),
                        Unary::Cos => {
                            let s = self.unary(Unary::Sin, a);
                            self.neg(s)
                        }
                        Unary::Exp => id,
                        Unary::Log => {
                            let one = self.num(1.0);
                            self.div(one, a)
                        }
                        Unary::Tanh => {
                            let one = self.num(1.0);
                            let sq = self.mul(id, id);
                            self.sub(one, sq)
                        }
                    };
                    self.mul(outer, da)
                }
            }
            Node::Min(a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                let c = self.cmp(Cmp::Lt, a, b);
                self.select(c, da, db)
            }
            Node::Max(a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                let c = self.cmp(Cmp::Lt, b, a);
                self.select(c, da, db)
            }
            Node::Select(c, a, b) => {
                let (da, db) = (self.diff(a, k), self.diff(b, k));
                self.select(c, da, db)
            }
        };
        self.derivatives.insert((id, k), d);
        d
    }

    /// Evaluates `id` directly (recursion over the graph, no tape) with inputs `x`.
    pub fn eval(&self, id: Id, x: &[f64]) -> f64 {
        let b = |c: bool| if c { 1.0 } else { 0.0 };
        let e = |a: Id| self.eval(a, x);
        match self.node(id) {
            Node::Const(bits) => f64::from_bits(bits),
            Node::Input(k) => x[k as usize],
            Node::Neg(a) => -e(a),
            Node::Add(a, c) => e(a) + e(c),
            Node::Sub(a, c) => e(a) - e(c),
            Node::Mul(a, c) => e(a) * e(c),
            Node::Div(a, c) => e(a) / e(c),
            Node::Pow(a, c) => e(a).powf(e(c)),
            Node::Unary(f, a) => f.apply(e(a)),
            Node::Min(a, c) => e(a).min(e(c)),
            Node::Max(a, c) => e(a).max(e(c)),
            Node::Cmp(op, a, c) => b(op.apply(e(a), e(c))),
            Node::And(a, c) => b(e(a) != 0.0 && e(c) != 0.0),
            Node::Or(a, c) => b(e(a) != 0.0 || e(c) != 0.0),
            Node::Not(a) => b(e(a) == 0.0),
            Node::Select(c, a, d) => {
                if e(c) != 0.0 {
                    e(a)
                } else {
                    e(d)
                }
            }
        }
    }
}

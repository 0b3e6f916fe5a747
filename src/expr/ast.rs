//! The parsed form of one expression: a tree whose nodes keep their byte span in the source
//! text (for error messages), and its direct evaluation (the reference the compiled forms are
//! tested against).

use std::fmt;
use std::ops::Range;

/// Byte range of a node inside the expression text.
pub type Span = Range<usize>;

/// Binary operators, loosest binding first in the grammar (see [`super::parse`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    /// `||`
    Or,
    /// `&&`
    And,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `==`
    Eq,
    /// `!=`
    Ne,
    /// `+`
    Add,
    /// `-`
    Sub,
    /// `*`
    Mul,
    /// `/`
    Div,
    /// `^` (integer exponents become multiplications when compiled)
    Pow,
}

impl BinOp {
    /// The operator as written.
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Or => "||",
            BinOp::And => "&&",
            BinOp::Lt => "<",
            BinOp::Le => "<=",
            BinOp::Gt => ">",
            BinOp::Ge => ">=",
            BinOp::Eq => "==",
            BinOp::Ne => "!=",
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
        }
    }

    /// Whether the operator yields a condition (comparison or logic) rather than a number.
    pub fn is_condition(self) -> bool {
        !matches!(
            self,
            BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div | BinOp::Pow
        )
    }
}

/// The built-in functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Func {
    /// Square root.
    Sqrt,
    /// Absolute value.
    Abs,
    /// Smaller of two.
    Min,
    /// Larger of two.
    Max,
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
    /// `if(cond, a, b)`: `a` where `cond` holds, else `b`.
    If,
}

impl Func {
    /// Every function, for error messages listing them.
    pub const ALL: [Func; 10] = [
        Func::Sqrt,
        Func::Abs,
        Func::Min,
        Func::Max,
        Func::Sin,
        Func::Cos,
        Func::Exp,
        Func::Log,
        Func::Tanh,
        Func::If,
    ];

    /// Name as written.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Min => "min",
            Func::Max => "max",
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Exp => "exp",
            Func::Log => "log",
            Func::Tanh => "tanh",
            Func::If => "if",
        }
    }

    /// The function named `name`, if any.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Number of arguments.
    pub fn arity(self) -> usize {
        match self {
            Func::Min | Func::Max => 2,
            Func::If => 3,
            _ => 1,
        }
    }
}

/// What a node is.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    /// A literal number.
    Num(f64),
    /// A name: a variable, parameter, derived quantity or the constant `pi`.
    Var(String),
    /// `-a`
    Neg(Box<Ast>),
    /// `!a`
    Not(Box<Ast>),
    /// `a op b`
    Bin(BinOp, Box<Ast>, Box<Ast>),
    /// `f(args)` with the arity already checked.
    Call(Func, Vec<Ast>),
}

/// One node of a parsed expression with its span.
#[derive(Debug, Clone, PartialEq)]
pub struct Ast {
    /// What it is.
    pub kind: Kind,
    /// Where it is in the source text.
    pub span: Span,
}

impl Ast {
    /// Every variable name with its span, in source order.
    pub fn names(&self) -> Vec<(&str, Span)> {
        let mut out = Vec::new();
        self.visit(&mut |a| {
            if let Kind::Var(n) = &a.kind {
                out.push((n.as_str(), a.span.clone()));
            }
        });
        out
    }

    /// Calls `f` on every node, parents before children.
    pub fn visit<'a>(&'a self, f: &mut impl FnMut(&'a Ast)) {
        f(self);
        match &self.kind {
            Kind::Num(_) | Kind::Var(_) => {}
            Kind::Neg(a) | Kind::Not(a) => a.visit(f),
            Kind::Bin(_, a, b) => {
                a.visit(f);
                b.visit(f);
            }
            Kind::Call(_, args) => args.iter().for_each(|a| a.visit(f)),
        }
    }

    /// Direct evaluation with f64 arithmetic; conditions are 1 (true) or 0 (false), names
    /// resolve through `var` (`pi` included only if `var` knows it). The reference the
    /// compiled tape is tested against.
    pub fn eval(&self, var: &impl Fn(&str) -> f64) -> f64 {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        match &self.kind {
            Kind::Num(x) => *x,
            Kind::Var(n) => var(n),
            Kind::Neg(a) => -a.eval(var),
            Kind::Not(a) => b(a.eval(var) == 0.0),
            Kind::Bin(op, l, r) => {
                let (x, y) = (l.eval(var), r.eval(var));
                match op {
                    BinOp::Or => b(x != 0.0 || y != 0.0),
                    BinOp::And => b(x != 0.0 && y != 0.0),
                    BinOp::Lt => b(x < y),
                    BinOp::Le => b(x <= y),
                    BinOp::Gt => b(x > y),
                    BinOp::Ge => b(x >= y),
                    BinOp::Eq => b(x == y),
                    BinOp::Ne => b(x != y),
                    BinOp::Add => x + y,
                    BinOp::Sub => x - y,
                    BinOp::Mul => x * y,
                    BinOp::Div => x / y,
                    BinOp::Pow => x.powf(y),
                }
            }
            Kind::Call(f, args) => {
                let a = |k: usize| args[k].eval(var);
                match f {
                    Func::Sqrt => a(0).sqrt(),
                    Func::Abs => a(0).abs(),
                    Func::Min => a(0).min(a(1)),
                    Func::Max => a(0).max(a(1)),
                    Func::Sin => a(0).sin(),
                    Func::Cos => a(0).cos(),
                    Func::Exp => a(0).exp(),
                    Func::Log => a(0).ln(),
                    Func::Tanh => a(0).tanh(),
                    Func::If => {
                        if a(0) != 0.0 {
                            a(1)
                        } else {
                            a(2)
                        }
                    }
                }
            }
        }
    }
}

impl fmt::Display for Ast {
    /// Fully parenthesised text that parses back to the same tree.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            Kind::Num(x) => write!(f, "{x:?}"),
            Kind::Var(n) => f.write_str(n),
            Kind::Neg(a) => write!(f, "(-{a})"),
            Kind::Not(a) => write!(f, "(!{a})"),
            Kind::Bin(op, a, b) => write!(f, "({a} {} {b})", op.symbol()),
            Kind::Call(func, args) => {
                write!(f, "{}(", func.name())?;
                for (k, a) in args.iter().enumerate() {
                    if k > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

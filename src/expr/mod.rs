//! The expression language, independent of any model: parse text into a tree with spans
//! ([`parse()`]), build an interned, simplifying graph from it ([`Graph`]), differentiate
//! symbolically ([`Graph::diff`]), compile output sets into a register tape with a
//! per-instance prelude ([`Tape`]), evaluate it on the CPU for one point or for lanes of
//! points, and emit it as WGSL ([`wgsl`]).

mod ast;
mod graph;
mod parse;
mod tape;
pub mod wgsl;

pub use ast::{Ast, BinOp, Func, Kind, Span};
pub use graph::{Cmp, Graph, Id, Node, Unary, MAX_INT_POWER};
pub use parse::{parse, ExprError};
pub use tape::{Group, Instr, Op, Specialised, Tape, Value};

//! Right-hand sides of the bundled models compiled to straight-line Rust at build time
//! (`build.rs` runs the model compiler on `models/*.toml`): each tape instruction becomes
//! one `let` of [`Op::apply`] on lane values, so that the values stay in vector registers
//! instead of going through the register file. A lane group uses a kernel only when its own
//! specialised body ([`crate::expr::Tape::specialise`]) is the kernel's body instruction for
//! instruction, or else is the model's general body ([`find`]): the same operations in the
//! same order, so the results are the tape's bit for bit. Other models (user files) run on
//! the tape.

use crate::expr::{Cmp, Group, Instr, Op, Specialised, Unary, Value};

/// A compiled right-hand side: `dy = f(g, t, y, trig)` with `g` the lane group's register
/// file (instance inputs, constants, prelude and specialised results), `y` the states and
/// `trig` the forcing's (cos, sin).
pub trait Kernel {
    /// Writes the derivatives of state `y` at time `t` into `dy`.
    fn rhs<V: Value>(g: &[V], t: V, y: &[V], trig: [f64; 2], dy: &mut [V]);
}

/// What runs with a kernel type chosen at run time ([`visit`]).
pub trait Visitor {
    /// The result.
    type Output;
    /// Runs with kernel `K`.
    fn visit<K: Kernel>(self) -> Self::Output;
}

/// One compiled kernel's description (of a right-hand side, or of one with its tangent:
/// `sweep::lanes::tangent::compiled`).
#[derive(Debug)]
pub struct Compiled {
    /// The bundled model it was compiled from.
    pub model: &'static str,
    /// Whether the body is specialised at the model's defaults (else the general body).
    pub specialised: bool,
    /// Registers the body reads (the register file must hold at least these).
    pub registers: u32,
    /// State variables.
    pub states: u32,
    /// The body it transcribes.
    pub body: &'static [Instr],
    /// Register of each output.
    pub outputs: &'static [u32],
    /// The constant registers it reads as literals, with their values' bits.
    pub literals: &'static [(u32, u64)],
}

// Every kernel type, `KERNELS` and `visit`: the build script's output.
include!(concat!(env!("OUT_DIR"), "/compiled_models.rs"));

/// The kernel of `kernels` for a body whose specialised form is `body` and whose general
/// form is `general` (a model with `states` states), given the lane group's register file
/// `regs`: the kernel of `body` itself, else that of `general` (which computes the same
/// values with the work the specialisation skips), else none; a kernel qualifies only
/// where `regs` holds the constants it reads as literals.
pub fn find_in<V: Value>(
    kernels: &[Compiled],
    body: &Specialised,
    general: &Group,
    states: usize,
    regs: &[V],
) -> Option<usize> {
    let holds = |&(r, bits): &(u32, u64)| {
        regs.get(r as usize)
            .is_some_and(|v| v.lanes().iter().all(|x| x.to_bits() == bits))
    };
    let of = |code: &[Instr], outputs: &[u32]| {
        kernels.iter().position(|k| {
            k.states as usize == states
                && k.registers as usize <= regs.len()
                && k.body == code
                && k.outputs == outputs
                && k.literals.iter().all(holds)
        })
    };
    of(&body.body, &body.outputs).or_else(|| of(&general.body, &general.outputs))
}

/// [`find_in`] the orbit kernels [`KERNELS`].
pub fn find<V: Value>(
    rhs: &Specialised,
    general: &Group,
    states: usize,
    regs: &[V],
) -> Option<usize> {
    find_in(KERNELS, rhs, general, states, regs)
}

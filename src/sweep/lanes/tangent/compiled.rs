//! Right-hand sides with their tangent, of the bundled models, compiled to straight-line
//! Rust at build time (`build.rs`, `tangent_source`): tape group `G_RHS_JACOBIAN` (the
//! derivatives and the exact Jacobian from their shared code) with the product J(x) y
//! written out, so that neither the Jacobian nor the intermediate values go through
//! memory. As for the orbit kernels ([`crate::sweep::lanes::compiled`]), a lane group uses a
//! kernel only when its own specialised body is the kernel's instruction for instruction
//! (or else the model's general body is), and only when its register file holds the
//! constants that the kernel reads as literals ([`find`]): the results are then those of
//! the tape and of `analysis::tangent` bit for bit.

// Each kernel is a [`Kernel`] of the extended system: `dy[..n] = f(g, t, y[..n], trig)` and
// `dy[n..] = J(t, y[..n]) y[n..]`, chosen at run time by [`visit`] as the orbit kernels are.
use crate::expr::{Cmp, Group, Instr, Op, Specialised, Unary, Value};
use crate::sweep::lanes::compiled::{Kernel, Visitor};

/// One compiled tangent kernel's description.
#[derive(Debug)]
pub struct CompiledTangent {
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
    /// Register of each derivative, then of each Jacobian entry (row-major).
    pub outputs: &'static [u32],
    /// The constant registers it reads as literals, with their values' bits.
    pub literals: &'static [(u32, u64)],
}

// Every kernel type, `TANGENT_KERNELS` and `visit`: the build script's output.
include!(concat!(env!("OUT_DIR"), "/compiled_tangents.rs"));

/// The kernel for a right-hand side with Jacobian whose specialised body is `body` and
/// whose general body is `general` (a model with `states` states), given the lane group's
/// register file `regs`: the kernel of `body` itself, else that of `general`, else none.
pub fn find<V: Value>(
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
        TANGENT_KERNELS.iter().position(|k| {
            k.states as usize == states
                && k.registers as usize <= regs.len()
                && k.body == code
                && k.outputs == outputs
                && k.literals.iter().all(holds)
        })
    };
    of(&body.body, &body.outputs).or_else(|| of(&general.body, &general.outputs))
}

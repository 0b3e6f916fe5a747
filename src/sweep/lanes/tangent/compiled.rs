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
use crate::sweep::lanes::compiled::{find_in, Compiled, Kernel, Visitor};

// Every kernel type, `TANGENT_KERNELS` and `visit`: the build script's output.
include!(concat!(env!("OUT_DIR"), "/compiled_tangents.rs"));

/// [`find_in`] the tangent kernels [`TANGENT_KERNELS`] (outputs: the derivatives, then the
/// Jacobian row-major).
pub fn find<V: Value>(
    body: &Specialised,
    general: &Group,
    states: usize,
    regs: &[V],
) -> Option<usize> {
    find_in(TANGENT_KERNELS, body, general, states, regs)
}

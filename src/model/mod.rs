//! Models. The hand-written 2-DOF EMS maglev suspension (SI parameters, derived
//! quantities, normalised right-hand side and inputs, docs/maglev.md) that the analyses use
//! today, and models as data: the model file format ([`definition`]), its compiler
//! ([`compile`]) to a [`Model`] with a CPU [`Evaluator`] and generated WGSL, and the bundled
//! model files (`models/*.toml`).

mod bundled;
pub mod compile;
pub mod definition;
mod derived;
mod generic;
mod input;
mod jacobian;
mod maglev;
mod params;
mod wgsl;

pub use bundled::{bundled, from_toml, load, BUNDLED};
pub use generic::{Evaluator, Model, STATUS_DIVERGED, STATUS_RUNNING};

pub(crate) use derived::ix;
pub use derived::{Coeffs, Derived, MU0};

pub use input::{bump, excitation};
pub use maglev::{Accel, Excitation, Maglev, Stop, Variant, DIVERGENCE_BOUND};
pub use params::{check_range, param_index, ParamSpec, Params, Provenance, NP, PARAMS};

/// State vector (u, u', v, v') of the normalised model.
pub type State = nalgebra::SVector<f64, 4>;

impl Maglev {
    /// The model of parameter set `p` with magnet model `variant`.
    pub fn new(variant: Variant, p: &Params) -> Maglev {
        Maglev {
            variant,
            c: Coeffs::new(p),
        }
    }
}

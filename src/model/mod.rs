//! The 2-DOF EMS maglev suspension: SI parameters, derived quantities, normalised
//! right-hand side and inputs (MODEL.md §2-3, §6).

mod derived;
mod input;
mod jacobian;
mod maglev;
mod params;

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

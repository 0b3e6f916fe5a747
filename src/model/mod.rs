//! Models. The hand-written 2-DOF EMS maglev suspension (SI parameters, derived
//! quantities, normalised right-hand side and inputs, docs/maglev.md) that the analyses use
//! today, and models as data: the model file format ([`definition`]), its compiler
//! ([`compile`]) to a [`Model`] with a CPU [`Evaluator`] and generated WGSL, and the bundled
//! model files (`models/*.toml`).

mod bundled;
pub mod compile;
mod constraints;
pub mod definition;
mod derived;
mod generic;
mod input;
mod jacobian;
mod maglev;
mod params;
mod wgsl;

pub use bundled::{bundled, from_toml, load, BUNDLED};
pub use compile::specialize;
pub use constraints::check_model;
pub use generic::{Evaluator, Model, STATUS_DIVERGED, STATUS_RUNNING};
pub use wgsl::instance_values;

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

impl Variant {
    /// The bundled model file of this magnet model, compiled once per process
    /// (`models/maglev_linearized.toml`, `models/maglev_full.toml`).
    pub fn model(self) -> &'static Model {
        self.slot()
    }

    /// [`Variant::model`] as a shared handle (what a sweep holds).
    pub fn shared(self) -> std::sync::Arc<Model> {
        self.slot().clone()
    }

    fn slot(self) -> &'static std::sync::Arc<Model> {
        static MODELS: [std::sync::OnceLock<std::sync::Arc<Model>>; 2] =
            [std::sync::OnceLock::new(), std::sync::OnceLock::new()];
        let (slot, name) = match self {
            Variant::Linearized => (&MODELS[0], "maglev_linearized"),
            Variant::Full => (&MODELS[1], "maglev_full"),
        };
        slot.get_or_init(|| {
            std::sync::Arc::new(bundled(name).expect("bundled maglev models compile"))
        })
    }
}

impl Params {
    /// The values in `model`'s parameter order, matched by name; `i0` is 0 when it is
    /// derived from the weight balance (the model files' convention).
    ///
    /// # Panics
    /// If `model` declares a parameter that the maglev table does not have (only the
    /// bundled maglev models are meant here).
    pub fn values_for(&self, model: &Model) -> Vec<f64> {
        model
            .params()
            .iter()
            .map(|d| match d.name.name.as_str() {
                "i0" => self.i0.unwrap_or(0.0),
                n => self.values[param_index(n).expect("a maglev parameter")],
            })
            .collect()
    }
}

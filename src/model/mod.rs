//! Models as data: the model file format ([`definition`]), its compiler ([`compile`]) to a
//! [`Model`] with a CPU [`Evaluator`] and generated WGSL, and the bundled model files
//! (`models/*.toml`); the maglev SI parameter table ([`Params`], docs/maglev.md) and the
//! bundled maglev models by magnet model ([`Variant`]).

mod bundled;
pub mod compile;
mod constraints;
pub mod definition;
mod generic;
mod params;
mod variant;
mod wgsl;

pub use bundled::{bundled, from_toml, load, BUNDLED};
pub use compile::specialize;
pub use constraints::check_model;
pub use generic::{Evaluator, Model, STATUS_DIVERGED, STATUS_RUNNING};
pub use variant::{Stop, Variant};
pub use wgsl::instance_values;

pub use params::{check_range, param_index, ParamSpec, Params, Provenance, NP, PARAMS};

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

    /// The derived quantity `name` of the maglev model files' `[derived]` group (`W`, `Km`,
    /// `ieq`, `ki`, `kc`, `Me`, `De`, `Ke`, `w0`, `gam`, ...) at this parameter set.
    ///
    /// # Panics
    /// If the maglev model files declare no derived quantity `name`.
    pub fn derived(&self, name: &str) -> f64 {
        let model = Variant::Full.model();
        model
            .evaluator(&self.values_for(model))
            .derived_value(name)
            .unwrap_or_else(|| panic!("the maglev models derive no quantity '{name}'"))
    }
}

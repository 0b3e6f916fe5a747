//! The `[plot]` table of a scene: what it draws ([`Plot`], one spec per kind, serde with
//! unknown fields rejected) and its validation. The builders in `plots` read these specs.

pub mod amplitude_frequency;
pub mod axis;
pub mod bifurcation;
pub mod chaos_map;
pub mod phase_portrait;
pub mod stability_map;
pub mod time_response;
pub mod vary;

use crate::error::{Error, Result};
use crate::model::{Model, Params, Variant};
use serde::{Deserialize, Serialize};

/// What a scene draws; `kind` in the `[plot]` table selects the variant.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Plot {
    /// Chosen quantities against time (MODEL.md §8 figures 2-4, 11-12).
    TimeResponse(time_response::Spec),
    /// Trajectory in a state plane with the Poincaré section (figures 14-16).
    PhasePortrait(phase_portrait::Spec),
    /// A gain plane coloured by max Re(eigenvalue) with the Hurwitz boundary.
    StabilityMap(stability_map::Spec),
    /// Amplitude against forcing frequency by harmonic balance (figures 5-10).
    AmplitudeFrequency(amplitude_frequency::Spec),
    /// Largest Lyapunov exponent or period over a plane of two parameters.
    ChaosMap(chaos_map::Spec),
    /// Stroboscopic orbit diagram over one parameter as a log-density histogram (figure 13).
    Bifurcation(bifurcation::Spec),
}

/// Re-reads a `[plot]` table that failed to deserialise directly as its kind's spec, whose
/// error then keeps the position of the bad value (the tagged enum loses it). `text` is the
/// table without its `kind` key, as TOML. `None` for an unknown kind or a table that reads.
pub fn spec_error(kind: &str, text: &str) -> Option<toml::de::Error> {
    fn err<T: serde::de::DeserializeOwned>(text: &str) -> Option<toml::de::Error> {
        toml::from_str::<T>(text).err()
    }
    match kind {
        "time_response" => err::<time_response::Spec>(text),
        "phase_portrait" => err::<phase_portrait::Spec>(text),
        "stability_map" => err::<stability_map::Spec>(text),
        "amplitude_frequency" => err::<amplitude_frequency::Spec>(text),
        "chaos_map" => err::<chaos_map::Spec>(text),
        "bifurcation" => err::<bifurcation::Spec>(text),
        _ => None,
    }
}

impl Plot {
    /// Whether the kind runs a parameter sweep (and so uses the backend).
    pub fn uses_sweep(&self) -> bool {
        match self {
            Plot::TimeResponse(_)
            | Plot::PhasePortrait(_)
            | Plot::StabilityMap(_)
            | Plot::AmplitudeFrequency(_) => false,
            Plot::ChaosMap(_) | Plot::Bifurcation(_) => true,
        }
    }

    /// The kind as `plot.kind` spells it.
    pub fn kind(&self) -> &'static str {
        match self {
            Plot::TimeResponse(_) => "time_response",
            Plot::PhasePortrait(_) => "phase_portrait",
            Plot::StabilityMap(_) => "stability_map",
            Plot::AmplitudeFrequency(_) => "amplitude_frequency",
            Plot::ChaosMap(_) => "chaos_map",
            Plot::Bifurcation(_) => "bifurcation",
        }
    }

    /// Checks every field of the spec against `model` at parameter values `values`
    /// (`maglev`: the maglev parameters and variant when it is a bundled maglev model, whose
    /// physical constraints are checked too); errors name `plot.<field>` (or `model` for a
    /// model the kind cannot run, e.g. harmonic balance of an autonomous model).
    pub fn validate(
        self,
        model: &std::sync::Arc<Model>,
        values: &[f64],
        maglev: Option<(&Params, Variant)>,
    ) -> Result<Plot> {
        Ok(match self {
            Plot::TimeResponse(s) => Plot::TimeResponse(s.validate(model, values, maglev)?),
            Plot::PhasePortrait(s) => Plot::PhasePortrait(s.validate(model, maglev)?),
            Plot::StabilityMap(s) => Plot::StabilityMap(s.validate(model)?),
            Plot::AmplitudeFrequency(s) => {
                Plot::AmplitudeFrequency(s.validate(model, values, maglev)?)
            }
            Plot::ChaosMap(s) => Plot::ChaosMap(s.validate(model, values, maglev)?),
            Plot::Bifurcation(s) => Plot::Bifurcation(s.validate(model, values, maglev)?),
        })
    }
}

/// `plot.sample_interval` of a kind that samples `model`: required (1e-9..=1e6 model time
/// units) for an autonomous model, refused for a forced one, which samples once per forcing
/// period.
pub(crate) fn check_sample_interval(model: &Model, sample_interval: Option<f64>) -> Result<()> {
    let field = "plot.sample_interval";
    match (model.is_forced(), sample_interval) {
        (true, Some(_)) => Err(Error::invalid(
            field,
            format!(
                "model {} is forced and samples once per forcing period; remove sample_interval",
                model.name()
            ),
        )),
        (false, None) => Err(Error::invalid(
            field,
            format!(
                "model {} is autonomous (no forcing): give the model time between two samples, \
                 e.g. sample_interval = 0.5",
                model.name()
            ),
        )),
        (false, Some(dt)) => crate::model::check_range(field, dt, 1e-9, 1e6),
        (true, None) => Ok(()),
    }
}

/// `plot.transient_periods` of a kind that samples an orbit: 0..=1e6 periods.
pub(crate) fn check_transient_periods(periods: u32) -> Result<()> {
    crate::model::check_range("plot.transient_periods", periods as f64, 0.0, 1e6)
}

/// `plot.x0` of a kind that integrates one orbit of `model`: empty (the kind's default) or
/// a state of the model ([`Model::check_state`], each value within [-bound, bound]).
pub(crate) fn check_initial_state(model: &Model, x0: &[f64], bound: f64) -> Result<()> {
    match x0.is_empty() {
        true => Ok(()),
        false => model.check_state("plot.x0", x0, bound),
    }
}

/// Kinds that integrate under the sinusoidal force alone reject the shock and bump inputs
/// rather than silently ignore them.
pub(crate) fn reject_pulse_inputs(p: &Params, kind: &str) -> Result<()> {
    for name in ["shock_force", "bump_amplitude"] {
        let v = p.get(name)?;
        if v != 0.0 {
            return Err(crate::error::Error::OutOfRange {
                field: format!("params.{name}"),
                value: v.to_string(),
                allowed: format!(
                    "0 for kind = \"{kind}\", which integrates under the sinusoidal force only \
                     (use time_response for shocks and track bumps)"
                ),
            });
        }
    }
    Ok(())
}

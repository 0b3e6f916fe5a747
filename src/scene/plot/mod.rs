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

use crate::error::Result;
use crate::model::{Params, Variant};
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

    /// Checks every field of the spec; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Plot> {
        Ok(match self {
            Plot::TimeResponse(s) => Plot::TimeResponse(s.validate(params, variant)?),
            Plot::PhasePortrait(s) => Plot::PhasePortrait(s.validate(params, variant)?),
            Plot::StabilityMap(s) => Plot::StabilityMap(s.validate(params, variant)?),
            Plot::AmplitudeFrequency(s) => Plot::AmplitudeFrequency(s.validate(params, variant)?),
            Plot::ChaosMap(s) => Plot::ChaosMap(s.validate(params, variant)?),
            Plot::Bifurcation(s) => Plot::Bifurcation(s.validate(params, variant)?),
        })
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

//! The `[plot]` table of `kind = "phase_portrait"`: the state plane, the transient and the
//! periods drawn, and its validation.

use super::time_response::Quantity;
use crate::error::{Error, Result};
use crate::model::{check_range, Model, Params, Variant};
use serde::{Deserialize, Serialize};

/// The `[plot]` table of a phase portrait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// Forcing periods (or `sample_interval`s) integrated and discarded first (0..=1e6).
    pub transient_periods: u32,
    /// Periods of trajectory drawn (1..=10000).
    pub periods: u32,
    /// RK4 steps per forcing period or `sample_interval` (16..=10000).
    pub steps_per_period: u32,
    /// Horizontal variable: an observable or a state of the model, by name.
    pub x: String,
    /// Vertical variable: an observable or a state of the model, by name.
    pub y: String,
    /// Periods of the extra Poincare-only panel (0 = no such panel; up to 1e6).
    pub poincare_periods: u32,
    /// Initial state in the model's state units (empty: the model's equilibrium guess).
    pub x0: Vec<f64>,
    /// Model time between two Poincare points of an autonomous model (one without forcing;
    /// required there, refused for a forced model, which samples once per forcing period).
    /// The "periods" of the other fields are then these intervals.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_interval: Option<f64>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            transient_periods: 1000,
            periods: 60,
            steps_per_period: 400,
            x: String::new(),
            y: String::new(),
            poincare_periods: 3000,
            x0: vec![],
            sample_interval: None,
        }
    }
}

impl Spec {
    /// The horizontal and vertical variables in `model` (empty names: its first and second
    /// state).
    ///
    /// # Errors
    /// A name that is neither an observable nor a state, naming `plot.x` or `plot.y`.
    pub fn axes(&self, model: &Model) -> Result<(Quantity, Quantity)> {
        let pick = |name: &str, k: usize, field: &str| {
            let states = model.states();
            let name = match name.is_empty() {
                true => &states[k.min(states.len() - 1)].name.name,
                false => name,
            };
            Quantity::of(model, name, field)
        };
        Ok((pick(&self.x, 0, "plot.x")?, pick(&self.y, 1, "plot.y")?))
    }

    /// Checks ranges and names against `model` (`maglev`: the maglev parameters, whose
    /// shock and bump inputs must be off); errors name `plot.<field>`.
    pub fn validate(self, model: &Model, maglev: Option<(&Params, Variant)>) -> Result<Spec> {
        if let Some((params, _)) = maglev {
            super::reject_pulse_inputs(params, "phase_portrait")?;
        }
        super::check_sample_interval(model, self.sample_interval)?;
        super::check_transient_periods(self.transient_periods)?;
        check_range("plot.periods", self.periods as f64, 1.0, 1e4)?;
        check_range(
            "plot.steps_per_period",
            self.steps_per_period as f64,
            16.0,
            1e4,
        )?;
        check_range(
            "plot.poincare_periods",
            self.poincare_periods as f64,
            0.0,
            1e6,
        )?;
        super::check_initial_state(model, &self.x0, crate::sweep::X0_BOUND)?;
        let (x, y) = self.axes(model)?;
        if x.name == y.name {
            return Err(Error::invalid(
                "plot.y",
                "choose a variable different from plot.x",
            ));
        }
        Ok(self)
    }
}

//! The `[plot]` table of `kind = "phase_portrait"`: the state plane, the transient and the
//! periods drawn, and its validation.

use crate::error::{Error, Result};
use crate::model::{check_range, Params, Variant};
use serde::{Deserialize, Serialize};

/// A normalised state variable (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateVar {
    /// Frame displacement u = x/c0.
    U,
    /// Frame velocity du/dtau.
    Du,
    /// Relative displacement v = y/c0.
    V,
    /// Relative velocity dv/dtau.
    Dv,
}

impl StateVar {
    /// Index into the state vector.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Axis label.
    pub fn label(self) -> &'static str {
        match self {
            StateVar::U => "$u = x/c_0$ [-]",
            StateVar::Du => "$u' = du/dτ$ [-]",
            StateVar::V => "$v = y/c_0$ [-]",
            StateVar::Dv => "$v' = dv/dτ$ [-]",
        }
    }
}

/// The `[plot]` table of a phase portrait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// Forcing periods integrated and discarded first (0..=1e6).
    pub transient_periods: u32,
    /// Periods of trajectory drawn (1..=10000).
    pub periods: u32,
    /// RK4 steps per forcing period (16..=10000).
    pub steps_per_period: u32,
    /// Horizontal variable.
    pub x: StateVar,
    /// Vertical variable.
    pub y: StateVar,
    /// Periods of the extra Poincare-only panel (0 = no such panel; up to 1e6).
    pub poincare_periods: u32,
    /// Initial state (u, u', v, v'), normalised.
    pub x0: [f64; 4],
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            transient_periods: 1000,
            periods: 60,
            steps_per_period: 400,
            x: StateVar::U,
            y: StateVar::Du,
            poincare_periods: 3000,
            x0: [0.0; 4],
        }
    }
}

impl Spec {
    /// Checks ranges; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, _variant: Variant) -> Result<Spec> {
        super::reject_pulse_inputs(params, "phase_portrait")?;
        check_range(
            "plot.transient_periods",
            self.transient_periods as f64,
            0.0,
            1e6,
        )?;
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
        for (i, v) in self.x0.iter().enumerate() {
            check_range(&format!("plot.x0[{i}]"), *v, -1e3, 1e3)?;
        }
        if self.x == self.y {
            return Err(Error::invalid(
                "plot.y",
                "choose a variable different from plot.x",
            ));
        }
        Ok(self)
    }
}

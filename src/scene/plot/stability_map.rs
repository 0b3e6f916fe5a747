//! The `[plot]` table of `kind = "stability_map"`: the two parameter axes (default: the
//! maglev gains kd and kp), and its validation.

use super::axis::AxisSpec;
use crate::error::{Error, Result};
use crate::model::Model;
use serde::{Deserialize, Serialize};

/// The `[plot]` table of a stability map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// Horizontal parameter axis, any parameter of the model (1..=2000 steps).
    pub x: AxisSpec,
    /// Vertical parameter axis (1..=2000 steps).
    pub y: AxisSpec,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            x: AxisSpec {
                param: "kd".into(),
                range: [-8.0, 4.0],
                steps: 240,
            },
            y: AxisSpec {
                param: "kp".into(),
                range: [2500.0, 13000.0],
                steps: 200,
            },
        }
    }
}

impl Spec {
    /// Checks both axes against the parameters of `model`; errors name `plot.x...` /
    /// `plot.y...`.
    pub fn validate(self, model: &Model) -> Result<Spec> {
        self.x.validate("plot.x", model, 1, 2000)?;
        self.y.validate("plot.y", model, 1, 2000)?;
        if self.x.param == self.y.param {
            return Err(Error::invalid(
                "plot.y.param",
                "must differ from plot.x.param",
            ));
        }
        Ok(self)
    }
}

//! The `[plot]` table of `kind = "time_response"`: the quantities, the panel layout and the
//! integration window, and its validation.

use super::vary::Vary;
use crate::error::{Error, Result};
use crate::model::{check_range, Model, Params, Variant};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A quantity of the time response: an observable of the model, or a state (in the
/// model's units).
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    /// The observable's or state's name.
    pub name: String,
    /// Its unit.
    pub unit: String,
    /// What it is (figure text, math markup).
    pub label: String,
    /// Where it is: `Ok(k)` observable k, `Err(j)` state j.
    pub source: std::result::Result<usize, usize>,
}

impl Quantity {
    /// The observable `name` of `model` (first), else its state `name`; errors name `field`
    /// and list both.
    pub fn of(model: &Model, name: &str, field: &str) -> Result<Quantity> {
        if let Some(k) = model.observables().iter().position(|o| o.name.name == name) {
            let o = &model.observables()[k];
            let label = if o.doc.is_empty() { name } else { &o.doc };
            return Ok(Quantity {
                name: name.to_string(),
                unit: o.unit.clone(),
                label: label.to_string(),
                source: Ok(k),
            });
        }
        if let Some(j) = model.states().iter().position(|s| s.name.name == name) {
            let s = &model.states()[j];
            return Ok(Quantity {
                name: name.to_string(),
                unit: s.unit.clone(),
                label: name.to_string(),
                source: Err(j),
            });
        }
        let list = |v: Vec<&str>| v.join(", ");
        Err(Error::invalid(
            field,
            format!(
                "'{name}' is not an observable or a state of model {}; observables: {}; \
                 states: {}",
                model.name(),
                list(
                    model
                        .observables()
                        .iter()
                        .map(|o| o.name.name.as_str())
                        .collect()
                ),
                list(
                    model
                        .states()
                        .iter()
                        .map(|s| s.name.name.as_str())
                        .collect()
                ),
            ),
        ))
    }

    /// Axis label: the label with the unit.
    pub fn axis_label(&self) -> String {
        format!("{} [{}]", self.label, self.unit)
    }

    /// Its value from the observables `obs` and the state `x`.
    pub fn value(&self, obs: &[f64], x: &[f64]) -> f64 {
        match self.source {
            Ok(k) => obs[k],
            Err(j) => x[j],
        }
    }
}

/// How series are arranged in panels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// One panel per quantity, the `vary` values overlaid (default).
    #[default]
    PerQuantity,
    /// One panel per `vary` value, the quantities overlaid (they must share a unit).
    PerValue,
    /// Everything in one panel (the quantities must share a unit).
    Overlay,
}

/// The `[plot]` table of a time response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// End time, s (model time for a model without a time scale; 0 < t_end <= 1e4).
    pub t_end: f64,
    /// First time drawn, s (earlier times are integrated but not drawn).
    pub t_start: f64,
    /// RK4 step, s (1e-7..=1e-2; in model time 1e-7..=1 for a model without a time scale).
    pub dt: f64,
    /// Observables or states of the model to draw, by name (empty: every state).
    pub quantities: Vec<String>,
    /// Initial state in the model's state units (empty: the model's equilibrium guess).
    pub x0: Vec<f64>,
    /// Panel arrangement.
    pub layout: Layout,
    /// Optional parameter variation, one series per value.
    pub vary: Option<Vary>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            t_end: 5.0,
            t_start: 0.0,
            dt: 1e-4,
            quantities: vec![],
            x0: vec![],
            layout: Layout::PerQuantity,
            vary: None,
        }
    }
}

impl Spec {
    /// The quantities drawn, looked up in `model` (every state when none are listed).
    ///
    /// # Errors
    /// A name that is neither an observable nor a state, naming `plot.quantities[k]`.
    pub fn resolve(&self, model: &Model) -> Result<Vec<Quantity>> {
        if self.quantities.is_empty() {
            let names = model.states().iter().map(|s| s.name.name.as_str());
            return names
                .map(|n| Quantity::of(model, n, "plot.quantities"))
                .collect();
        }
        self.quantities
            .iter()
            .enumerate()
            .map(|(k, n)| Quantity::of(model, n, &format!("plot.quantities[{k}]")))
            .collect()
    }

    /// The initial state: `x0`, or the model's equilibrium guess at `values`.
    pub fn initial_state(&self, model: &Model, values: &[f64]) -> Vec<f64> {
        match self.x0.is_empty() {
            true => model.evaluator(values).equilibrium_guess(),
            false => self.x0.clone(),
        }
    }

    /// Checks ranges and names against `model` at parameter values `values` (`maglev`: the
    /// maglev parameters and variant, whose family members must be valid suspensions);
    /// errors name `plot.<field>`. Times are in seconds for a model with a time scale, else
    /// in model time (where the step may reach 1).
    pub fn validate(
        self,
        model: &Arc<Model>,
        values: &[f64],
        maglev: Option<(&Params, Variant)>,
    ) -> Result<Spec> {
        let max_dt = match model.definition().time {
            Some(_) => 1e-2,
            None => 1.0,
        };
        check_range("plot.t_end", self.t_end, 1e-6, 1e4)?;
        check_range("plot.t_start", self.t_start, 0.0, self.t_end * (1.0 - 1e-9))?;
        check_range("plot.dt", self.dt, 1e-7, max_dt)?;
        if self.t_end / self.dt > 2e8 {
            return Err(Error::invalid(
                "plot.dt",
                "t_end/dt exceeds 2e8 steps; raise dt",
            ));
        }
        if let Some(k) =
            (1..self.quantities.len()).find(|&k| self.quantities[..k].contains(&self.quantities[k]))
        {
            return Err(Error::invalid(
                format!("plot.quantities[{k}]"),
                "repeats an earlier quantity; list each at most once",
            ));
        }
        let quantities = self.resolve(model)?;
        super::check_initial_state(model, &self.x0, 1e6)?;
        if self.layout != Layout::PerQuantity
            && quantities.iter().any(|q| q.unit != quantities[0].unit)
        {
            return Err(Error::invalid(
                "plot.layout",
                "overlay and per_value need quantities of one unit; use per_quantity",
            ));
        }
        if let Some(v) = &self.vary {
            v.validate("plot.vary", model, values, maglev, 12)?;
        }
        Ok(self)
    }
}

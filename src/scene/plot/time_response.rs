//! The `[plot]` table of `kind = "time_response"`: the quantities, the panel layout and the
//! integration window, and its validation.

use super::vary::Vary;
use crate::error::{Error, Result};
use crate::model::{bump, check_range, excitation, Derived, Maglev, Params, State, Variant};
use serde::{Deserialize, Serialize};

/// A quantity of the time response, in SI units (lengths drawn in mm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Frame displacement x = z1 (up = toward the rail).
    Frame,
    /// Car-body displacement z2.
    Body,
    /// Relative (spring) displacement y = z2 - z1.
    Relative,
    /// Air gap c0 + r - x.
    Gap,
    /// Coil current i.
    Current,
    /// Track irregularity r.
    Track,
}

impl Quantity {
    /// What it is, with its symbol (figure text, math markup).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Frame => "frame $x$",
            Quantity::Body => "body $z_2$",
            Quantity::Relative => "relative $y$",
            Quantity::Gap => "air gap $c_0 + r - x$",
            Quantity::Current => "coil current $i$",
            Quantity::Track => "track $r$",
        }
    }

    /// Axis label: the name with the unit.
    pub fn label(self) -> String {
        format!("{} [{}]", self.name(), self.column().1)
    }

    /// Name and unit for the CSV header.
    pub fn column(self) -> (&'static str, &'static str) {
        match self {
            Quantity::Frame => ("frame_x", "mm"),
            Quantity::Body => ("body_z2", "mm"),
            Quantity::Relative => ("relative_y", "mm"),
            Quantity::Gap => ("gap", "mm"),
            Quantity::Current => ("current", "A"),
            Quantity::Track => ("track_r", "mm"),
        }
    }

    /// The value at normalised time `tau` and state `s`.
    pub fn value(self, m: &Maglev, d: &Derived, c0: f64, tau: f64, s: &State) -> f64 {
        let mm = 1e3 * c0;
        match self {
            Quantity::Frame => mm * s[0],
            Quantity::Body => mm * (s[0] + s[2]),
            Quantity::Relative => mm * s[2],
            Quantity::Gap => mm * (1.0 + bump(&m.c, tau).0 - s[0]),
            Quantity::Current => d.i0 * m.accel(s, &excitation(&m.c, tau)).current,
            Quantity::Track => mm * bump(&m.c, tau).0,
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
    /// End time, s (0 < t_end <= 1e4).
    pub t_end: f64,
    /// First time drawn, s (earlier times are integrated but not drawn).
    pub t_start: f64,
    /// RK4 step, s (1e-7..=1e-2).
    pub dt: f64,
    /// Quantities to draw.
    pub quantities: Vec<Quantity>,
    /// Initial state in SI units [x (m), x' (m/s), y (m), y' (m/s)] (the sweep kinds' `x0` is normalised).
    pub x0_si: [f64; 4],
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
            quantities: vec![Quantity::Frame, Quantity::Body],
            x0_si: [0.0; 4],
            layout: Layout::PerQuantity,
            vary: None,
        }
    }
}

impl Spec {
    /// Checks ranges; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Spec> {
        check_range("plot.t_end", self.t_end, 1e-6, 1e4)?;
        check_range("plot.t_start", self.t_start, 0.0, self.t_end * (1.0 - 1e-9))?;
        check_range("plot.dt", self.dt, 1e-7, 1e-2)?;
        if self.t_end / self.dt > 2e8 {
            return Err(Error::invalid(
                "plot.dt",
                "t_end/dt exceeds 2e8 steps; raise dt",
            ));
        }
        if self.quantities.is_empty() {
            return Err(Error::invalid(
                "plot.quantities",
                "list at least one quantity",
            ));
        }
        if let Some(k) =
            (1..self.quantities.len()).find(|&k| self.quantities[..k].contains(&self.quantities[k]))
        {
            return Err(Error::invalid(
                format!("plot.quantities[{k}]"),
                "repeats an earlier quantity; list each at most once (up to 6)",
            ));
        }
        for (i, v) in self.x0_si.iter().enumerate() {
            check_range(&format!("plot.x0_si[{i}]"), *v, -10.0, 10.0)?;
        }
        if self.layout != Layout::PerQuantity {
            let unit = self.quantities[0].column().1;
            if self.quantities.iter().any(|q| q.column().1 != unit) {
                return Err(Error::invalid(
                    "plot.layout",
                    "overlay and per_value need quantities of one unit; use per_quantity",
                ));
            }
        }
        if let Some(v) = &self.vary {
            v.validate("plot.vary", params, variant, 12)?;
        }
        Ok(self)
    }
}

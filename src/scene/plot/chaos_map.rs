//! The `[plot]` table of `kind = "chaos_map"`: the measure, the parameter plane, the initial
//! states and the Lyapunov settings, its validation and the cells it describes.

use super::axis::AxisSpec;
use crate::analysis::lyapunov::LyapunovSpec;
use crate::analysis::orbit::Strobe;
use crate::error::{Error, Result};
use crate::model::{check_model, check_range, Params, State, Variant};
use serde::{Deserialize, Serialize};

/// What the figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Largest Lyapunov exponent in 1/s, diverging colours centred on zero.
    #[default]
    Lyapunov,
    /// Period and class, categorical colours with a legend.
    Period,
}

/// `x0 = "rest"`: the equilibrium, X = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedState {
    /// X = (0, 0, 0, 0).
    Rest,
}

/// Initial states of every cell: `"rest"` or a list of normalised states (u, u', v, v').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "plot.x0 must be \"rest\" or a list of normalised states [[u, du, v, dv], ...]"
)]
pub enum InitialStates {
    /// A named state.
    Named(NamedState),
    /// Explicit states; several reveal coexisting attractors.
    List(Vec<[f64; 4]>),
}

impl InitialStates {
    /// The states as vectors.
    pub fn states(&self) -> Vec<State> {
        match self {
            InitialStates::Named(NamedState::Rest) => vec![State::zeros()],
            InitialStates::List(v) => v.iter().map(|s| State::from(*s)).collect(),
        }
    }
}

/// The `[plot]` table of a chaos map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// "lyapunov" (default) or "period".
    #[serde(default)]
    pub measure: Measure,
    /// Horizontal parameter axis (2..=4096 steps).
    pub x: AxisSpec,
    /// Vertical parameter axis (2..=4096 steps), a different parameter.
    pub y: AxisSpec,
    /// Initial states: "rest" (default) or up to 16 normalised states; a cell reports the
    /// largest exponent over them and the number of distinct attractors.
    #[serde(default = "defaults::x0")]
    pub x0: InitialStates,
    /// Forcing periods discarded first (0..=1e6).
    #[serde(default = "defaults::transient_periods")]
    pub transient_periods: u32,
    /// Periods averaged for the exponent and searched for a period (2..=1e6). Chaotic
    /// exponents scatter by about 2.5/sqrt(periods) relative (kp = 4500).
    #[serde(default = "defaults::periods")]
    pub periods: u32,
    /// RK4 steps per forcing period (16..=10000).
    #[serde(default = "defaults::steps_per_period")]
    pub steps_per_period: u32,
    /// Largest period searched for (1..=1000, at most periods / 2).
    #[serde(default = "defaults::max_period")]
    pub max_period: u32,
    /// Periods drawn with a colour of their own in the period map (1..=12, at most
    /// max_period); longer ones share the "longer" colour.
    #[serde(default = "defaults::shown_periods")]
    pub shown_periods: u32,
    /// Aperiodic cells with |exponent| <= dead_band (1/tau) count as quasi-periodic (0..=1).
    #[serde(default = "defaults::dead_band")]
    pub dead_band: f64,
    /// Period tolerance relative to the attractor size (1e-12..=0.1; MODEL.md §7: 1e-5).
    #[serde(default = "defaults::period_tol")]
    pub period_tol: f64,
    /// Relative tolerance for two periodic attractors to count as one (1e-9..=1).
    #[serde(default = "defaults::attractor_tol")]
    pub attractor_tol: f64,
    /// Half range of the Lyapunov colour scale in 1/s (default: the largest |exponent|).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lle_limit: Option<f64>,
}

mod defaults {
    use super::{InitialStates, NamedState};
    pub fn x0() -> InitialStates {
        InitialStates::Named(NamedState::Rest)
    }
    pub fn transient_periods() -> u32 {
        300
    }
    pub fn periods() -> u32 {
        300
    }
    pub fn steps_per_period() -> u32 {
        200
    }
    pub fn max_period() -> u32 {
        32
    }
    pub fn shown_periods() -> u32 {
        8
    }
    pub fn dead_band() -> f64 {
        1e-3
    }
    pub fn period_tol() -> f64 {
        1e-5
    }
    pub fn attractor_tol() -> f64 {
        1e-3
    }
}

impl Spec {
    /// Checks every field and that every cell is a valid model; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Spec> {
        super::reject_pulse_inputs(params, "chaos_map")?;
        if self.x.param == self.y.param {
            return Err(Error::invalid(
                "plot.y.param",
                format!(
                    "choose a parameter different from plot.x.param = {}",
                    self.x.param
                ),
            ));
        }
        for (name, axis) in [("plot.x", &self.x), ("plot.y", &self.y)] {
            axis.validate(name, 2, 4096)?;
        }
        let n = self.x0.states().len();
        check_range("plot.x0 (number of states)", n as f64, 1.0, 16.0)?;
        for (i, s) in self.x0.states().iter().enumerate() {
            for (k, v) in s.iter().enumerate() {
                check_range(&format!("plot.x0[{i}][{k}]"), *v, -1e3, 1e3)?;
            }
        }
        let t = self.transient_periods as f64;
        check_range("plot.transient_periods", t, 0.0, 1e6)?;
        check_range("plot.periods", self.periods as f64, 2.0, 1e6)?;
        let steps = self.steps_per_period as f64;
        check_range("plot.steps_per_period", steps, 16.0, 1e4)?;
        let max_p = (self.periods / 2).min(1000) as f64;
        check_range("plot.max_period", self.max_period as f64, 1.0, max_p)
            .map_err(|e| e.map_allowed(|a| format!("{a}, and at most plot.periods / 2")))?;
        let shown = (self.max_period.min(12)) as f64;
        check_range("plot.shown_periods", self.shown_periods as f64, 1.0, shown)
            .map_err(|e| e.map_allowed(|a| format!("{a}, and at most plot.max_period")))?;
        check_range("plot.dead_band", self.dead_band, 0.0, 1.0)?;
        check_range("plot.period_tol", self.period_tol, 1e-12, 0.1)?;
        check_range("plot.attractor_tol", self.attractor_tol, 1e-9, 1.0)?;
        if let Some(l) = self.lle_limit {
            check_range("plot.lle_limit", l, 1e-12, 1e6)?;
        }
        self.check_cells(params, variant)?;
        Ok(self)
    }

    /// Every cell must be a valid model (e.g. ka keeps the apparent frame mass positive);
    /// the error names the axis whose range crosses the limit.
    fn check_cells(&self, params: &Params, variant: Variant) -> Result<()> {
        let (ix, iy) = (self.x.index(), self.y.index());
        for j in 0..self.y.steps {
            for i in 0..self.x.steps {
                let p = params.with(ix, self.x.value(i)).with(iy, self.y.value(j));
                if let Err(e) = check_model(&p, variant, "params.ka") {
                    let x_alone = check_model(&params.with(ix, self.x.value(i)), variant, "plot.x");
                    let field = if x_alone.is_err() { "plot.x" } else { "plot.y" };
                    return Err(Error::invalid(
                        format!("{field}.range"),
                        format!(
                            "the cell {} = {}, {} = {} is not a valid model: {e}",
                            self.x.param,
                            self.x.value(i),
                            self.y.param,
                            self.y.value(j)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The Lyapunov settings of every cell.
    pub fn lyapunov_spec(&self) -> LyapunovSpec {
        LyapunovSpec {
            strobe: Strobe {
                steps_per_period: self.steps_per_period,
                transient_periods: self.transient_periods,
                samples: self.periods,
            },
            max_period: self.max_period as usize,
            period_tol: self.period_tol,
            dead_band: self.dead_band,
        }
    }

    /// Full parameter sets of all cells, row by row from the smallest y; `cells[j * nx + i]`
    /// has x value `i` and y value `j`.
    pub fn cells(&self, base: &Params) -> Vec<Params> {
        self.cells_in(base, 0..self.x.steps as u64 * self.y.steps as u64)
    }

    /// The parameter sets of cells `range` of [`Spec::cells`] (a tile of the map).
    pub fn cells_in(&self, base: &Params, range: std::ops::Range<u64>) -> Vec<Params> {
        let (ix, iy, nx) = (self.x.index(), self.y.index(), self.x.steps as u64);
        range
            .map(|n| {
                let (i, j) = ((n % nx) as u32, (n / nx) as u32);
                base.with(ix, self.x.value(i)).with(iy, self.y.value(j))
            })
            .collect()
    }
}

//! The `[plot]` table of `kind = "chaos_map"`: the measure, the parameter plane, the initial
//! states and the Lyapunov settings, its validation and the cells it describes.

use super::axis::AxisSpec;
use crate::analysis::lyapunov::LyapunovSpec;
use crate::analysis::orbit::Strobe;
use crate::error::{Error, Result};
use crate::model::{check_model, check_range, Model, Params, Variant};
use crate::sweep::X0_BOUND;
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

/// `x0 = "rest"`: every state 0 (the maglev models' equilibrium).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedState {
    /// X = 0.
    Rest,
}

/// Initial states of every cell: `"rest"` or a list of model states (maglev: u, u', v, v').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "plot.x0 must be \"rest\" or a list of model states [[u, du, v, dv], ...]"
)]
pub enum InitialStates {
    /// A named state.
    Named(NamedState),
    /// Explicit states, one value per model state each; several reveal coexisting
    /// attractors.
    List(Vec<Vec<f64>>),
}

impl InitialStates {
    /// The states, `n` values each for "rest".
    pub fn states(&self, n: usize) -> Vec<Vec<f64>> {
        match self {
            InitialStates::Named(NamedState::Rest) => vec![vec![0.0; n]],
            InitialStates::List(v) => v.clone(),
        }
    }

    /// Number of initial states.
    pub fn count(&self) -> usize {
        match self {
            InitialStates::Named(_) => 1,
            InitialStates::List(v) => v.len(),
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
    /// Sample periods discarded first (0..=1e6): forcing periods, or `sample_interval`s of an
    /// autonomous model.
    #[serde(default = "defaults::transient_periods")]
    pub transient_periods: u32,
    /// Periods averaged for the exponent and searched for a period (2..=1e6). Chaotic
    /// exponents scatter by about 2.5/sqrt(periods) relative (kp = 4500).
    #[serde(default = "defaults::periods")]
    pub periods: u32,
    /// RK4 steps per sample period (16..=10000).
    #[serde(default = "defaults::steps_per_period")]
    pub steps_per_period: u32,
    /// Model time between two samples (renormalisations) of an autonomous model (required
    /// there, refused for a forced model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_interval: Option<f64>,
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
    /// Checks every field against `model` at parameter values `values` (`maglev`: the maglev
    /// parameters and variant, whose every cell must also be a valid suspension); errors
    /// name `plot.<field>`.
    pub fn validate(
        self,
        model: &Model,
        _values: &[f64],
        maglev: Option<(&Params, Variant)>,
    ) -> Result<Spec> {
        if let Some((params, _)) = maglev {
            super::reject_pulse_inputs(params, "chaos_map")?;
        }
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
            axis.validate(name, model, 2, 4096)?;
        }
        super::check_sample_interval(model, self.sample_interval)?;
        let n = self.x0.count();
        check_range("plot.x0 (number of states)", n as f64, 1.0, 16.0)?;
        for (i, s) in self.x0.states(model.n_states()).iter().enumerate() {
            model.check_state(&format!("plot.x0[{i}]"), s, X0_BOUND)?;
        }
        super::check_transient_periods(self.transient_periods)?;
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
        if let Some((params, variant)) = maglev {
            self.check_cells(params, variant)?;
        }
        Ok(self)
    }

    /// Every cell must be a valid model (e.g. ka keeps the apparent frame mass positive);
    /// the error names the axis whose range crosses the limit.
    fn check_cells(&self, params: &Params, variant: Variant) -> Result<()> {
        let m = variant.model();
        let (ix, iy) = (self.x.index(m), self.y.index(m));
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

    /// The parameter values of cells `range` of the map (a tile), `model.n_params()` per
    /// cell from the values `base`, row by row from the smallest y: cell `j * nx + i` has x
    /// value `i` and y value `j`.
    pub fn cells_in(&self, model: &Model, base: &[f64], range: std::ops::Range<u64>) -> Vec<f64> {
        let (ix, iy, nx) = (
            self.x.index(model),
            self.y.index(model),
            self.x.steps as u64,
        );
        range
            .flat_map(|n| {
                let (i, j) = ((n % nx) as u32, (n / nx) as u32);
                let mut v = base.to_vec();
                v[ix] = self.x.value(i);
                v[iy] = self.y.value(j);
                v
            })
            .collect()
    }
}

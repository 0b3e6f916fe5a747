//! The `[plot]` table of a bifurcation diagram, its validation and the sweep it describes.

use super::axis::AxisSpec;
use crate::analysis::orbit::Strobe;
use crate::error::{Error, Result};
use crate::model::{check_model, check_range, Model, Params, Variant};
use crate::sweep::{Axis as SweepAxis, OrbitMeasure, Sweep, MAX_INSTANCES, X0};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Most columns of a diagram.
const MAX_COLUMNS: u32 = 1_000_000;
/// Most rows `--points` writes (instances x samples).
pub const MAX_POINTS: u64 = 200_000;

/// `x0 = "rest"` or `"continue"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedStart {
    /// Every column from the equilibrium X = 0.
    Rest,
    /// Continuation on the CPU: sweep up, then down, each column from the last state of the
    /// previous one (two colours in the figure: hysteresis, coexisting attractors).
    Continue,
}

/// A grid of initial states over a box of model states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridStates {
    /// Lower corner, one value per model state (maglev: u, u', v, v').
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// Values per component (lo + (hi - lo) j / (count - 1)).
    pub counts: Vec<u32>,
}

/// Initial states of every column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "plot.x0 must be \"rest\", \"continue\", a list of model states \
                 [[u, du, v, dv], ...] or a grid { lo = [...], hi = [...], counts = [...] }"
)]
pub enum InitialStates {
    /// `"rest"` or `"continue"`.
    Named(NamedStart),
    /// Explicit states, one value per model state each; several reveal coexisting
    /// attractors.
    List(Vec<Vec<f64>>),
    /// A grid over a box.
    Grid(GridStates),
}

/// The `[plot]` table of a bifurcation diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The swept parameter (2..=1000000 columns).
    pub x: AxisSpec,
    /// Initial states per column (default "rest"; lists up to 64 states, grids up to 1024).
    #[serde(default = "defaults::x0")]
    pub x0: InitialStates,
    /// Sample periods discarded first (0..=1e6): forcing periods, or `sample_interval`s of an
    /// autonomous model.
    #[serde(default = "defaults::transient_periods")]
    pub transient_periods: u32,
    /// Stroboscopic samples per instance (1..=1e5).
    #[serde(default = "defaults::samples")]
    pub samples: u32,
    /// RK4 steps per sample period (8..=2048; MODEL.md §7 uses 400).
    #[serde(default = "defaults::steps_per_period")]
    pub steps_per_period: u32,
    /// Quantity on the y axis: an observable of the model (maglev: u, du, v, dv
    /// normalised, x, gap, z2 in m, current); default: the model's first (filled in by
    /// `validate`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observable: Option<String>,
    /// Histogram rows (2..=4096).
    #[serde(default = "defaults::bins")]
    pub bins: u32,
    /// y range [lo, hi] in the observable's unit; default: from the first 64 samples of the
    /// instances still running after them, the 0.5 % most extreme ignored when there are 200
    /// or more, widened by 5 % (samples outside are counted, not drawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_range: Option<[f64; 2]>,
    /// Model time between two samples of an autonomous model (one without forcing; required
    /// there, refused for a forced model, which samples once per forcing period).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sample_interval: Option<f64>,
    /// Last samples per instance searched for distinct points (the apparent period),
    /// 2..=min(samples, 1024); default: 64, or `samples` when fewer (filled in by
    /// `validate`, so a short run need not set it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tail: Option<u32>,
}

mod defaults {
    use super::{InitialStates, NamedStart};
    pub fn x0() -> InitialStates {
        InitialStates::Named(NamedStart::Rest)
    }
    pub fn transient_periods() -> u32 {
        1000
    }
    pub fn samples() -> u32 {
        300
    }
    pub fn steps_per_period() -> u32 {
        400
    }
    pub fn bins() -> u32 {
        600
    }
    pub fn tail(samples: u32) -> u32 {
        64u32.min(samples).max(2)
    }
}

impl Spec {
    /// Checks every field against `model` at parameter values `values` (`maglev`: the
    /// maglev parameters and variant, whose every column must also be a valid suspension);
    /// errors name `plot.<field>`.
    pub fn validate(
        mut self,
        model: &Arc<Model>,
        values: &[f64],
        maglev: Option<(&Params, Variant)>,
    ) -> Result<Spec> {
        if let Some((params, _)) = maglev {
            super::reject_pulse_inputs(params, "bifurcation")?;
        }
        self.x.validate("plot.x", model, 2, MAX_COLUMNS)?;
        super::check_sample_interval(model, self.sample_interval)?;
        let first = model.observables().first().map(|o| o.name.name.clone());
        let observable = self.observable.take().or(first).unwrap_or_default();
        model.observable_index(&observable).map_err(|e| match e {
            Error::Invalid { message, .. } => Error::invalid("plot.observable", message),
            e => e,
        })?;
        self.observable = Some(observable);
        self.x0_states().validate("plot.x0", model)?;
        match &self.x0 {
            InitialStates::Named(_) => {}
            InitialStates::List(v) => {
                check_range("plot.x0 (number of states)", v.len() as f64, 1.0, 64.0)?;
            }
            InitialStates::Grid(g) => {
                for (k, c) in g.counts.iter().enumerate() {
                    check_range(&format!("plot.x0.counts[{k}]"), *c as f64, 1.0, 64.0)?;
                }
                let n: u32 = g.counts.iter().product();
                check_range("plot.x0.counts (product)", n as f64, 1.0, 1024.0)?;
            }
        }
        super::check_transient_periods(self.transient_periods)?;
        check_range("plot.samples", self.samples as f64, 1.0, 1e5)?;
        let max_n = crate::gpu::layout::TABLE_LEN as f64;
        check_range(
            "plot.steps_per_period",
            self.steps_per_period as f64,
            8.0,
            max_n,
        )?;
        check_range("plot.bins", self.bins as f64, 2.0, 4096.0)?;
        // The sweep's own limits (histogram cells ...), named as the scene names them.
        self.sweep(model, values)
            .1
            .validate("plot", model, self.x.steps)?;
        let max_tail = self.samples.clamp(2, 1024) as f64;
        let tail = *self.tail.get_or_insert(defaults::tail(self.samples));
        if !(2.0..=max_tail).contains(&(tail as f64)) {
            return Err(Error::OutOfRange {
                field: "plot.tail".into(),
                value: tail.to_string(),
                allowed: format!("2..={max_tail}, at most plot.samples and 1024"),
            });
        }
        if let Some([lo, hi]) = self.y_range {
            check_range("plot.y_range[0]", lo, -1e9, 1e9)?;
            check_range("plot.y_range[1]", hi, -1e9, 1e9)?;
            if lo >= hi {
                return Err(Error::invalid(
                    "plot.y_range",
                    format!("[{lo}, {hi}] must be increasing (lo < hi)"),
                ));
            }
        }
        let instances = self.x.steps as u64 * self.x0_states().per_column() as u64;
        if instances > MAX_INSTANCES {
            return Err(Error::OutOfRange {
                field: "plot.x.steps".into(),
                value: format!("{instances} instances (columns x initial states)"),
                allowed: format!("at most {MAX_INSTANCES}"),
            });
        }
        if let Some((params, variant)) = maglev {
            let ix = self.x.index(model);
            for i in 0..self.x.steps {
                check_model(&params.with(ix, self.x.value(i)), variant, "plot.x.range")?;
            }
        }
        Ok(self)
    }

    fn x0_states(&self) -> X0 {
        match &self.x0 {
            InitialStates::Named(NamedStart::Rest) => X0::Rest,
            InitialStates::Named(NamedStart::Continue) => X0::Continue,
            InitialStates::List(v) => X0::List(v.clone()),
            InitialStates::Grid(g) => X0::Grid {
                lo: g.lo.clone(),
                hi: g.hi.clone(),
                counts: g.counts.clone(),
            },
        }
    }

    /// The index of the y observable in `model` (valid after `validate`).
    fn observable_index(&self, model: &Model) -> usize {
        let name = self.observable.as_deref().unwrap_or_default();
        model.observable_index(name).unwrap_or(0)
    }

    /// The sweep of `model` from parameter values `base` and the measure of this diagram.
    pub fn sweep(&self, model: &Arc<Model>, base: &[f64]) -> (Sweep, OrbitMeasure) {
        let sweep = Sweep {
            model: model.clone(),
            base: base.to_vec(),
            x: SweepAxis::new(
                model.param_index(&self.x.param).unwrap_or(0),
                self.x.range[0],
                self.x.range[1],
                self.x.steps,
            ),
            x0: self.x0_states(),
            sample_interval: self.sample_interval.unwrap_or(0.0),
        };
        let measure = OrbitMeasure {
            strobe: Strobe {
                steps_per_period: self.steps_per_period,
                transient_periods: self.transient_periods,
                samples: self.samples,
            },
            observable: self.observable_index(&sweep.model),
            bins: self.bins,
            y_range: self.y_range.map(|[lo, hi]| (lo, hi)),
            tail: self.tail(),
        };
        (sweep, measure)
    }

    /// Samples searched for distinct points (the default before `validate` fills it in).
    pub fn tail(&self) -> u32 {
        self.tail.unwrap_or_else(|| defaults::tail(self.samples))
    }

    /// Column edges: half a step beyond the first and last value.
    pub fn edges(&self) -> (f64, f64) {
        let half = 0.5 * (self.x.range[1] - self.x.range[0]) / (self.x.steps - 1) as f64;
        (self.x.range[0] - half, self.x.range[1] + half)
    }
}

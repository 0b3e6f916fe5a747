//! Parameter sweeps of any compiled model: the instance grid (axis x initial states), what
//! each instance measures, the result, and the CPU backend (`cpu`); the GPU backend is
//! `gpu::orbit`.

pub mod cpu;
pub mod lanes;
mod measure;
pub mod progress;
mod result;

pub use measure::{auto_range, bin_index, OrbitMeasure, AUTO_RANGE_TRIM, PILOT_MAX};
pub use progress::Progress;
pub use result::{distinct_points, ColumnSummary, OrbitResult, Status, PERIOD_TOL};

use crate::error::{Error, Result};
use crate::model::{check_range, Model};
use std::sync::Arc;

/// Most columns of an axis.
pub const MAX_COLUMNS: u32 = 1_000_000;
/// Most initial states per column.
pub const MAX_ICS: usize = 4096;
/// Most instances (columns x initial states) of one sweep.
pub const MAX_INSTANCES: u64 = 1 << 26;

/// One swept parameter: `steps` columns from `lo` to `hi`, or a part of such an axis
/// (`first` > 0 or `full` > `steps`: columns `first .. first + steps` of a `full`-column axis,
/// each with exactly the value it has in the whole axis; shards and tiles run parts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Index of the parameter in the model's `params()`.
    pub param: usize,
    /// Value of the first column of the whole axis (SI).
    pub lo: f64,
    /// Value of the last column of the whole axis (SI).
    pub hi: f64,
    /// Number of columns (of this part).
    pub steps: u32,
    /// Index in the whole axis of this part's column 0 (0 for a whole axis).
    pub first: u32,
    /// Columns of the whole axis (`steps` for a whole axis): the divisor of [`Axis::value`].
    pub full: u32,
}

impl Axis {
    /// A whole axis of `steps` columns from `lo` to `hi`.
    pub fn new(param: usize, lo: f64, hi: f64, steps: u32) -> Axis {
        Axis {
            param,
            lo,
            hi,
            steps,
            first: 0,
            full: steps,
        }
    }

    /// Columns `first .. first + steps` of this axis (relative to this part) as an axis of
    /// their own whose values are bit for bit those of the same columns here.
    pub fn part(&self, first: u32, steps: u32) -> Axis {
        Axis {
            steps,
            first: self.first + first,
            ..*self
        }
    }

    /// Value of column `c`: lo + (hi - lo) (first + c) / (full - 1); with a one-column
    /// whole axis, lo (the GPU receives these values from the host).
    pub fn value(&self, c: u32) -> f64 {
        if self.full <= 1 {
            return self.lo;
        }
        self.lo + (self.hi - self.lo) * (self.first + c) as f64 / (self.full - 1) as f64
    }

    /// Checks the parameter index, the column count and both ends against the range of
    /// `model`'s parameter; errors name `<path>.param`, `<path>.steps`, `<path>.range`.
    pub fn validate(&self, path: &str, model: &Model) -> Result<()> {
        let Some(spec) = model.params().get(self.param) else {
            return Err(Error::OutOfRange {
                field: format!("{path}.param"),
                value: self.param.to_string(),
                allowed: format!(
                    "0..{} (the parameters of model {})",
                    model.n_params(),
                    model.name()
                ),
            });
        };
        check_range(
            &format!("{path}.steps"),
            self.steps as f64,
            1.0,
            MAX_COLUMNS as f64,
        )?;
        if self.first as u64 + self.steps as u64 > self.full as u64 {
            return Err(Error::OutOfRange {
                field: format!("{path}.first"),
                value: format!(
                    "columns {}..{}",
                    self.first,
                    self.first as u64 + self.steps as u64
                ),
                allowed: format!("within the {} columns of the whole axis", self.full),
            });
        }
        let field = format!("{path}.range");
        check_range(&field, self.lo, spec.min, spec.max)?;
        check_range(&field, self.hi, spec.min, spec.max)
    }
}

/// Largest |component| of an initial state of a sweep or a scene kind that integrates
/// orbits from given states (time responses allow more).
pub const X0_BOUND: f64 = 1e3;

/// Initial states of every column, each with one value per model state.
#[derive(Debug, Clone, PartialEq)]
pub enum X0 {
    /// The origin (every state 0; the equilibrium of the maglev models).
    Rest,
    /// A grid over the box [lo, hi] with `counts[i]` values of component i
    /// (lo + (hi - lo) j / (count - 1); count 1 -> lo), component 0 varying slowest.
    Grid {
        /// Lower corner.
        lo: Vec<f64>,
        /// Upper corner.
        hi: Vec<f64>,
        /// Values per component.
        counts: Vec<u32>,
    },
    /// An explicit list.
    List(Vec<Vec<f64>>),
    /// Continuation (CPU only): sweep up, then down, starting each column from the last
    /// state of the previous one (from rest at either end; again from rest after a stop).
    Continue,
}

impl X0 {
    /// The initial states of one column, `n` values each (for `Continue`, the starting
    /// state, rest).
    pub fn states(&self, n: usize) -> Vec<Vec<f64>> {
        match self {
            X0::Rest | X0::Continue => vec![vec![0.0; n]],
            X0::List(v) => v.clone(),
            X0::Grid { lo, hi, counts } => (0..self.per_column())
                .map(|mut k| {
                    let mut s = vec![0.0; counts.len()];
                    for i in (0..counts.len()).rev() {
                        let (c, j) = (counts[i], (k % counts[i] as usize) as u32);
                        k /= counts[i] as usize;
                        s[i] = match c <= 1 {
                            true => lo[i],
                            false => lo[i] + (hi[i] - lo[i]) * j as f64 / (c - 1) as f64,
                        };
                    }
                    s
                })
                .collect(),
        }
    }

    /// Instances per column: the number of states, or 2 (up and down) for `Continue`.
    pub fn per_column(&self) -> usize {
        match self {
            X0::Rest => 1,
            X0::Continue => 2,
            X0::List(v) => v.len(),
            X0::Grid { counts, .. } => counts.iter().map(|&c| c as usize).product(),
        }
    }

    /// Checks counts and that every state is a state of `model` within [`X0_BOUND`]
    /// ([`Model::check_state`]); errors name `<path>`, `<path>[i]` (a listed state),
    /// `<path>[i][k]` (a component), `<path>.lo` ...
    pub fn validate(&self, path: &str, model: &Model) -> Result<()> {
        match self {
            X0::Rest | X0::Continue => Ok(()),
            X0::List(v) => {
                if v.is_empty() || v.len() > MAX_ICS {
                    return Err(Error::OutOfRange {
                        field: path.to_string(),
                        value: format!("{} states", v.len()),
                        allowed: format!("1..={MAX_ICS} states"),
                    });
                }
                for (i, s) in v.iter().enumerate() {
                    model.check_state(&format!("{path}[{i}]"), s, X0_BOUND)?;
                }
                Ok(())
            }
            X0::Grid { lo, hi, counts } => {
                model.check_state(&format!("{path}.lo"), lo, X0_BOUND)?;
                model.check_state(&format!("{path}.hi"), hi, X0_BOUND)?;
                model.check_state_count(&format!("{path}.counts"), counts.len())?;
                let n: u64 = counts.iter().map(|&c| c as u64).product();
                if counts.contains(&0) || n > MAX_ICS as u64 {
                    return Err(Error::OutOfRange {
                        field: format!("{path}.counts"),
                        value: format!("{counts:?}"),
                        allowed: format!("each >= 1, product <= {MAX_ICS}"),
                    });
                }
                Ok(())
            }
        }
    }
}

/// A one-dimensional sweep of a compiled model: the base parameter values, the axis, the
/// initial states and, for an autonomous model, the time between samples. Instance `i` is
/// column `i / ics`, initial state `i % ics`.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The model (bundled or read from a file).
    pub model: Arc<Model>,
    /// Parameter values of every column except the swept one, in the model's order.
    pub base: Vec<f64>,
    /// The swept parameter.
    pub x: Axis,
    /// Initial states of each column.
    pub x0: X0,
    /// Model time between two samples of an autonomous model (a forced model samples once
    /// per forcing period and ignores this).
    pub sample_interval: f64,
}

impl Sweep {
    /// Parameter values of column `c`.
    pub fn values(&self, c: u32) -> Vec<f64> {
        let mut v = self.base.clone();
        v[self.x.param] = self.x.value(c);
        v
    }

    /// The initial states of one column ([`X0::states`] in the model's dimension).
    pub fn states(&self) -> Vec<Vec<f64>> {
        self.x0.states(self.model.n_states())
    }

    /// Instances per column.
    pub fn ics(&self) -> usize {
        self.x0.per_column()
    }

    /// Number of instances (columns x initial states).
    pub fn instances(&self) -> usize {
        self.x.steps as usize * self.ics()
    }

    /// Checks the base values against the model's ranges, the axis, the initial states and
    /// the instance count; errors name `params.NAME`, `<path>.x`, `<path>.x0`.
    pub fn validate(&self, path: &str) -> Result<()> {
        self.model.check(&self.base)?;
        self.x.validate(&format!("{path}.x"), &self.model)?;
        self.x0.validate(&format!("{path}.x0"), &self.model)?;
        let n = self.instances() as u64;
        if n > MAX_INSTANCES {
            return Err(Error::OutOfRange {
                field: format!("{path}.x.steps"),
                value: format!("{} columns x {} initial states", self.x.steps, self.ics()),
                allowed: format!("at most {MAX_INSTANCES} instances"),
            });
        }
        Ok(())
    }
}

//! Parameter sweeps: the instance grid (axis x initial states), what each instance measures,
//! the result, and the CPU backend (`cpu`); the GPU backend is `gpu::orbit`.

pub mod cpu;
pub mod lanes;
mod measure;
pub mod progress;
mod result;

pub use measure::{auto_range, bin_index, Observable, OrbitMeasure, AUTO_RANGE_TRIM, PILOT_MAX};
pub use progress::Progress;
pub use result::{distinct_points, ColumnSummary, OrbitResult, Status, PERIOD_TOL};

use crate::error::{Error, Result};
use crate::model::{check_range, Params, State, Variant, NP, PARAMS};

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
    /// Index of the parameter in `PARAMS`.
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

    /// Checks the parameter index, the column count and both ends against the parameter's
    /// range; errors name `<path>.param`, `<path>.steps`, `<path>.range`.
    pub fn validate(&self, path: &str) -> Result<()> {
        if self.param >= NP {
            return Err(Error::OutOfRange {
                field: format!("{path}.param"),
                value: self.param.to_string(),
                allowed: format!("0..{NP}"),
            });
        }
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
        let spec = &PARAMS[self.param];
        let field = format!("{path}.range");
        check_range(&field, self.lo, spec.min, spec.max)?;
        check_range(&field, self.hi, spec.min, spec.max)
    }
}

/// Initial states of every column.
#[derive(Debug, Clone, PartialEq)]
pub enum X0 {
    /// The equilibrium (0, 0, 0, 0).
    Rest,
    /// A grid over the box [lo, hi] with `counts[i]` values of component i
    /// (lo + (hi - lo) j / (count - 1); count 1 -> lo), component 0 varying slowest.
    Grid {
        /// Lower corner.
        lo: State,
        /// Upper corner.
        hi: State,
        /// Values per component.
        counts: [u32; 4],
    },
    /// An explicit list.
    List(Vec<State>),
    /// Continuation (CPU only): sweep up, then down, starting each column from the last
    /// state of the previous one (from rest at either end; again from rest after a stop).
    Continue,
}

impl X0 {
    /// The initial states of one column (for `Continue`, the starting state, rest).
    pub fn states(&self) -> Vec<State> {
        match self {
            X0::Rest | X0::Continue => vec![State::zeros()],
            X0::List(v) => v.clone(),
            X0::Grid { lo, hi, counts } => {
                let at = |i: usize, j: u32| {
                    if counts[i] <= 1 {
                        lo[i]
                    } else {
                        lo[i] + (hi[i] - lo[i]) * j as f64 / (counts[i] - 1) as f64
                    }
                };
                let mut out = Vec::new();
                for a in 0..counts[0] {
                    for b in 0..counts[1] {
                        for c in 0..counts[2] {
                            for d in 0..counts[3] {
                                out.push(State::new(at(0, a), at(1, b), at(2, c), at(3, d)));
                            }
                        }
                    }
                }
                out
            }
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

    /// Checks counts and finiteness; errors name `<path>`.
    pub fn validate(&self, path: &str) -> Result<()> {
        let finite = |s: &State| s.iter().all(|x| x.is_finite());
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
                match v.iter().position(|s| !finite(s)) {
                    Some(i) => Err(Error::invalid(
                        format!("{path}[{i}]"),
                        "states must be finite",
                    )),
                    None => Ok(()),
                }
            }
            X0::Grid { lo, hi, counts } => {
                if !finite(lo) || !finite(hi) {
                    return Err(Error::invalid(path, "grid corners must be finite"));
                }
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

/// A one-dimensional sweep: the model variant, the base parameters, the axis and the
/// initial states. Instance `i` is column `i / ics`, initial state `i % ics`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    /// Magnet model.
    pub variant: Variant,
    /// Parameters of every column except the swept one.
    pub base: Params,
    /// The swept parameter.
    pub x: Axis,
    /// Initial states of each column.
    pub x0: X0,
}

impl Sweep {
    /// Parameters of column `c`.
    pub fn params(&self, c: u32) -> Params {
        self.base.with(self.x.param, self.x.value(c))
    }

    /// Instances per column.
    pub fn ics(&self) -> usize {
        self.x0.per_column()
    }

    /// Number of instances (columns x initial states).
    pub fn instances(&self) -> usize {
        self.x.steps as usize * self.ics()
    }

    /// Checks the axis, the initial states and the instance count; errors name `<path>.x`,
    /// `<path>.x0`.
    pub fn validate(&self, path: &str) -> Result<()> {
        self.x.validate(&format!("{path}.x"))?;
        self.x0.validate(&format!("{path}.x0"))?;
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

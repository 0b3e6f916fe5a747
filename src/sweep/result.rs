//! The outcome of an orbit sweep: density histogram, per-instance status, extremes and tails.

use super::Axis;
use crate::model::{STATUS_DIVERGED, STATUS_RUNNING};

/// How an instance ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// It completed every period.
    Ok,
    /// It diverged (non-finite, or a bounded state beyond the model's bound) in forcing
    /// period `period` (counted from 0 at the start, transient included).
    Diverged {
        /// Forcing period of the event.
        period: u32,
    },
    /// One of the model's stop conditions (events) ended it in forcing period `period`
    /// (maglev full: rail contact).
    Event {
        /// The model's status code: 2, 3, ... in the order of its events
        /// ([`Model::status_name`](crate::model::Model::status_name) names it).
        code: u32,
        /// Forcing period of the event.
        period: u32,
    },
}

impl Status {
    /// The status of the model's status code `code` ([`STATUS_RUNNING`]: [`Status::Ok`],
    /// [`STATUS_DIVERGED`], an event's code) met in period `period`.
    pub fn from_code(code: u32, period: u32) -> Status {
        match code {
            STATUS_RUNNING => Status::Ok,
            STATUS_DIVERGED => Status::Diverged { period },
            code => Status::Event { code, period },
        }
    }

    /// The model's status code of this status (the inverse of [`Status::from_code`]).
    pub fn code(self) -> u32 {
        match self {
            Status::Ok => STATUS_RUNNING,
            Status::Diverged { .. } => STATUS_DIVERGED,
            Status::Event { code, .. } => code,
        }
    }

    /// The period in which it stopped; `None` for an instance that completed.
    pub fn stopped_in(self) -> Option<u32> {
        match self {
            Status::Ok => None,
            Status::Diverged { period } | Status::Event { period, .. } => Some(period),
        }
    }
}

/// Default tolerance for distinct stroboscopic points, relative to the y span of the diagram.
pub const PERIOD_TOL: f64 = 1e-4;

/// Result of an orbit sweep. Instance `i` is column `i / ics`, initial state `i % ics`
/// (for continuation, ic 0 is the upward and ic 1 the downward sweep).
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitResult {
    /// Columns of the axis.
    pub columns: u32,
    /// Instances per column.
    pub ics: usize,
    /// Histogram rows.
    pub bins: u32,
    /// Counts, `bins` rows x `columns`, row-major, row 0 = lowest y: index `row * columns + col`.
    /// Only samples of instances that completed are counted (stopped ones are never drawn).
    pub histogram: Vec<u32>,
    /// Continuation only: the histograms of the upward and downward sweeps.
    pub by_direction: Option<[Vec<u32>; 2]>,
    /// The y range of the rows (given or automatic).
    pub y_range: (f64, f64),
    /// Per instance: how it ended.
    pub status: Vec<Status>,
    /// Per instance: samples recorded (all of them unless it stopped).
    pub samples_taken: Vec<u32>,
    /// Per instance: samples outside the y range (recorded but not binned); 0 for stopped
    /// instances, none of whose samples are binned.
    pub out_of_range: Vec<u32>,
    /// Per instance: smallest and largest sample taken (before a stop too), `None` without
    /// samples.
    pub extent: Vec<Option<(f64, f64)>>,
    /// Per instance: the last samples (up to the measure's `tail`), oldest first.
    pub tail: Vec<Vec<f64>>,
    /// Instance-steps integrated (a stopped instance counts to the end of its last period).
    pub steps: u64,
}

/// Per-column summary of an orbit sweep (one CSV row).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ColumnSummary {
    /// Value of the swept parameter (SI).
    pub value: f64,
    /// Distinct stroboscopic points in the tails of the column's unstopped instances, up to
    /// [`PERIOD_TOL`] of the y span (the apparent period for a single attractor).
    pub distinct: usize,
    /// Smallest sample of the column's completed instances.
    pub min: Option<f64>,
    /// Largest sample of the column's completed instances.
    pub max: Option<f64>,
    /// Instances that completed.
    pub ok: usize,
    /// Instances that diverged.
    pub diverged: usize,
    /// Instances stopped by each event of the model, by event (index: status code - 2;
    /// as long as the largest code met needs).
    pub events: Vec<usize>,
    /// Samples outside the y range.
    pub out_of_range: u64,
}

/// Number of clusters of `values` whose neighbours (sorted) lie within `tol` of each other.
pub fn distinct_points(values: &[f64], tol: f64) -> usize {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    match v.first() {
        None => 0,
        Some(_) => 1 + v.windows(2).filter(|w| w[1] - w[0] > tol).count(),
    }
}

impl OrbitResult {
    /// Index of instance (column, ic).
    pub fn instance(&self, column: u32, ic: usize) -> usize {
        column as usize * self.ics + ic
    }

    /// Sum of all histogram counts.
    pub fn histogram_total(&self) -> u64 {
        self.histogram.iter().map(|&c| c as u64).sum()
    }

    /// Tolerance for distinct points: `PERIOD_TOL` of the y span.
    pub fn period_tolerance(&self) -> f64 {
        PERIOD_TOL * (self.y_range.1 - self.y_range.0)
    }

    /// Apparent period of instance `i`: the number of distinct points in its tail, if at most
    /// half the tail (else aperiodic or unresolved: `None`); `None` for stopped instances.
    pub fn apparent_period(&self, i: usize) -> Option<usize> {
        let tail = &self.tail[i];
        if self.status[i] != Status::Ok || tail.len() < 2 {
            return None;
        }
        let n = distinct_points(tail, self.period_tolerance());
        (n <= tail.len() / 2).then_some(n)
    }

    /// Summary of column `c` of `axis`.
    pub fn column_summary(&self, axis: &Axis, c: u32) -> ColumnSummary {
        let range = self.instance(c, 0)..self.instance(c, 0) + self.ics;
        let mut pooled = Vec::new();
        let mut s = ColumnSummary {
            value: axis.value(c),
            distinct: 0,
            min: None,
            max: None,
            ok: 0,
            diverged: 0,
            events: vec![],
            out_of_range: 0,
        };
        for i in range {
            match self.status[i] {
                Status::Ok => {
                    s.ok += 1;
                    pooled.extend_from_slice(&self.tail[i]);
                    if let Some((lo, hi)) = self.extent[i] {
                        s.min = Some(s.min.map_or(lo, |m: f64| m.min(lo)));
                        s.max = Some(s.max.map_or(hi, |m: f64| m.max(hi)));
                    }
                }
                Status::Diverged { .. } => s.diverged += 1,
                Status::Event { code, .. } => {
                    let k = code as usize - 2;
                    if s.events.len() <= k {
                        s.events.resize(k + 1, 0);
                    }
                    s.events[k] += 1;
                }
            }
            s.out_of_range += self.out_of_range[i] as u64;
        }
        s.distinct = distinct_points(&pooled, self.period_tolerance());
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: clusters counted by hand.
    #[test]
    fn distinct_points_counts_clusters() {
        assert_eq!(distinct_points(&[], 0.1), 0);
        assert_eq!(distinct_points(&[1.0, 1.05, 2.0, 1.0, 2.01], 0.1), 2);
        assert_eq!(distinct_points(&[3.0, 1.0, 2.0], 0.1), 3);
        assert_eq!(distinct_points(&[1.0, f64::NAN, 1.0], 0.1), 1);
    }

    /// Oracle: the model status codes of `model::generic` (0 running, 1 diverged, 2.. the
    /// events in file order); a column's events counted by hand.
    #[test]
    fn status_codes_round_trip_and_events_are_counted_by_code() {
        for st in [
            Status::Ok,
            Status::Diverged { period: 7 },
            Status::Event { code: 2, period: 3 },
            Status::Event { code: 3, period: 0 },
        ] {
            assert_eq!(
                Status::from_code(st.code(), st.stopped_in().unwrap_or(0)),
                st
            );
        }
        let r = OrbitResult {
            columns: 1,
            ics: 4,
            bins: 1,
            histogram: vec![0],
            by_direction: None,
            y_range: (0.0, 1.0),
            status: vec![
                Status::Event { code: 3, period: 1 },
                Status::Ok,
                Status::Event { code: 3, period: 2 },
                Status::Diverged { period: 0 },
            ],
            samples_taken: vec![0; 4],
            out_of_range: vec![0; 4],
            extent: vec![None; 4],
            tail: vec![vec![]; 4],
            steps: 0,
        };
        let c = r.column_summary(&Axis::new(0, 0.0, 1.0, 1), 0);
        assert_eq!((c.ok, c.diverged, c.events), (1, 1, vec![0, 2]));
    }
}

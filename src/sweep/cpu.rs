//! The CPU backend of orbit sweeps: rayon over instances, f64, built on
//! `analysis::orbit::strobe_samples` (the same protocol as `shaders/orbit.wgsl`).

use super::{auto_range, bin_index, OrbitMeasure, OrbitResult, Progress, Status, Sweep, X0};
use crate::analysis::orbit::{strobe_samples, Strobe};
use crate::error::Result;
use crate::integrate::Outcome;
use crate::model::{param_index, Maglev, State, Stop};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

/// Runs an orbit sweep on the CPU in f64 (rayon over instances; `X0::Continue` runs the
/// upward and the downward sweep side by side, each column after the previous one).
///
/// # Errors
/// Invalid sweep or measure (field named), or [`crate::Error::Interrupted`].
pub fn run_orbits(
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
) -> Result<OrbitResult> {
    sweep.validate("sweep")?;
    measure.validate("measure", sweep.x.steps)?;
    let job = Job::new(sweep, measure, progress)?;
    match sweep.x0 {
        X0::Continue => job.continuation(),
        _ => job.independent(),
    }
}

/// Running record of one instance's samples.
#[derive(Debug, Clone, Default)]
struct Acc {
    taken: u32,
    out_of_range: u32,
    extent: Option<(f64, f64)>,
    tail: Vec<f64>,
    status: Option<Status>,
    steps: u64,
}

impl Acc {
    fn push(&mut self, y: f64, tail_from: u32) {
        self.extent = Some(match self.extent {
            None => (y, y),
            Some((lo, hi)) => (lo.min(y), hi.max(y)),
        });
        if self.taken >= tail_from {
            self.tail.push(y);
        }
        self.taken += 1;
    }
}

/// The histogram shared by all threads.
struct Histogram {
    lo: f64,
    hi: f64,
    scale: f64,
    bins: u32,
    columns: u32,
    counts: Vec<AtomicU32>,
}

impl Histogram {
    fn new(range: (f64, f64), bins: u32, columns: u32) -> Histogram {
        Histogram {
            lo: range.0,
            hi: range.1,
            scale: bins as f64 / (range.1 - range.0),
            bins,
            columns,
            counts: (0..bins as usize * columns as usize)
                .map(|_| AtomicU32::new(0))
                .collect(),
        }
    }

    /// Bins every value of `ys` into column `col`; returns how many lie outside the range.
    fn add_all(&self, col: u32, ys: &[f64]) -> u32 {
        let mut outside = 0;
        for &y in ys {
            match bin_index(y, self.lo, self.hi, self.scale, self.bins) {
                Some(b) => {
                    self.counts[(b * self.columns + col) as usize].fetch_add(1, Ordering::Relaxed);
                }
                None => outside += 1,
            }
        }
        outside
    }

    fn into_counts(self) -> Vec<u32> {
        self.counts.into_iter().map(AtomicU32::into_inner).collect()
    }
}

struct Job<'a> {
    sweep: &'a Sweep,
    measure: &'a OrbitMeasure,
    progress: &'a Progress,
    c0: usize,
    n: u32,
    pilot: u32,
    tail_from: u32,
}

impl<'a> Job<'a> {
    fn new(sweep: &'a Sweep, measure: &'a OrbitMeasure, progress: &'a Progress) -> Result<Job<'a>> {
        let s = &measure.strobe;
        Ok(Job {
            sweep,
            measure,
            progress,
            c0: param_index("c0")?,
            n: s.steps_per_period,
            pilot: measure.pilot(),
            tail_from: s.samples - measure.tail,
        })
    }

    fn model(&self, col: u32) -> (Maglev, f64) {
        let p = self.sweep.params(col);
        (Maglev::new(self.sweep.variant, &p), p.values[self.c0])
    }

    fn strobe(&self, transient_periods: u32, samples: u32) -> Strobe {
        Strobe {
            steps_per_period: self.n,
            transient_periods,
            samples,
        }
    }

    /// Status after `strobe_samples`: periods are counted from `offset`.
    fn status(&self, m: &Maglev, outcome: Outcome, offset: u32) -> Option<Status> {
        match outcome {
            Outcome::Completed => None,
            Outcome::Stopped { stop, t } => {
                // t = p T + (k + 1) h with 0 <= k < N: p is recovered robustly below.
                let p = (t / m.c.period() - 0.5 / self.n as f64).floor() as u32 + offset;
                Some(match stop {
                    Stop::Diverged => Status::Diverged { period: p },
                    Stop::Contact => Status::Contact { period: p },
                })
            }
        }
    }

    fn total_steps(&self) -> u64 {
        let s = &self.measure.strobe;
        self.sweep.instances() as u64
            * self.n as u64
            * (s.transient_periods as u64 + s.samples as u64)
    }

    fn range(&self, pilots: impl IntoIterator<Item = Option<(f64, f64)>>) -> (f64, f64) {
        self.measure
            .y_range
            .unwrap_or_else(|| auto_range(pilots.into_iter().flatten()))
    }

    /// Every instance on its own: transient and pilot samples, the range, then the rest.
    fn independent(&self) -> Result<OrbitResult> {
        let ics = self.sweep.x0.states();
        let s = self.measure.strobe;
        let bar = self.progress.bar(self.total_steps(), "cpu");
        let pilot = self.pilot;
        // Pass A: transient + pilot samples (skipped when the range is given).
        let pass_a: Vec<Option<(Acc, Vec<f64>, State)>> = (0..self.sweep.instances())
            .into_par_iter()
            .map(|i| {
                if self.progress.cancelled() {
                    return None;
                }
                let (col, x0) = ((i / ics.len()) as u32, ics[i % ics.len()]);
                let mut acc = Acc::default();
                if pilot == 0 {
                    return Some((acc, Vec::new(), x0));
                }
                let (m, c0) = self.model(col);
                let (samples, outcome) =
                    strobe_samples(&m, x0, &self.strobe(s.transient_periods, pilot));
                let obs: Vec<f64> = samples
                    .iter()
                    .map(|x| self.measure.observable.value(c0, x))
                    .collect();
                obs.iter().for_each(|&y| acc.push(y, self.tail_from));
                acc.status = self.status(&m, outcome, 0);
                let last = samples.last().copied().unwrap_or(x0);
                if let Some(st) = acc.status {
                    acc.steps = self.stopped_steps(st);
                }
                bar.inc(self.n as u64 * (s.transient_periods + pilot) as u64);
                Some((acc, obs, last))
            })
            .collect();
        self.progress.check()?;
        let pass_a: Vec<(Acc, Vec<f64>, State)> = pass_a.into_iter().flatten().collect();
        // The range from the pilot samples of the instances still running after them.
        let range = self.range(
            pass_a
                .iter()
                .filter(|(a, _, _)| a.status.is_none())
                .map(|(a, _, _)| a.extent),
        );
        let hist = Histogram::new(range, self.measure.bins, self.sweep.x.steps);
        // Pass B: the remaining samples; then the pilot and the remaining samples are binned
        // if the instance completed (samples of stopped instances are never drawn).
        let accs: Vec<Option<Acc>> = pass_a
            .into_par_iter()
            .enumerate()
            .map(|(i, (mut acc, obs, start))| {
                if self.progress.cancelled() {
                    return None;
                }
                let col = (i / ics.len()) as u32;
                if acc.status.is_some() {
                    return Some(acc);
                }
                if s.samples == pilot {
                    acc.out_of_range = hist.add_all(col, &obs);
                    return Some(acc);
                }
                let (m, c0) = self.model(col);
                let (transient, offset) = if pilot == 0 {
                    (s.transient_periods, 0)
                } else {
                    (0, s.transient_periods + pilot)
                };
                let (samples, outcome) =
                    strobe_samples(&m, start, &self.strobe(transient, s.samples - pilot));
                let rest: Vec<f64> = samples
                    .iter()
                    .map(|x| self.measure.observable.value(c0, x))
                    .collect();
                rest.iter().for_each(|&y| acc.push(y, self.tail_from));
                acc.status = self.status(&m, outcome, offset);
                match acc.status {
                    Some(st) => acc.steps = self.stopped_steps(st),
                    None => acc.out_of_range = hist.add_all(col, &obs) + hist.add_all(col, &rest),
                }
                bar.inc(self.n as u64 * (transient + s.samples - pilot) as u64);
                Some(acc)
            })
            .collect();
        bar.finish_and_clear();
        self.progress.check()?;
        Ok(self.finish(accs.into_iter().flatten().collect(), hist, None))
    }

    fn stopped_steps(&self, st: Status) -> u64 {
        match st {
            Status::Ok => 0,
            Status::Diverged { period } | Status::Contact { period } => {
                (period as u64 + 1) * self.n as u64
            }
        }
    }

    /// Continuation: the upward and the downward sweep, each column starting from the last
    /// state of the previous one (from rest at the start and after a stop).
    fn continuation(&self) -> Result<OrbitResult> {
        let cols = self.sweep.x.steps;
        let s = self.measure.strobe;
        let bar = self.progress.bar(self.total_steps(), "cpu continuation");
        let run = |order: Vec<u32>| -> Vec<(Acc, Vec<f64>)> {
            let mut out = vec![(Acc::default(), Vec::new()); cols as usize];
            let mut x = State::zeros();
            for col in order {
                if self.progress.cancelled() {
                    break;
                }
                let (m, c0) = self.model(col);
                let (samples, outcome) =
                    strobe_samples(&m, x, &self.strobe(s.transient_periods, s.samples));
                let mut acc = Acc::default();
                let obs: Vec<f64> = samples
                    .iter()
                    .map(|x| self.measure.observable.value(c0, x))
                    .collect();
                obs.iter().for_each(|&y| acc.push(y, self.tail_from));
                acc.status = self.status(&m, outcome, 0);
                x = match acc.status {
                    None => *samples.last().unwrap_or(&State::zeros()),
                    Some(st) => {
                        acc.steps = self.stopped_steps(st);
                        State::zeros()
                    }
                };
                bar.inc(self.n as u64 * (s.transient_periods + s.samples) as u64);
                out[col as usize] = (acc, obs);
            }
            out
        };
        let (up, down) = rayon::join(
            || run((0..cols).collect()),
            || run((0..cols).rev().collect()),
        );
        bar.finish_and_clear();
        self.progress.check()?;
        // The same range rule as the independent runs: the pilot samples of the instances
        // still running after them.
        let pilot = self.pilot as usize;
        let running_after_pilot = |a: &Acc| match a.status {
            None => true,
            Some(Status::Diverged { period } | Status::Contact { period }) => {
                period >= s.transient_periods + self.pilot
            }
            Some(Status::Ok) => true,
        };
        let pilot_extent = |obs: &Vec<f64>| {
            obs[..pilot.min(obs.len())]
                .iter()
                .fold(None, |e: Option<(f64, f64)>, &y| {
                    Some(e.map_or((y, y), |(a, b)| (a.min(y), b.max(y))))
                })
        };
        let range = self.range(
            up.iter()
                .chain(&down)
                .filter(|(a, _)| running_after_pilot(a))
                .map(|(_, o)| pilot_extent(o)),
        );
        let hist = Histogram::new(range, self.measure.bins, cols);
        let mut dirs = Vec::new();
        let mut accs = vec![Acc::default(); 2 * cols as usize];
        for (d, runs) in [up, down].into_iter().enumerate() {
            let own = Histogram::new(range, self.measure.bins, cols);
            for (col, (mut acc, obs)) in runs.into_iter().enumerate() {
                if acc.status.is_none() {
                    own.add_all(col as u32, &obs);
                    acc.out_of_range = hist.add_all(col as u32, &obs);
                }
                accs[2 * col + d] = acc;
            }
            dirs.push(own.into_counts());
        }
        let down = dirs.pop().unwrap_or_default();
        let up = dirs.pop().unwrap_or_default();
        Ok(self.finish(accs, hist, Some([up, down])))
    }

    fn finish(
        &self,
        accs: Vec<Acc>,
        hist: Histogram,
        by_direction: Option<[Vec<u32>; 2]>,
    ) -> OrbitResult {
        let s = &self.measure.strobe;
        let full = self.n as u64 * (s.transient_periods as u64 + s.samples as u64);
        OrbitResult {
            columns: self.sweep.x.steps,
            ics: self.sweep.ics(),
            bins: self.measure.bins,
            y_range: (hist.lo, hist.hi),
            histogram: hist.into_counts(),
            by_direction,
            status: accs
                .iter()
                .map(|a| a.status.unwrap_or(Status::Ok))
                .collect(),
            samples_taken: accs.iter().map(|a| a.taken).collect(),
            out_of_range: accs.iter().map(|a| a.out_of_range).collect(),
            extent: accs.iter().map(|a| a.extent).collect(),
            steps: accs
                .iter()
                .map(|a| if a.status.is_some() { a.steps } else { full })
                .sum(),
            tail: accs.into_iter().map(|a| a.tail).collect(),
        }
    }
}

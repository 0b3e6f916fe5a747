//! The CPU backend of orbit sweeps of a compiled model, f64: independent instances
//! [`LANES`] at a time on the lanes path ([`LaneGroup`]), rayon over the lane groups;
//! continuation on the scalar reference (`analysis::orbit::model_strobe`, the same protocol
//! as `shaders/orbit.wgsl`, which the lanes path equals bit for bit).

use super::lanes::{LaneGroup, LANES};
use super::{auto_range, bin_index, OrbitMeasure, OrbitResult, Progress, Status, Sweep, X0};
use crate::analysis::orbit::{model_strobe, sample_period, trig_table, ModelOrbit};
use crate::error::Result;
use crate::model::Model;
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
    measure.validate("measure", &sweep.model, sweep.x.steps)?;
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
    model: &'a Model,
    /// Parameter values of each column, in the model's order.
    columns: Vec<Vec<f64>>,
    /// RK4 step of each column.
    h: Vec<f64>,
    /// Initial states of each column.
    x0: Vec<Vec<f64>>,
    /// Index of the sampled observable.
    obs: usize,
    table: Vec<[f64; 2]>,
    n: u32,
    pilot: u32,
    tail_from: u32,
}

/// One instance's record between the two passes.
struct Part {
    acc: Acc,
    obs: Vec<f64>,
    x: Vec<f64>,
}

impl<'a> Job<'a> {
    fn new(sweep: &'a Sweep, measure: &'a OrbitMeasure, progress: &'a Progress) -> Result<Job<'a>> {
        let s = &measure.strobe;
        let model = &*sweep.model;
        let columns: Vec<Vec<f64>> = (0..sweep.x.steps).map(|c| sweep.values(c)).collect();
        let h = columns
            .iter()
            .map(|v| {
                let period = sample_period(&model.evaluator(v), sweep.sample_interval)?;
                Ok(period / s.steps_per_period as f64)
            })
            .collect::<Result<_>>()?;
        Ok(Job {
            sweep,
            measure,
            progress,
            model,
            columns,
            h,
            x0: sweep.states(),
            obs: measure.observable,
            table: trig_table(s.steps_per_period, model.is_forced()),
            n: s.steps_per_period,
            pilot: measure.pilot(),
            tail_from: s.samples - measure.tail,
        })
    }

    /// The sweep status of a stop (the model's status code, global period).
    fn status(stop: Option<(u32, u32)>) -> Option<Status> {
        stop.map(|(code, period)| Status::from_code(code, period))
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

    /// Runs the instances `first..first + LANES` (the last one repeated past the end) from
    /// `start(i)` over `periods` = (first period, transient, samples); lanes for which
    /// `skip(i)` holds are frozen at once.
    fn lanes<'x>(
        &self,
        first: usize,
        start: impl Fn(usize) -> &'x [f64],
        skip: impl Fn(usize) -> bool,
        periods: (u32, u32, u32),
    ) -> [ModelOrbit; LANES] {
        let ics = self.x0.len();
        let last = self.sweep.instances() - 1;
        let at = |l: usize| (first + l).min(last);
        let col = |l: usize| at(l) / ics;
        let mut g = LaneGroup::new(
            self.model,
            std::array::from_fn(|l| self.columns[col(l)].as_slice()),
            std::array::from_fn(|l| self.h[col(l)]),
            std::array::from_fn(|l| start(at(l))),
        );
        for l in 0..LANES {
            if first + l > last || skip(first + l) {
                g.freeze(l);
            }
        }
        g.run(&self.table, periods, self.obs)
    }

    /// Every instance on its own: transient and pilot samples, the range, then the rest;
    /// LANES instances at a time, rayon over the lane groups.
    fn independent(&self) -> Result<OrbitResult> {
        let ics = self.x0.len();
        let total = self.sweep.instances();
        let s = self.measure.strobe;
        let bar = self.progress.bar(self.total_steps(), "cpu");
        let pilot = self.pilot;
        let groups = total.div_ceil(LANES);
        let width = |c: usize| LANES.min(total - c * LANES) as u64;
        // Pass A: transient + pilot samples (skipped when the range is given).
        let pass_a: Vec<Option<Vec<Part>>> = (0..groups)
            .into_par_iter()
            .map(|c| {
                if self.progress.cancelled() {
                    return None;
                }
                let first = c * LANES;
                let parts = (first..(first + LANES).min(total)).map(|i| Part {
                    acc: Acc::default(),
                    obs: Vec::new(),
                    x: self.x0[i % ics].clone(),
                });
                if pilot == 0 {
                    return Some(parts.collect());
                }
                let runs = self.lanes(
                    first,
                    |i| self.x0[i % ics].as_slice(),
                    |_| false,
                    (0, s.transient_periods, pilot),
                );
                let parts = parts
                    .zip(runs)
                    .map(|(mut part, run)| {
                        run.samples
                            .iter()
                            .for_each(|&y| part.acc.push(y, self.tail_from));
                        part.acc.status = Self::status(run.stop);
                        if let Some(st) = part.acc.status {
                            part.acc.steps = self.stopped_steps(st);
                        }
                        part.obs = run.samples;
                        part.x = run.x;
                        part
                    })
                    .collect();
                bar.inc(self.n as u64 * (s.transient_periods + pilot) as u64 * width(c));
                Some(parts)
            })
            .collect();
        self.progress.check()?;
        let pass_a: Vec<Part> = pass_a.into_iter().flatten().flatten().collect();
        // The range from the pilot samples of the instances still running after them.
        let range = self.range(
            pass_a
                .iter()
                .filter(|p| p.acc.status.is_none())
                .map(|p| p.acc.extent),
        );
        let hist = Histogram::new(range, self.measure.bins, self.sweep.x.steps);
        // Pass B: the remaining samples; then the pilot and the remaining samples are binned
        // if the instance completed (samples of stopped instances are never drawn).
        let (transient, offset) = if pilot == 0 {
            (s.transient_periods, 0)
        } else {
            (0, s.transient_periods + pilot)
        };
        let pass_a = &pass_a;
        let accs: Vec<Option<Vec<Acc>>> = (0..groups)
            .into_par_iter()
            .map(|c| {
                if self.progress.cancelled() {
                    return None;
                }
                let first = c * LANES;
                let parts = &pass_a[first..(first + LANES).min(total)];
                let bin = |i: usize, part: &Part, rest: &[f64]| {
                    let col = (i / ics) as u32;
                    hist.add_all(col, &part.obs) + hist.add_all(col, rest)
                };
                if s.samples == pilot || parts.iter().all(|p| p.acc.status.is_some()) {
                    let accs = parts.iter().enumerate().map(|(l, p)| {
                        let mut acc = p.acc.clone();
                        if acc.status.is_none() {
                            acc.out_of_range = bin(first + l, p, &[]);
                        }
                        acc
                    });
                    return Some(accs.collect());
                }
                let runs = self.lanes(
                    first,
                    |i| pass_a[i].x.as_slice(),
                    |i| pass_a[i].acc.status.is_some(),
                    (offset, transient, s.samples - pilot),
                );
                let accs = parts
                    .iter()
                    .zip(runs)
                    .enumerate()
                    .map(|(l, (p, run))| {
                        let mut acc = p.acc.clone();
                        if acc.status.is_some() {
                            return acc;
                        }
                        run.samples
                            .iter()
                            .for_each(|&y| acc.push(y, self.tail_from));
                        acc.status = Self::status(run.stop);
                        match acc.status {
                            Some(st) => acc.steps = self.stopped_steps(st),
                            None => acc.out_of_range = bin(first + l, p, &run.samples),
                        }
                        acc
                    })
                    .collect();
                bar.inc(self.n as u64 * (transient + s.samples - pilot) as u64 * width(c));
                Some(accs)
            })
            .collect();
        bar.finish_and_clear();
        self.progress.check()?;
        Ok(self.finish(accs.into_iter().flatten().flatten().collect(), hist, None))
    }

    fn stopped_steps(&self, st: Status) -> u64 {
        st.stopped_in()
            .map_or(0, |period| (period as u64 + 1) * self.n as u64)
    }

    /// Continuation: the upward and the downward sweep, each column starting from the last
    /// state of the previous one (from rest at the start and after a stop); the scalar
    /// reference path, one column after the other.
    fn continuation(&self) -> Result<OrbitResult> {
        let cols = self.sweep.x.steps;
        let s = self.measure.strobe;
        let bar = self.progress.bar(self.total_steps(), "cpu continuation");
        let rest = vec![0.0; self.model.n_states()];
        let run = |order: Vec<u32>| -> Vec<(Acc, Vec<f64>)> {
            let mut out = vec![(Acc::default(), Vec::new()); cols as usize];
            let mut x = rest.clone();
            for col in order {
                if self.progress.cancelled() {
                    break;
                }
                let c = col as usize;
                let mut ev = self.model.evaluator(&self.columns[c]);
                let orbit = model_strobe(
                    &mut ev,
                    &x,
                    self.h[c],
                    &self.table,
                    (0, s.transient_periods, s.samples),
                    self.obs,
                );
                let mut acc = Acc::default();
                orbit
                    .samples
                    .iter()
                    .for_each(|&y| acc.push(y, self.tail_from));
                acc.status = Self::status(orbit.stop);
                x = match acc.status {
                    None => orbit.x,
                    Some(st) => {
                        acc.steps = self.stopped_steps(st);
                        rest.clone()
                    }
                };
                bar.inc(self.n as u64 * (s.transient_periods + s.samples) as u64);
                out[c] = (acc, orbit.samples);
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
        let running_after_pilot = |a: &Acc| {
            a.status
                .and_then(Status::stopped_in)
                .is_none_or(|period| period >= s.transient_periods + self.pilot)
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

//! Per-cell work of a chaos map of any model: the largest exponent, period and class from
//! every initial state of every cell, merged into one result per cell.
//! [`compute_model_cells`] is the one entry point; a backend (the CPU's lanes,
//! `LaneGroup::run_tangent`, or the GPU's `run_model_lyapunov`) reports one [`Instance`]
//! per (cell, initial state) and [`merge`] turns them into [`CellResult`]s.

use super::{Engine, Precision, RunContext};
use crate::analysis::lyapunov::{
    checked_instance, outcome, schedule, Class, Lyapunov, LyapunovSpec,
};
use crate::analysis::orbit::trig_table;
use crate::error::{Error, Result};
use crate::gpu::{run_model_lyapunov, ModelCells};
use crate::model::Model;
use crate::scene::plot::chaos_map::Spec;
use crate::scene::Scene;
use crate::sweep::lanes::{LaneGroup, LANES};
use crate::sweep::Progress;
use rayon::prelude::*;
use std::sync::atomic::Ordering;
use std::sync::Arc;

/// What every cell of a map of any model computes; the same for every backend.
#[derive(Debug, Clone, Copy)]
pub struct ModelJob<'a> {
    /// The model.
    pub model: &'a Model,
    /// Initial states, `model.n_states()` values each, each started at time 0.
    pub x0: &'a [f64],
    /// Model time between two samples of an autonomous model (a forced one samples once
    /// per forcing period).
    pub sample_interval: f64,
    /// Step, transient, averaging window, period search and dead band.
    pub spec: &'a LyapunovSpec,
    /// Two periodic attractors of equal period are the same when the bounding boxes of their
    /// samples agree to `attractor_tol` times the attractor size.
    pub attractor_tol: f64,
}

/// One initial state's outcome, as a backend reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    /// Largest exponent, 1/(model time) (NaN for a stopped instance).
    pub lle: f64,
    /// Period / class, or the stop.
    pub class: Class,
    /// Component-wise minimum of the samples of the averaging window.
    pub lo: Vec<f64>,
    /// Component-wise maximum of the same samples.
    pub hi: Vec<f64>,
}

/// Merged outcome of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellResult {
    /// Largest exponent over the bounded instances, 1/(model time) (NaN when none stayed
    /// bounded).
    pub lle: f64,
    /// The same in 1/s.
    pub lle_per_s: f64,
    /// Class of the instance with the largest exponent; the stop of the first instance when
    /// none stayed bounded.
    pub class: Class,
    /// Distinct bounded attractors reached from the cell's initial states.
    pub attractors: usize,
    /// Initial states whose orbit met a stop condition (diverged, touched the rail).
    pub escaped: usize,
}

impl CellResult {
    /// The detected period, if the cell's class is periodic.
    pub fn period(&self) -> Option<usize> {
        match self.class {
            Class::Period(k) => Some(k),
            _ => None,
        }
    }
}

/// Results of all cells and the backend that produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct CellRun {
    /// One result per cell, in the order of the cells given.
    pub results: Vec<CellResult>,
    /// What ran, for provenance (`Engine::describe`), e.g. "cpu (f64, rayon)".
    pub backend_used: String,
    /// Floating-point precision of the run: "f32" or "f64".
    pub precision_used: &'static str,
}

/// Computes every cell on `engine`: `cells` holds `job.model.n_params()` values per cell.
///
/// The CPU path is f64 on SIMD lanes, rayon over groups of [`LANES`] instances, with a
/// progress bar when `ctx.progress` and `ctx.cancel` checked before every group. The GPU path runs every instance in the engine's
/// precision (`gpu::run_model_lyapunov`), with a progress bar over instance-steps and
/// `ctx.cancel` checked between dispatches.
///
/// # Errors
/// [`Error::Interrupted`] when `ctx.cancel` is set; [`Error::Invalid`] without initial
/// states; [`Error::OutOfRange`] for an invalid `job.spec` or parameter value or, on the
/// GPU, for what its kernel cannot do (the field named `plot.<field>`); GPU failures.
pub fn compute_model_cells(
    cells: &[f64],
    job: &ModelJob,
    engine: &Engine,
    ctx: &RunContext,
) -> Result<CellRun> {
    let (ns, np) = (job.model.n_states(), job.model.n_params());
    if job.x0.is_empty() || !job.x0.len().is_multiple_of(ns) {
        return Err(Error::invalid(
            "x0",
            format!(
                "give at least one initial state of {ns} values (model {})",
                job.model.name()
            ),
        ));
    }
    let (results, precision_used) = match engine {
        Engine::Cpu => (cpu_cells(cells, job, ctx)?, "f64"),
        Engine::Gpu {
            ctx: gpu,
            precision,
            tuning,
        } => {
            let run = ModelCells {
                model: job.model,
                cells,
                x0: job.x0,
                sample_interval: job.sample_interval,
                spec: job.spec,
            };
            let progress = Progress {
                visible: ctx.progress,
                cancel: Some(ctx.cancel.clone()),
            };
            let out =
                run_model_lyapunov(gpu, *precision, tuning, &run, &progress).map_err(in_plot)?;
            let ics = job.x0.len() / ns;
            let results = cells
                .chunks(np.max(1))
                .zip(out.chunks(ics))
                .map(|(v, inst)| {
                    let instances: Vec<Instance> = inst
                        .iter()
                        .map(|i| instance_in(&i.lyapunov, i.lo.clone(), i.hi.clone()))
                        .collect();
                    merge(&instances, time_scale(job.model, v), job.attractor_tol)
                })
                .collect();
            let name = match precision {
                Precision::F32 => "f32",
                Precision::F64 => "f64",
            };
            (results, name)
        }
    };
    Ok(CellRun {
        results,
        backend_used: engine.describe(),
        precision_used,
    })
}

/// Model time units per second at parameter point `v`.
fn time_scale(model: &Model, v: &[f64]) -> f64 {
    model.evaluator(v).time_scale()
}

/// A field named in an error of the GPU kernel, as the scene calls it (`plot.<field>`).
fn in_plot(e: Error) -> Error {
    match e {
        Error::OutOfRange {
            field,
            value,
            allowed,
        } if !field.starts_with("tuning.") => Error::OutOfRange {
            field: format!("plot.{field}"),
            value,
            allowed,
        },
        e => e,
    }
}

/// The CPU backend: every (cell, initial state) instance on the lanes path, [`LANES`] at a
/// time ([`LaneGroup::run_tangent`]: each lane equals `largest_lyapunov_samples` on its
/// instance bit for bit), rayon over the lane groups, merged per cell.
fn cpu_cells(cells: &[f64], job: &ModelJob, ctx: &RunContext) -> Result<Vec<CellResult>> {
    job.spec.validate()?;
    let model = job.model;
    let s = job.spec.strobe;
    let (ns, np) = (model.n_states(), model.n_params());
    let ics = job.x0.len() / ns;
    let n_cells = cells.len() / np.max(1);
    let cell = |c: usize| &cells[c * np..(c + 1) * np];
    // Each cell checked (the errors of `largest_lyapunov`), with its period and time scale.
    let points = (0..n_cells)
        .map(|c| {
            let (ev, period) = checked_instance(model, cell(c), job.sample_interval)?;
            Ok((period, ev.time_scale()))
        })
        .collect::<Result<Vec<_>>>()?;
    let table = trig_table(s.steps_per_period, model.is_forced());
    // The state and one tangent vector per instance, as `budget::scene_cost` counts.
    let per_instance =
        2 * s.steps_per_period as u64 * (s.transient_periods as u64 + s.samples as u64);
    let progress = Progress {
        visible: ctx.progress,
        cancel: None,
    };
    let total = n_cells * ics;
    let bar = progress.bar(total as u64 * per_instance, "cpu chaos map");
    let plan = |c: usize| schedule(job.spec, points[c].0, &table, 1);
    let groups = (0..total.div_ceil(LANES))
        .into_par_iter()
        .map(|k| {
            if ctx.cancel.load(Ordering::SeqCst) {
                return Err(Error::Interrupted);
            }
            let first = k * LANES;
            let at = |l: usize| (first + l).min(total - 1);
            let mut group = LaneGroup::<LANES>::new(
                model,
                std::array::from_fn(|l| cell(at(l) / ics)),
                std::array::from_fn(|l| plan(at(l) / ics).h),
                std::array::from_fn(|l| &job.x0[at(l) % ics * ns..][..ns]),
            );
            for l in total - first..LANES {
                group.freeze(l);
            }
            let p = plan(0);
            let runs = group.run_tangent(&table, (p.transient, p.samples), p.renorm, true);
            let instances: Vec<Instance> = runs
                .into_iter()
                .enumerate()
                .filter_map(|(l, run)| {
                    let (period, time_scale) = points[at(l) / ics];
                    let (run, samples) = outcome(run?, job.spec, period, ns, time_scale);
                    Some(instance_of(&run, &samples, ns))
                })
                .collect();
            bar.inc(instances.len() as u64 * per_instance);
            Ok(instances)
        })
        .collect::<Result<Vec<_>>>();
    bar.finish_and_clear();
    let instances: Vec<Instance> = groups?.into_iter().flatten().collect();
    Ok(instances
        .chunks(ics)
        .enumerate()
        .map(|(c, inst)| merge(inst, points[c].1, job.attractor_tol))
        .collect())
}

/// An instance from its outcome and its window's samples (`ns` states each): the box of
/// the samples.
fn instance_of(run: &Lyapunov, samples: &[f64], ns: usize) -> Instance {
    let (mut lo, mut hi) = (vec![f64::INFINITY; ns], vec![f64::NEG_INFINITY; ns]);
    for s in samples.chunks(ns) {
        for (k, &x) in s.iter().enumerate() {
            lo[k] = lo[k].min(x);
            hi[k] = hi[k].max(x);
        }
    }
    instance_in(run, lo, hi)
}

/// An instance from its outcome and the box [lo, hi] of its window's samples.
fn instance_in(run: &Lyapunov, lo: Vec<f64>, hi: Vec<f64>) -> Instance {
    match *run {
        Lyapunov::Bounded(r) => Instance {
            lle: r.lle,
            class: r.class,
            lo,
            hi,
        },
        Lyapunov::Stopped { stop, .. } => Instance {
            lle: f64::NAN,
            class: Class::from(stop),
            lo: vec![0.0; lo.len()],
            hi: vec![0.0; hi.len()],
        },
    }
}

/// Merges the instances of one cell (`time_scale`, model time units per second, converts
/// the exponent): the largest
/// exponent over the bounded ones, its class, the number of distinct bounded attractors
/// ([`same_attractor`]) and the number of escaped instances.
pub fn merge(instances: &[Instance], time_scale: f64, attractor_tol: f64) -> CellResult {
    let stopped = |i: &Instance| matches!(i.class, Class::Diverged | Class::Contact);
    let bounded: Vec<&Instance> = instances.iter().filter(|i| !stopped(i)).collect();
    let mut distinct: Vec<&Instance> = vec![];
    for i in &bounded {
        if !distinct.iter().any(|d| same_attractor(d, i, attractor_tol)) {
            distinct.push(i);
        }
    }
    let best = bounded.iter().max_by(|a, b| a.lle.total_cmp(&b.lle));
    let (lle, class) = match (best, instances.first()) {
        (Some(b), _) => (b.lle, b.class),
        (None, Some(first)) => (f64::NAN, first.class),
        (None, None) => (f64::NAN, Class::Diverged),
    };
    CellResult {
        lle,
        lle_per_s: lle * time_scale,
        class,
        attractors: distinct.len(),
        escaped: instances.len() - bounded.len(),
    }
}

/// Whether two bounded instances sit on the same attractor: periodic ones when their periods
/// are equal and their sample boxes agree to `tol` times the larger attractor size (the box
/// of a cycle's points is a property of the cycle, whatever point the orbit started on);
/// aperiodic ones (chaotic, quasi-periodic, long period) when their boxes overlap in every
/// component. The second rule only separates attractors in disjoint regions, so the count is
/// a lower bound where aperiodic attractors coexist.
pub fn same_attractor(a: &Instance, b: &Instance, tol: f64) -> bool {
    let periodic = |c: Class| matches!(c, Class::Period(_));
    match (periodic(a.class), periodic(b.class)) {
        (true, true) => {
            let amax = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let size = amax(&a.lo)
                .max(amax(&a.hi))
                .max(amax(&b.lo))
                .max(amax(&b.hi));
            let eps = tol * size.max(f64::MIN_POSITIVE);
            let near = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| (p - q).abs() <= eps);
            a.class == b.class && near(&a.lo, &b.lo) && near(&a.hi, &b.hi)
        }
        (false, false) => (0..a.lo.len()).all(|k| a.lo[k] <= b.hi[k] && b.lo[k] <= a.hi[k]),
        _ => false,
    }
}

/// What every cell of a map computes, owned (the borrowed form is [`MapJob::job`]).
#[derive(Debug, Clone)]
pub struct MapJob {
    /// The scene's model.
    pub model: Arc<Model>,
    /// The initial states, `model.n_states()` values each.
    pub x0: Vec<f64>,
    /// Model time between two samples of an autonomous model (0 for a forced one).
    pub sample_interval: f64,
    /// Step, transient, averaging window, period search and dead band.
    pub spec: LyapunovSpec,
    /// Tolerance for two periodic attractors to count as one.
    pub attractor_tol: f64,
}

impl MapJob {
    /// What every cell of the map `spec` of `scene` computes.
    pub fn new(scene: &Scene, spec: &Spec) -> MapJob {
        MapJob {
            model: scene.model.clone(),
            x0: spec.x0.states(scene.model.n_states()).concat(),
            sample_interval: spec.sample_interval.unwrap_or(0.0),
            spec: spec.lyapunov_spec(),
            attractor_tol: spec.attractor_tol,
        }
    }

    /// The job as the cell backends take it.
    pub fn job(&self) -> ModelJob<'_> {
        ModelJob {
            model: &self.model,
            x0: &self.x0,
            sample_interval: self.sample_interval,
            spec: &self.spec,
            attractor_tol: self.attractor_tol,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inst(lle: f64, class: Class, lo: f64, hi: f64) -> Instance {
        Instance {
            lle,
            class,
            lo: vec![lo; 4],
            hi: vec![hi; 4],
        }
    }

    /// Oracle: the merging rules applied by hand to synthetic instances.
    #[test]
    fn merge_counts_distinct_attractors_and_keeps_the_largest_exponent() {
        let p2a = inst(-0.05, Class::Period(2), 1.0, 27.0);
        let p2b = inst(-0.051, Class::Period(2), 1.0 + 1e-6, 27.0);
        let p2c = inst(-0.04, Class::Period(2), 3.0, 20.0);
        let p1 = inst(-0.02, Class::Period(1), 5.0, 5.0);
        let chaos1 = inst(0.06, Class::Chaotic, -20.0, 40.0);
        let chaos2 = inst(0.05, Class::QuasiPeriodic, 30.0, 50.0);
        let far = inst(0.01, Class::Chaotic, 60.0, 70.0);
        let gone = inst(f64::NAN, Class::Diverged, 0.0, 0.0);
        let r = merge(&[p2a.clone(), p2b, gone.clone(), p1], 2.0, 1e-3);
        assert_eq!((r.attractors, r.escaped), (2, 1));
        assert_eq!(r.class, Class::Period(1));
        assert_eq!(r.lle_per_s, -0.04);
        assert_eq!(merge(&[p2a.clone(), p2c], 1.0, 1e-3).attractors, 2);
        let r = merge(&[chaos1, chaos2, far, p2a], 1.0, 1e-3);
        assert_eq!((r.attractors, r.class, r.lle), (3, Class::Chaotic, 0.06));
        let r = merge(&[gone, inst(f64::NAN, Class::Contact, 0.0, 0.0)], 1.0, 1e-3);
        assert_eq!((r.attractors, r.escaped, r.class), (0, 2, Class::Diverged));
        assert!(r.lle.is_nan() && r.period().is_none());
    }
}

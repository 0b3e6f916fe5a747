//! Running a sweep in parts: the chunk loop with its checkpoint files, the pilot that fixes
//! a diagram's automatic y range, and one shard of a distributed run.

use super::orbit::{self, Columns};
use super::store::{self, Header};
use super::{
    cells, key, resume_dir, shard_dir, Part, DEFAULT_CHUNK_STEPS, PILOT_COLUMNS, TILE_BYTES,
};
use crate::analysis::orbit::Strobe;
use crate::engine::{
    compute_model_cells, tile_cells, Backend, CellRun, Engine, ModelJob, Ran, RunContext,
};
use crate::error::{Error, Result};
use crate::scene::Plot;
use crate::scene::{resolved_toml, Scene};
use crate::sweep::{auto_range, Axis, OrbitMeasure, Progress, Status, Sweep, X0};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// How a run is cut into chunks and where completed chunks are kept.
#[derive(Debug, Clone)]
pub struct Plan {
    /// [`super::key`] of the run.
    pub key: String,
    /// The resolved scene (without provenance), kept in every chunk for `merge`.
    pub scene: String,
    /// The engine that runs it.
    pub ran: Ran,
    /// Folder of the checkpoint files; `None`: chunks stay in memory.
    pub dir: Option<PathBuf>,
    /// Instance-steps per chunk.
    pub chunk_steps: f64,
    /// Say on stderr how many chunks were reused.
    pub verbose: bool,
    /// Whether the chunks hold `--points`.
    pub points: bool,
}

impl Plan {
    /// The plan of `scene` on `engine`: checkpointed under `ctx.resume` when set.
    ///
    /// # Errors
    /// When the resolved scene cannot be written as TOML.
    pub fn of(scene: &Scene, engine: &Engine, ctx: &RunContext) -> Result<Plan> {
        let text = resolved_toml(scene, &[])?;
        let ran = engine.ran();
        // Chunks with `--points` hold the states too: a run without them is another run.
        let points = if ctx.points { "\n--points" } else { "" };
        Ok(Plan {
            key: key(&format!("{text}{points}"), &ran.engine),
            scene: text,
            ran,
            dir: ctx
                .resume
                .as_ref()
                .map(|out| resume_dir(out, &scene.output)),
            chunk_steps: ctx.chunk_steps.unwrap_or(DEFAULT_CHUNK_STEPS),
            verbose: ctx.progress,
            points: ctx.points,
        })
    }

    fn header(&self, part: Part, range: &Range<u64>, total: u64, y: Option<(f64, f64)>) -> Header {
        Header {
            key: self.key.clone(),
            part: part.index,
            parts: part.count,
            first: range.start,
            count: range.end - range.start,
            total,
            engine: self.ran.engine.clone(),
            precision: self.ran.precision.clone(),
            y_range: y,
            scene: self.scene.clone(),
            payload_bytes: 0,
            crc32: 0,
        }
    }
}

/// Whether `h` is chunk `part` (covering `range` of `total`) of the run keyed `key`.
fn matches(h: &Header, key: &str, part: Part, range: &Range<u64>, total: u64) -> bool {
    h.key == key
        && h.part == part.index
        && h.parts == part.count
        && h.first == range.start
        && h.count == range.end - range.start
        && h.total == total
}

/// What a chunk loop runs and stores.
struct Chunked<'a, T> {
    plan: &'a Plan,
    /// Items (columns, cells) of the whole run, what they are and instance-steps per item.
    total: u64,
    items: &'static str,
    item_steps: f64,
    /// At least this many chunks (tiles that fit the GPU's bindings).
    min_parts: u64,
    y_range: Option<(f64, f64)>,
    run: &'a dyn Fn(Range<u64>, &Progress) -> Result<T>,
    encode: fn(&T) -> Vec<u8>,
    decode: &'a dyn Fn(&[u8]) -> std::result::Result<T, String>,
}

impl<T> Chunked<'_, T> {
    /// Runs every chunk in order (one bar over all of them), reusing the intact checkpoint
    /// files of this run and writing one for each chunk computed.
    fn run(&self, progress: &Progress, label: &str) -> Result<Vec<T>> {
        let by_steps = (self.total as f64 * self.item_steps / self.plan.chunk_steps).ceil();
        let parts = (by_steps as u64)
            .max(self.min_parts)
            .clamp(1, self.total.clamp(1, super::part::MAX_PARTS as u64))
            as u32;
        if parts == 1 {
            return Ok(vec![(self.run)(0..self.total, progress)?]);
        }
        let dir = self.plan.dir.as_deref();
        if let Some(d) = dir {
            std::fs::create_dir_all(d).map_err(|source| Error::Io {
                path: d.to_path_buf(),
                source,
            })?;
            if self.plan.verbose {
                eprintln!(
                    "checkpoint: {parts} chunks of at most {} {} in {} (the same command \
                     resumes after an interruption)",
                    self.total.div_ceil(parts as u64),
                    self.items,
                    d.display()
                );
            }
        }
        let bar = progress.bar((self.total as f64 * self.item_steps) as u64, label);
        let quiet = Progress {
            visible: false,
            cancel: progress.cancel.clone(),
        };
        let (mut out, mut reused) = (Vec::with_capacity(parts as usize), 0);
        for index in 0..parts {
            progress.check()?;
            let part = Part {
                index,
                count: parts,
            };
            let range = part.range(self.total);
            let steps = ((range.end - range.start) as f64 * self.item_steps) as u64;
            let path = dir.map(|d| d.join(store::file_name(index, parts)));
            let kept = path
                .as_deref()
                .and_then(|p| store::read(p).ok())
                .filter(|(h, _)| matches(h, &self.plan.key, part, &range, self.total))
                .and_then(|(_, payload)| (self.decode)(&payload).ok());
            let value = match kept {
                Some(v) => {
                    reused += 1;
                    v
                }
                None => {
                    let v = (self.run)(range.clone(), &quiet)?;
                    if let Some(p) = &path {
                        let header = self.plan.header(part, &range, self.total, self.y_range);
                        store::write(p, header, &(self.encode)(&v))?;
                    }
                    v
                }
            };
            bar.inc(steps);
            out.push(value);
        }
        bar.finish_and_clear();
        if reused > 0 && self.plan.verbose {
            eprintln!(
                "resumed: reused {reused} of {parts} chunks completed before, from {}",
                dir.map_or(String::new(), |d| d.display().to_string())
            );
        }
        Ok(out)
    }
}

/// Instance-steps of the whole sweep `sweep` under `m`.
pub fn sweep_steps(sweep: &Sweep, m: &OrbitMeasure) -> f64 {
    sweep.x.steps as f64 * column_steps(sweep, m)
}

/// Instance-steps of one column of `sweep` under `m`.
fn column_steps(sweep: &Sweep, m: &OrbitMeasure) -> f64 {
    let s = m.strobe;
    sweep.ics() as f64 * s.steps_per_period as f64 * (s.transient_periods + s.samples) as f64
}

/// The sweep of columns `range` of `sweep`.
fn columns(sweep: &Sweep, range: Range<u64>) -> Sweep {
    Sweep {
        x: sweep
            .x
            .part(range.start as u32, (range.end - range.start) as u32),
        ..sweep.clone()
    }
}

/// Runs the orbit sweep `sweep` (whose `measure.y_range` is given) in chunks of columns,
/// each by `run` (the engine's orbit run of those columns, with `--points` their
/// stroboscopic states too), checkpointed as `plan` says; the result equals one run of the
/// whole sweep.
///
/// # Errors
/// Those of `run`; [`Error::Io`] for a checkpoint that cannot be written.
pub fn run_orbits(
    engine: &Engine,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    progress: &Progress,
    plan: &Plan,
    run: &dyn Fn(&Sweep, &Progress) -> Result<Columns>,
) -> Result<Columns> {
    let y = measure.y_range.ok_or_else(|| {
        Error::invalid(
            "plot.y_range",
            "a sweep in chunks needs its y range decided first",
        )
    })?;
    let run = |r: Range<u64>, p: &Progress| run(&columns(sweep, r), p);
    let decode = |b: &[u8]| orbit::decode(b, y);
    let total = sweep.x.steps as u64;
    // On the GPU, chunks of columns whose buffers each fit one binding and together the
    // tile budget.
    let tile = match engine {
        Engine::Gpu { ctx, precision, .. } => {
            let ics = sweep.ics() as u64;
            let column = crate::gpu::orbit::column_bytes;
            let (binding, all) = column(*precision, &sweep.model, measure, ics, plan.points);
            (ctx.summary.max_storage_binding / binding).min(TILE_BYTES / all)
        }
        Engine::Cpu => total,
    };
    let chunks = Chunked {
        plan,
        total,
        items: "columns",
        item_steps: column_steps(sweep, measure),
        min_parts: total.div_ceil(tile.max(1)),
        y_range: Some(y),
        run: &run,
        encode: orbit::encode,
        decode: &decode,
    };
    let label = if matches!(engine, Engine::Cpu) {
        "cpu"
    } else {
        "gpu"
    };
    Ok(orbit::join_columns(chunks.run(progress, label)?))
}

/// The y range of a diagram, decided the same way by every process that runs a part of it:
/// the given `measure.y_range`, or [`auto_range`] of a pilot run of at most
/// [`PILOT_COLUMNS`] columns evenly spread over the axis (the whole axis when it has no
/// more), each through the transient and the first `measure.pilot()` samples; the extents of
/// the instances still running after them count. The pilot costs at most 64 columns'
/// transients; it is kept in `plan.dir` when that folder exists (shards, a resumed run) so
/// that later shards and resumed runs read it instead of running it again.
///
/// # Errors
/// Those of [`Engine::run_orbits`].
pub fn pilot_range(
    engine: &Engine,
    sweep: &Sweep,
    measure: &OrbitMeasure,
    plan: &Plan,
) -> Result<(f64, f64)> {
    if let Some(r) = measure.y_range {
        return Ok(r);
    }
    let cache = plan
        .dir
        .as_ref()
        .map(|d| d.join(format!("pilot-{}.json", plan.key)));
    let cached = cache
        .as_ref()
        .and_then(|c| std::fs::read_to_string(c).ok())
        .and_then(|t| serde_json::from_str::<(f64, f64)>(&t).ok());
    if let Some(r) = cached {
        return Ok(r);
    }
    let x = match sweep.x.steps <= PILOT_COLUMNS {
        true => sweep.x,
        false => Axis::new(sweep.x.param, sweep.x.lo, sweep.x.hi, PILOT_COLUMNS),
    };
    let pilot = Sweep { x, ..sweep.clone() };
    let m = OrbitMeasure {
        strobe: Strobe {
            samples: measure.pilot(),
            ..measure.strobe
        },
        bins: 1,
        y_range: Some((-1.0, 1.0)),
        tail: 0,
        ..*measure
    };
    let r = engine.run_orbits(&pilot, &m, &Progress::hidden())?;
    let range = auto_range(
        r.status
            .iter()
            .zip(&r.extent)
            .filter(|(s, _)| **s == Status::Ok)
            .filter_map(|(_, e)| *e),
    );
    if let Some(c) = &cache {
        let _ = write_small(c, &serde_json::to_string(&range).expect("numbers"));
    }
    Ok(range)
}

/// Writes `text` to `path` through a temp file and a rename, if its folder exists (a run
/// too small to be cut into chunks leaves no checkpoint folder behind).
fn write_small(path: &Path, text: &str) -> std::io::Result<()> {
    if !path.parent().is_some_and(Path::is_dir) {
        return Ok(());
    }
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// Instance-steps of one chaos-map cell: the state and one tangent vector per initial state.
fn cell_steps(job: &ModelJob) -> f64 {
    let s = job.spec.strobe;
    let ics = job.x0.len() / job.model.n_states();
    2.0 * ics as f64 * s.steps_per_period as f64 * (s.transient_periods + s.samples) as f64
}

/// Computes the `total` cells of a map (`cells_of(range)`: the parameter values of a range
/// of them, `n_params` per cell) in chunks of at most `tile` cells, checkpointed as `plan`
/// says.
///
/// # Errors
/// Those of [`compute_model_cells`]; [`Error::Io`] for a checkpoint that cannot be written.
pub fn run_cells(
    engine: &Engine,
    total: u64,
    cells_of: &dyn Fn(Range<u64>) -> Vec<f64>,
    job: &ModelJob,
    ctx: &RunContext,
    plan: &Plan,
    tile: u64,
) -> Result<CellRun> {
    let run = |r: Range<u64>, p: &Progress| {
        let ctx = RunContext {
            progress: p.visible,
            ..ctx.clone()
        };
        compute_model_cells(&cells_of(r), job, engine, &ctx)
    };
    let ran = plan.ran.clone();
    let decode = |b: &[u8]| {
        cells::decode(b).map(|results| CellRun {
            results,
            backend_used: ran.engine.clone(),
            precision_used: precision_name(&ran.precision),
        })
    };
    let chunks = Chunked {
        plan,
        total,
        items: "cells",
        item_steps: cell_steps(job),
        min_parts: total.div_ceil(tile.max(1)),
        y_range: None,
        run: &run,
        encode: |r: &CellRun| cells::encode(&r.results),
        decode: &decode,
    };
    let progress = Progress {
        visible: ctx.progress,
        cancel: Some(ctx.cancel.clone()),
    };
    let label = if matches!(engine, Engine::Cpu) {
        "cpu"
    } else {
        "gpu"
    };
    let parts = chunks.run(&progress, label)?;
    Ok(CellRun {
        results: parts.into_iter().flat_map(|r| r.results).collect(),
        backend_used: plan.ran.engine.clone(),
        precision_used: precision_name(&plan.ran.precision),
    })
}

fn precision_name(p: &str) -> &'static str {
    match p {
        "f32" => "f32",
        _ => "f64",
    }
}

/// The engine a sweep of `scene` runs on (the CLI's backend and precision over the scene's),
/// with the line saying why when the backend is `auto`; `auto` takes the CPU for a chaos map
/// with more steps per period than the GPU's forcing table holds.
///
/// # Errors
/// Those of [`Engine::open`].
pub fn open_engine(scene: &Scene, ctx: &RunContext) -> Result<(Engine, Option<String>)> {
    let backend = ctx.backend.unwrap_or(scene.backend);
    let precision = ctx.precision.unwrap_or(scene.precision);
    if backend == Backend::Cpu {
        return Ok((Engine::Cpu, None));
    }
    let (engine, why) = Engine::open(backend, precision, ctx.adapter.as_deref())?;
    let table = crate::gpu::layout::TABLE_LEN as f64;
    match &scene.plot {
        Plot::ChaosMap(s) if backend == Backend::Auto && matches!(engine, Engine::Gpu { .. }) => {
            match crate::model::check_range(
                "plot.steps_per_period",
                s.steps_per_period as f64,
                1.0,
                table,
            ) {
                Err(e) => {
                    let why = format!("backend auto: cpu (f64, rayon): the GPU cannot run it: {e}");
                    Ok((Engine::Cpu, Some(why)))
                }
                Ok(()) => Ok((engine, why)),
            }
        }
        _ => Ok((engine, why)),
    }
}

/// Computes part `part` of the sweep of `scene` into `<out>/<stem>.shards/` (see the module
/// doc); returns the chunk file written.
///
/// # Errors
/// [`Error::Invalid`] for a kind without a sweep, a continuation diagram or `--points`;
/// the engine's errors; [`Error::Io`].
pub fn run_part(scene: &Scene, ctx: &RunContext, part: Part, out: &Path) -> Result<PathBuf> {
    let items = match &scene.plot {
        Plot::Bifurcation(s) => (s.x.steps as u64, "columns"),
        Plot::ChaosMap(s) => (s.x.steps as u64 * s.y.steps as u64, "cells"),
        _ => {
            return Err(Error::invalid(
                "plot.kind",
                "only bifurcation and chaos_map scenes run a sweep that can be sharded",
            ))
        }
    };
    if part.count as u64 > items.0 {
        return Err(Error::OutOfRange {
            field: "--shard".into(),
            value: format!("{}/{}", part.index, part.count),
            allowed: format!(
                "at most {} parts, one per {}",
                items.0,
                &items.1[..items.1.len() - 1]
            ),
        });
    }
    let dir = shard_dir(out, &scene.output);
    std::fs::create_dir_all(&dir).map_err(|source| Error::Io {
        path: dir.clone(),
        source,
    })?;
    let (engine, _) = open_engine(scene, ctx)?;
    let plan = Plan {
        dir: Some(dir.clone()),
        ..Plan::of(scene, &engine, ctx)?
    };
    let progress = Progress {
        visible: ctx.progress,
        cancel: Some(ctx.cancel.clone()),
    };
    let (header, payload) = match &scene.plot {
        Plot::Bifurcation(spec) => {
            let (sweep, mut measure) = spec.sweep(&scene.model, &scene.values);
            if sweep.x0 == X0::Continue {
                return Err(Error::invalid(
                    "plot.x0",
                    "a continuation runs column after column and cannot be sharded",
                ));
            }
            if ctx.points {
                return Err(Error::invalid("--points", "is not available with --shard"));
            }
            measure.y_range = Some(pilot_range(&engine, &sweep, &measure, &plan)?);
            let total = sweep.x.steps as u64;
            let range = part.range(total);
            // In chunks that fit the GPU, kept in memory: the shard is the one file.
            let run = |s: &Sweep, p: &Progress| Ok((engine.run_orbits(s, &measure, p)?, None));
            let in_memory = Plan {
                dir: None,
                ..plan.clone()
            };
            let part_sweep = columns(&sweep, range.clone());
            let r = run_orbits(&engine, &part_sweep, &measure, &progress, &in_memory, &run)?;
            let header = plan.header(part, &range, total, measure.y_range);
            (header, orbit::encode(&r))
        }
        Plot::ChaosMap(spec) => {
            let job = crate::engine::MapJob::new(scene, spec);
            let total = spec.x.steps as u64 * spec.y.steps as u64;
            let range = part.range(total);
            let tile = tile_cells(&engine, &job.job(), total)?;
            let run = run_cells(
                &engine,
                range.end - range.start,
                &|r| {
                    let cells = range.start + r.start..range.start + r.end;
                    spec.cells_in(&scene.model, &scene.values, cells)
                },
                &job.job(),
                ctx,
                &Plan {
                    dir: None,
                    ..plan.clone()
                },
                tile,
            )?;
            let header = plan.header(part, &range, total, None);
            (header, cells::encode(&run.results))
        }
        _ => unreachable!("checked above"),
    };
    crate::cancel::checkpoint(&ctx.cancel, "sweep")?;
    let path = dir.join(store::file_name(part.index, part.count));
    store::write(&path, header, &payload)?;
    Ok(path)
}

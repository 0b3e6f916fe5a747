//! `kind = "bifurcation"`: the stroboscopic orbit diagram over one swept model parameter
//! (the paper's Fig. 13 over kp) as a log-density histogram of every column's samples, with
//! diverged columns marked, on the GPU or the CPU backend.

mod figure;
mod table;

use super::{Rendered, RunContext};
use crate::engine::{Backend, Engine, Ran};
use crate::error::Result;
use crate::model::STATUS_DIVERGED;
use crate::output::npy_bytes_u32;
use crate::scene::plot::bifurcation::Spec;
use crate::scene::Scene;
use crate::shard;
use crate::sweep::{OrbitMeasure, OrbitResult, Progress, Sweep, X0};
use figure::{figure, stopped};
use table::{check_points, cpu_points, dataset, points, table};

/// Runs the sweep and builds the figure, the per-column table, `<stem>.npy` (the u32
/// histogram, rows x columns, row 0 = lowest y; `.up.npy` / `.down.npy` for continuation)
/// and, with `--points`, `<stem>.points.csv`: the stroboscopic states that the backend which
/// drew the diagram computed (the GPU's own in its precision, or the CPU's in f64).
///
/// Except for continuation, the y range is decided before the sweep ([`shard::pilot_range`]
/// when it is automatic) and the columns run in chunks ([`shard::run_orbits`], checkpointed
/// when `ctx.resume` is set, `--points` included), so that shards, resumed runs and one run
/// give the same data. A continuation runs in one piece (and says so when it is long enough
/// to be checkpointed otherwise).
pub fn build(scene: &Scene, spec: &Spec, ctx: &RunContext) -> Result<Rendered> {
    let (sweep, mut measure) = spec.sweep(&scene.model, &scene.values);
    let continuation = sweep.x0 == X0::Continue;
    if ctx.points {
        check_points(&sweep, &measure)?;
    }
    let backend = ctx.backend.unwrap_or(scene.backend);
    let precision = ctx.precision.unwrap_or(scene.precision);
    let (engine, chosen) = match (continuation, backend) {
        (true, _) | (false, Backend::Cpu) => (Engine::Cpu, None),
        (false, _) => Engine::open(backend, precision, ctx.adapter.as_deref())?,
    };
    let progress = Progress {
        visible: ctx.progress,
        cancel: Some(ctx.cancel.clone()),
    };
    let plan = shard::Plan::of(scene, &engine, ctx)?;
    if !continuation {
        measure.y_range = Some(shard::pilot_range(&engine, &sweep, &measure, &plan)?);
    }
    // The columns `s` of the sweep, with `--points` their stroboscopic states too.
    let run = |s: &Sweep, p: &Progress| -> Result<shard::Columns> {
        match (&engine, ctx.points) {
            (_, false) => Ok((engine.run_orbits(s, &measure, p)?, None)),
            (
                Engine::Gpu {
                    ctx: gpu,
                    precision,
                    tuning,
                },
                true,
            ) => {
                let (r, points) =
                    crate::gpu::run_orbits_with_points(gpu, *precision, tuning, s, &measure, p)?;
                Ok((r, Some(points)))
            }
            (Engine::Cpu, true) => {
                let r = engine.run_orbits(s, &measure, p)?;
                Ok((r, Some(cpu_points(s, &measure, ctx)?)))
            }
        }
    };
    let (r, recorded) = match continuation {
        true => {
            if ctx.progress
                && ctx.resume.is_some()
                && shard::sweep_steps(&sweep, &measure) > plan.chunk_steps
            {
                eprintln!("{}", shard::CONTINUATION_NOT_RESUMED);
            }
            run(&sweep, &progress)?
        }
        false => shard::run_orbits(&engine, &sweep, &measure, &progress, &plan, &run)?,
    };
    let mut out = present(scene, spec, &r, &engine.ran())?;
    if let Some(states) = &recorded {
        out.tables
            .push((".points.csv".into(), points(&sweep, states, &engine)));
        out.provenance
            .push(("points_backend".into(), engine.describe()));
    }
    out.summary.extend(chosen);
    if continuation && backend != Backend::Cpu {
        out.summary
            .push("x0 = continue runs on the CPU (each column after the previous one)".into());
    }
    Ok(out)
}

/// The figure, table, data and provenance of the diagram `spec` of `scene` from its sweep's
/// result `r`, computed by `ran`.
pub fn present(scene: &Scene, spec: &Spec, r: &OrbitResult, ran: &Ran) -> Result<Rendered> {
    let (sweep, measure) = spec.sweep(&scene.model, &scene.values);
    let y = &sweep.model.observables()[measure.observable];
    let mut out = Rendered::new(
        figure(scene, spec, y, r, ran),
        table(spec, &sweep, y, r, ran),
    );
    out.data = Some(dataset(spec, y, &out.table, r));
    let (rows, cols) = (spec.bins as usize, spec.x.steps as usize);
    out.extra
        .push((".npy".into(), npy_bytes_u32(rows, cols, &r.histogram)?));
    if let Some([up, down]) = &r.by_direction {
        out.extra
            .push((".up.npy".into(), npy_bytes_u32(rows, cols, up)?));
        out.extra
            .push((".down.npy".into(), npy_bytes_u32(rows, cols, down)?));
    }
    out.summary = summary(&sweep, &measure, r, ran);
    out.provenance = vec![
        ("backend_used".into(), ran.engine.clone()),
        ("precision_used".into(), ran.precision.clone()),
        (
            "y_range".into(),
            format!("[{}, {}]", r.y_range.0, r.y_range.1),
        ),
        (
            "histogram".into(),
            format!("{rows} rows (row 0 = lowest y) x {cols} columns, u32, in <output>.npy"),
        ),
    ];
    Ok(out)
}

fn summary(sweep: &Sweep, m: &OrbitMeasure, r: &OrbitResult, ran: &Ran) -> Vec<String> {
    let count = |code: u32| r.status.iter().filter(|s| s.code() == code).count();
    let diverged = count(STATUS_DIVERGED);
    // Each event of the model by its status name and words (maglev full: "2 stopped at
    // contact (touched the rail)").
    let events: String = (0..sweep.model.events().len() as u32)
        .map(|k| {
            let code = k + 2;
            let (name, says) = (sweep.model.status_name(code), sweep.model.status_says(code));
            format!(", {} stopped at {name} ({says})", count(code))
        })
        .collect();
    let columns = (0..sweep.x.steps).filter(|&c| stopped(r, c) > 0).count();
    let outside: u64 = r.out_of_range.iter().map(|&o| o as u64).sum();
    vec![
        format!(
            "{}: {} columns x {} initial states, {} + {} periods of {} steps ({:.3e} instance-steps)",
            ran.engine,
            sweep.x.steps,
            r.ics,
            m.strobe.transient_periods,
            m.strobe.samples,
            m.strobe.steps_per_period,
            r.steps as f64
        ),
        format!(
            "{diverged} instances diverged{events} (in {columns} columns); \
             {outside} samples outside the y range [{:.6}, {:.6}]",
            r.y_range.0, r.y_range.1
        ),
    ]
}

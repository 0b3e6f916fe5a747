//! `kind = "chaos_map"`: the largest Lyapunov exponent (`measure = "lyapunov"`) or the
//! stroboscopic period (`measure = "period"`) over a plane of two model parameters. One kind
//! with a `measure` field, because both measures come out of the same tangent run per cell:
//! the CSV and `.npy` files always hold both, only the figure differs.

use super::{Rendered, RunContext};
use crate::analysis::lyapunov::Class;
use crate::engine::{tile_cells, tiles_line};
use crate::engine::{CellResult, CellRun, MapJob};
use crate::error::Result;
use crate::output::{npy_bytes_f64, Dataset, Table};
use crate::render::{Axis, Colormap, Figure, Layer, Panel, Raster, Rgb, Scale};
use crate::scene::plot::axis::AxisSpec;
use crate::scene::plot::chaos_map::{Measure, Spec};
use crate::scene::Scene;
use crate::shard;

/// Status codes of the CSV `status` column.
fn status_code(c: Class) -> f64 {
    match c {
        Class::Period(_) => 0.0,
        Class::Chaotic => 1.0,
        Class::QuasiPeriodic => 2.0,
        Class::LongPeriod => 3.0,
        Class::Diverged => 4.0,
        Class::Contact => 5.0,
    }
}

const STATUS_NOTE: &str = "status: 0 periodic (period column), 1 chaotic, 2 quasi-periodic \
    (aperiodic, |lle| <= dead_band), 3 long period (none <= max_period, lle < -dead_band), \
    4 diverged, 5 rail contact; lle is empty for 4 and 5";

/// Colours of P1..P12 in the period map: Paul Tol's muted scheme (colour-blind safe) and
/// three of his light colours, distinct from the chaotic red and quasi-periodic sand.
const PERIOD_COLORS: [Rgb; 12] = [
    Rgb(0x33, 0x22, 0x88),
    Rgb(0x88, 0xcc, 0xee),
    Rgb(0x44, 0xaa, 0x99),
    Rgb(0x11, 0x77, 0x33),
    Rgb(0x99, 0x99, 0x33),
    Rgb(0xdd, 0xcc, 0x77),
    Rgb(0xcc, 0x66, 0x77),
    Rgb(0x88, 0x22, 0x55),
    Rgb(0xaa, 0x44, 0x99),
    Rgb(0xee, 0x88, 0x66),
    Rgb(0xbb, 0xcc, 0x33),
    Rgb(0xff, 0xaa, 0xbb),
];

/// Category of a cell in the period map: P1..Pn, longer, chaotic, quasi-periodic, diverged,
/// contact (n = `shown`).
fn category(c: Class, shown: usize) -> usize {
    match c {
        Class::Period(k) if k <= shown => k - 1,
        Class::Period(_) | Class::LongPeriod => shown,
        Class::Chaotic => shown + 1,
        Class::QuasiPeriodic => shown + 2,
        Class::Diverged => shown + 3,
        Class::Contact => shown + 4,
    }
}

/// Legend labels and colours of the period map's categories; the stop by an event ("rail
/// contact" for the maglev models, else the model's event names) only for a model with
/// events (the last category, so dropping it shifts no other).
fn categories(shown: usize, max_period: usize, scene: &Scene) -> (Vec<String>, Vec<Rgb>) {
    let mut labels: Vec<String> = (1..=shown).map(|k| format!("P{k}")).collect();
    let mut colors = PERIOD_COLORS[..shown].to_vec();
    labels.push(format!(
        "longer (P{}..P{max_period} or none found, lle < 0)",
        shown + 1
    ));
    let events: Vec<&str> = scene
        .model
        .events()
        .iter()
        .map(|e| e.status.name.as_str())
        .collect();
    let stop = match scene.variant {
        Some(_) => "rail contact".to_string(),
        None => format!("stopped: {}", events.join(", ")),
    };
    labels.extend(["chaotic", "quasi-periodic", "diverged"].map(String::from));
    labels.push(stop);
    colors.extend([
        Rgb(128, 128, 128),
        Rgb(214, 39, 40),
        Rgb(250, 225, 140),
        Rgb(25, 25, 25),
        Rgb(110, 70, 30),
    ]);
    if events.is_empty() {
        labels.pop();
        colors.pop();
    }
    (labels, colors)
}

/// Cell edges of an axis: half a step beyond the first and last value.
fn edges(a: &AxisSpec) -> (f64, f64) {
    let half = 0.5 * (a.range[1] - a.range[0]) / (a.steps - 1) as f64;
    (a.range[0] - half, a.range[1] + half)
}

/// Runs every cell (in tiles of bounded memory, [`tile_cells`], checkpointed when
/// `ctx.resume` is set, see `shard`) and builds the figure, the table and the `.lle.npy` / `.period.npy`
/// grids.
pub fn build(scene: &Scene, spec: &Spec, ctx: &RunContext) -> Result<Rendered> {
    let (engine, chosen) = shard::open_engine(scene, ctx)?;
    let total = spec.x.steps as u64 * spec.y.steps as u64;
    let plan = shard::Plan::of(scene, &engine, ctx)?;
    let job = MapJob::new(scene, spec);
    let tile = tile_cells(&engine, &job.job(), total)?;
    let run = shard::run_cells(
        &engine,
        total,
        &|r| spec.cells_in(&scene.model, &scene.values, r),
        &job.job(),
        ctx,
        &plan,
        tile,
    )?;
    let mut out = present(scene, spec, run)?;
    out.summary.extend(chosen);
    out.summary.extend(tiles_line(&engine, tile, total));
    Ok(out)
}

/// The figure, table, grids and provenance of the map `spec` of `scene` from its cells.
/// The cells are turned into the table's columns and dropped before anything else is built,
/// so that a large map holds its values once (plus the figure's raster).
pub fn present(scene: &Scene, spec: &Spec, run: CellRun) -> Result<Rendered> {
    let (nx, ny) = (spec.x.steps as usize, spec.y.steps as usize);
    let shown = spec.shown_periods as usize;
    let CellRun {
        results: r,
        backend_used,
        precision_used,
    } = run;
    let summary = summary(&r, &backend_used);
    let column = |f: &dyn Fn(&CellResult) -> f64| r.iter().map(f).collect::<Vec<f64>>();
    let shown_categories = match spec.measure {
        Measure::Lyapunov => None,
        Measure::Period => Some(column(&|c| category(c.class, shown) as f64)),
    };
    let lle = column(&|c| c.lle_per_s);
    let lle_tau = column(&|c| c.lle);
    let period = column(&|c| c.period().map_or(f64::NAN, |k| k as f64));
    let status = column(&|c| status_code(c.class));
    let attractors = column(&|c| c.attractors as f64);
    let escaped = column(&|c| c.escaped as f64);
    drop(r);
    let shown_values = shown_categories.unwrap_or_else(|| lle.clone());
    let (title, colormap, scale, label) = match spec.measure {
        Measure::Lyapunov => {
            let largest = lle
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0, |a, v| v.abs().max(a));
            let limit = spec
                .lle_limit
                .unwrap_or(if largest > 0.0 { largest } else { 1.0 });
            let stopped = lle.iter().filter(|v| v.is_nan()).count();
            (
                format!(
                    "largest Lyapunov exponent; grey: {stopped} cells diverged or touched the rail"
                ),
                Colormap::Diverging,
                Scale::Linear {
                    lo: -limit,
                    hi: limit,
                },
                "largest Lyapunov exponent $λ_{max}$ [1/s]",
            )
        }
        Measure::Period => {
            let (labels, colors) = categories(shown, spec.max_period as usize, scene);
            (
                "stroboscopic period and class".to_string(),
                Colormap::Viridis,
                Scale::Categorical { labels, colors },
                "stroboscopic period / class",
            )
        }
    };
    let raster = Raster {
        x: edges(&spec.x),
        y: edges(&spec.y),
        nx,
        ny,
        values: shown_values,
        colormap,
        scale,
        label: label.into(),
    };
    let (ex, ey) = (raster.x, raster.y);
    let figure = Figure {
        title: scene.title.clone(),
        panels: vec![Panel {
            title: Some(format!(
                "{} model, {} + {} periods, T/{}: {title}",
                scene.model.name(),
                spec.transient_periods,
                spec.periods,
                spec.steps_per_period
            )),
            x: Axis::fixed(spec.x.label(&scene.model), ex.0, ex.1),
            y: Axis::fixed(spec.y.label(&scene.model), ey.0, ey.1),
            layers: vec![Layer::Raster(raster)],
            legend: spec.measure == Measure::Period,
        }],
        columns: 1,
    };
    let xs = (0..ny).flat_map(|_| (0..nx as u32).map(|i| spec.x.value(i)));
    let ys = (0..ny as u32).flat_map(|j| std::iter::repeat_n(spec.y.value(j), nx));
    let unit = |a: &AxisSpec| scene.model.params()[a.index(&scene.model)].unit.as_str();
    let npys = [
        (".lle.npy".to_string(), npy_bytes_f64(ny, nx, &lle)?),
        (".period.npy".to_string(), npy_bytes_f64(ny, nx, &period)?),
    ];
    let mut table = Table::default()
        .with(&spec.x.param, unit(&spec.x), xs.collect())
        .with(&spec.y.param, unit(&spec.y), ys.collect())
        .with("lle", "1/s", lle)
        .long_name("largest Lyapunov exponent (largest over the initial states)")
        .with("lle_tau", "1/tau", lle_tau)
        .long_name("largest Lyapunov exponent per normalised time")
        .with("period", "periods", period)
        .long_name("detected period in forcing periods (empty: none)")
        .with("status", "-", status)
        .long_name("class code (see the notes)")
        .with("attractors", "-", attractors)
        .long_name("distinct bounded attractors")
        .with("escaped", "-", escaped)
        .long_name("initial states that diverged or touched the rail");
    table.notes = vec![
        format!(
            "x = {}, y = {}; rows ordered by y, then x",
            spec.x.param, spec.y.param
        ),
        STATUS_NOTE.into(),
        "lle: largest over the initial states; attractors: distinct bounded attractors; \
         escaped: initial states that diverged or touched the rail"
            .into(),
        format!("backend: {backend_used}"),
    ];
    let data = Dataset::from_grid(&table, nx, ny);
    let mut out = Rendered::new(figure, table);
    out.data = Some(data);
    out.extra.extend(npys);
    out.summary = summary;
    out.provenance = vec![
        ("backend_used".into(), backend_used),
        ("precision_used".into(), precision_used.into()),
        (
            "lyapunov_method".into(),
            "tangent equations with RK4, renormalised every forcing period (Benettin)".into(),
        ),
    ];
    Ok(out)
}

/// Counts per class and the backend, printed after rendering.
fn summary(r: &[CellResult], used: &str) -> Vec<String> {
    let count = |f: &dyn Fn(&CellResult) -> bool| r.iter().filter(|c| f(c)).count();
    let mut lines = vec![format!("backend: {used}")];
    lines.push(format!(
        "{} cells: {} periodic, {} chaotic, {} quasi-periodic, {} long period, {} diverged, {} rail contact",
        r.len(),
        count(&|c| c.period().is_some()),
        count(&|c| c.class == Class::Chaotic),
        count(&|c| c.class == Class::QuasiPeriodic),
        count(&|c| c.class == Class::LongPeriod),
        count(&|c| c.class == Class::Diverged),
        count(&|c| c.class == Class::Contact),
    ));
    let multi = count(&|c| c.attractors > 1);
    let escaped = count(&|c| c.escaped > 0 && c.lle.is_finite());
    if multi > 0 || escaped > 0 {
        lines.push(format!(
            "{multi} cells with coexisting attractors, {escaped} bounded cells where some initial states escaped"
        ));
    }
    lines
}

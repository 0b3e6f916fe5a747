//! `kind = "bifurcation"`: the stroboscopic orbit diagram over one swept model parameter
//! (the paper's Fig. 13 over kp) as a log-density histogram of every column's samples, with
//! diverged columns marked, on the GPU or the CPU backend.

use super::axis::AxisSpec;
use super::{Rendered, RunContext};
use crate::analysis::orbit::{strobe_samples, Strobe};
use crate::engine::{Backend, Engine, Precision};
use crate::error::{Error, Result};
use crate::model::{check_range, Params, State, Variant, PARAMS};
use crate::output::{npy_bytes_u32, Table};
use crate::render::{Axis, Colormap, Figure, Layer, Panel, Raster, Rgb, Scale, Series};
use crate::scene::{check_model, Scene};
use crate::sweep::{Axis as SweepAxis, Observable, OrbitMeasure, OrbitResult, Progress, Status};
use crate::sweep::{Sweep, MAX_INSTANCES, X0};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Most columns of a diagram.
const MAX_COLUMNS: u32 = 20_000;
/// Most rows `--points` writes (instances x samples).
const MAX_POINTS: u64 = 200_000;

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

/// A grid of initial states over a box of normalised states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridStates {
    /// Lower corner (u, u', v, v').
    pub lo: [f64; 4],
    /// Upper corner.
    pub hi: [f64; 4],
    /// Values per component (lo + (hi - lo) j / (count - 1)).
    pub counts: [u32; 4],
}

/// Initial states of every column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "plot.x0 must be \"rest\", \"continue\", a list of normalised states \
                 [[u, du, v, dv], ...] or a grid { lo = [...], hi = [...], counts = [...] }"
)]
pub enum InitialStates {
    /// `"rest"` or `"continue"`.
    Named(NamedStart),
    /// Explicit states; several reveal coexisting attractors.
    List(Vec<[f64; 4]>),
    /// A grid over a box.
    Grid(GridStates),
}

/// The `[plot]` table of a bifurcation diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// The swept parameter (2..=20000 columns).
    pub x: AxisSpec,
    /// Initial states per column (default "rest"; lists up to 64 states, grids up to 1024).
    #[serde(default = "defaults::x0")]
    pub x0: InitialStates,
    /// Forcing periods discarded first (0..=1e6).
    #[serde(default = "defaults::transient_periods")]
    pub transient_periods: u32,
    /// Stroboscopic samples per instance (1..=1e5).
    #[serde(default = "defaults::samples")]
    pub samples: u32,
    /// RK4 steps per forcing period (8..=2048; MODEL.md §7 uses 400).
    #[serde(default = "defaults::steps_per_period")]
    pub steps_per_period: u32,
    /// Quantity on the y axis: u, du, v, dv (normalised), x, gap, z2 (m).
    #[serde(default)]
    pub observable: Observable,
    /// Histogram rows (2..=4096).
    #[serde(default = "defaults::bins")]
    pub bins: u32,
    /// y range [lo, hi] in the observable's unit; default: from the first 64 samples of the
    /// instances still running after them, the 0.5 % most extreme ignored when there are 200
    /// or more, widened by 5 % (samples outside are counted, not drawn).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y_range: Option<[f64; 2]>,
    /// Last samples per instance searched for distinct points (the apparent period),
    /// 2..=min(samples, 1024).
    #[serde(default = "defaults::tail")]
    pub tail: u32,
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
    pub fn tail() -> u32 {
        64
    }
}

fn check_state(field: &str, s: &[f64; 4]) -> Result<()> {
    for (k, v) in s.iter().enumerate() {
        check_range(&format!("{field}[{k}]"), *v, -1e3, 1e3)?;
    }
    Ok(())
}

impl Spec {
    /// Checks every field and that every column is a valid model; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Spec> {
        super::reject_pulse_inputs(params, "bifurcation")?;
        self.x.validate("plot.x", MAX_COLUMNS)?;
        check_range("plot.x.steps", self.x.steps as f64, 2.0, MAX_COLUMNS as f64)?;
        match &self.x0 {
            InitialStates::Named(_) => {}
            InitialStates::List(v) => {
                check_range("plot.x0 (number of states)", v.len() as f64, 1.0, 64.0)?;
                for (i, s) in v.iter().enumerate() {
                    check_state(&format!("plot.x0[{i}]"), s)?;
                }
            }
            InitialStates::Grid(g) => {
                check_state("plot.x0.lo", &g.lo)?;
                check_state("plot.x0.hi", &g.hi)?;
                for (k, c) in g.counts.iter().enumerate() {
                    check_range(&format!("plot.x0.counts[{k}]"), *c as f64, 1.0, 64.0)?;
                }
                let n: u32 = g.counts.iter().product();
                check_range("plot.x0.counts (product)", n as f64, 1.0, 1024.0)?;
            }
        }
        check_range(
            "plot.transient_periods",
            self.transient_periods as f64,
            0.0,
            1e6,
        )?;
        check_range("plot.samples", self.samples as f64, 1.0, 1e5)?;
        let max_n = crate::gpu::layout::TABLE_LEN as f64;
        check_range(
            "plot.steps_per_period",
            self.steps_per_period as f64,
            8.0,
            max_n,
        )?;
        check_range("plot.bins", self.bins as f64, 2.0, 4096.0)?;
        let max_tail = self.samples.clamp(2, 1024) as f64;
        if !(2.0..=max_tail).contains(&(self.tail as f64)) {
            return Err(Error::OutOfRange {
                field: "plot.tail".into(),
                value: self.tail.to_string(),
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
        let ix = self.x.index();
        for i in 0..self.x.steps {
            check_model(&params.with(ix, self.x.value(i)), variant, "plot.x.range")?;
        }
        Ok(self)
    }

    fn x0_states(&self) -> X0 {
        let st = |s: &[f64; 4]| State::from(*s);
        match &self.x0 {
            InitialStates::Named(NamedStart::Rest) => X0::Rest,
            InitialStates::Named(NamedStart::Continue) => X0::Continue,
            InitialStates::List(v) => X0::List(v.iter().map(st).collect()),
            InitialStates::Grid(g) => X0::Grid {
                lo: st(&g.lo),
                hi: st(&g.hi),
                counts: g.counts,
            },
        }
    }

    /// The sweep and the measure of this diagram.
    pub fn sweep(&self, base: &Params, variant: Variant) -> (Sweep, OrbitMeasure) {
        let sweep = Sweep {
            variant,
            base: base.clone(),
            x: SweepAxis {
                param: self.x.index(),
                lo: self.x.range[0],
                hi: self.x.range[1],
                steps: self.x.steps,
            },
            x0: self.x0_states(),
        };
        let measure = OrbitMeasure {
            strobe: Strobe {
                steps_per_period: self.steps_per_period,
                transient_periods: self.transient_periods,
                samples: self.samples,
            },
            observable: self.observable,
            bins: self.bins,
            y_range: self.y_range.map(|[lo, hi]| (lo, hi)),
            tail: self.tail,
        };
        (sweep, measure)
    }

    /// Column edges: half a step beyond the first and last value.
    fn edges(&self) -> (f64, f64) {
        let half = 0.5 * (self.x.range[1] - self.x.range[0]) / (self.x.steps - 1) as f64;
        (self.x.range[0] - half, self.x.range[1] + half)
    }
}

/// Runs the sweep and builds the figure, the per-column table, `<stem>.npy` (the u32
/// histogram, rows x columns, row 0 = lowest y; `.up.npy` / `.down.npy` for continuation)
/// and, with `--points`, `<stem>.points.csv`.
pub fn build(scene: &Scene, spec: &Spec, ctx: &RunContext) -> Result<Rendered> {
    let (sweep, measure) = spec.sweep(&scene.params, scene.model);
    let continuation = sweep.x0 == X0::Continue;
    if ctx.points {
        check_points(&sweep, &measure)?;
    }
    let backend = ctx.backend.unwrap_or(scene.backend);
    let precision = ctx.precision.unwrap_or(scene.precision);
    let engine = match (continuation, backend) {
        (true, _) | (false, Backend::Cpu) => Engine::Cpu,
        (false, Backend::Gpu) => Engine::open(backend, precision, ctx.adapter.as_deref())?,
    };
    let progress = Progress {
        visible: ctx.progress,
        cancel: Some(ctx.cancel.clone()),
    };
    let r = engine.run_orbits(&sweep, &measure, &progress)?;
    let mut out = Rendered::new(
        figure(scene, spec, &r, &engine),
        table(spec, &sweep, &r, &engine),
    );
    let (rows, cols) = (spec.bins as usize, spec.x.steps as usize);
    out.extra
        .push((".npy".into(), npy_bytes_u32(rows, cols, &r.histogram)?));
    if let Some([up, down]) = &r.by_direction {
        out.extra
            .push((".up.npy".into(), npy_bytes_u32(rows, cols, up)?));
        out.extra
            .push((".down.npy".into(), npy_bytes_u32(rows, cols, down)?));
    }
    if ctx.points {
        out.extra.push((
            ".points.csv".into(),
            points(&sweep, &measure, ctx)?.to_csv().into_bytes(),
        ));
    }
    let used = match &engine {
        Engine::Gpu { precision, .. } => precision_name(*precision),
        Engine::Cpu => "f64",
    };
    out.summary = summary(&sweep, &measure, &r, &engine);
    if continuation && backend == Backend::Gpu {
        out.summary
            .push("x0 = continue runs on the CPU (each column after the previous one)".into());
    }
    out.provenance = vec![
        ("backend_used".into(), engine.describe()),
        ("precision_used".into(), used.into()),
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

/// "GPU f32", "GPU f64" or "CPU f64".
fn short_engine(engine: &Engine) -> String {
    match engine {
        Engine::Gpu { precision, .. } => format!("GPU {}", precision_name(*precision)),
        Engine::Cpu => "CPU f64".into(),
    }
}

fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    }
}

/// Maximal runs of consecutive columns for which `hit(column)` holds, as (first, last).
fn runs(columns: u32, hit: impl Fn(u32) -> bool) -> Vec<(u32, u32)> {
    let mut out: Vec<(u32, u32)> = Vec::new();
    for c in (0..columns).filter(|&c| hit(c)) {
        match out.last_mut() {
            Some((_, last)) if *last + 1 == c => *last = c,
            _ => out.push((c, c)),
        }
    }
    out
}

fn stopped(r: &OrbitResult, c: u32) -> usize {
    (0..r.ics)
        .filter(|&k| r.status[r.instance(c, k)] != Status::Ok)
        .count()
}

fn figure(scene: &Scene, spec: &Spec, r: &OrbitResult, engine: &Engine) -> Figure {
    let (x0, x1) = spec.edges();
    let dx = (x1 - x0) / spec.x.steps as f64;
    let (y0, y1) = r.y_range;
    let mut layers = Vec::new();
    match &r.by_direction {
        None => {
            let top = r.histogram.iter().copied().max().unwrap_or(0).max(2) as f64;
            layers.push(Layer::Raster(Raster {
                x: (x0, x1),
                y: (y0, y1),
                nx: spec.x.steps as usize,
                ny: spec.bins as usize,
                values: r.histogram.iter().map(|&c| c as f64).collect(),
                colormap: Colormap::Inferno,
                scale: Scale::Log { lo: 1.0, hi: top },
                label: "samples per bin".into(),
            }));
        }
        Some(dirs) => {
            let dy = (y1 - y0) / spec.bins as f64;
            for (k, (h, label, color)) in [
                (&dirs[0], "upward sweep", Rgb(31, 119, 180)),
                (&dirs[1], "downward sweep", Rgb(255, 127, 14)),
            ]
            .into_iter()
            .enumerate()
            {
                let cells: Vec<(f64, f64)> = (0..h.len())
                    .filter(|&i| h[i] > 0)
                    .map(|i| {
                        let (row, col) = (i / spec.x.steps as usize, i % spec.x.steps as usize);
                        // The downward points sit a third of a column to the right.
                        let shift = if k == 0 { 0.35 } else { 0.65 };
                        (x0 + (col as f64 + shift) * dx, y0 + (row as f64 + 0.5) * dy)
                    })
                    .collect();
                let mut s = Series::new(
                    Some(label.into()),
                    cells.iter().map(|p| p.0).collect(),
                    cells.iter().map(|p| p.1).collect(),
                );
                s.color = Some(color);
                s.size = 2.0;
                layers.push(Layer::Points(s));
            }
        }
    }
    let all = runs(spec.x.steps, |c| stopped(r, c) == r.ics);
    let some = runs(spec.x.steps, |c| (1..r.ics).contains(&stopped(r, c)));
    for (set, label, color) in [
        (
            all,
            "diverged or rail contact (all initial states)",
            Rgb(90, 90, 90),
        ),
        (some, "some initial states diverged", Rgb(150, 170, 210)),
    ] {
        for (a, b) in set {
            layers.push(Layer::Band {
                x0: x0 + a as f64 * dx,
                x1: x0 + (b + 1) as f64 * dx,
                color,
                label: Some(label.into()),
            });
        }
    }
    let legend = layers.iter().any(|l| !matches!(l, Layer::Raster(_)));
    let start = match &spec.x0 {
        InitialStates::Named(NamedStart::Rest) => "from rest".to_string(),
        InitialStates::Named(NamedStart::Continue) => "continuation up and down".to_string(),
        _ => format!("{} initial states per column", r.ics),
    };
    Figure {
        title: scene.title.clone(),
        panels: vec![Panel {
            title: Some(format!(
                "{} model, {start}, {} + {} periods, T/{}, {}",
                scene.model.name(),
                spec.transient_periods,
                spec.samples,
                spec.steps_per_period,
                short_engine(engine)
            )),
            x: Axis::fixed(spec.x.label(), x0, x1),
            y: Axis::fixed(
                format!("{} [{}]", spec.observable.label(), spec.observable.unit()),
                y0,
                y1,
            ),
            layers,
            legend,
        }],
        columns: 1,
    }
}

fn table(spec: &Spec, sweep: &Sweep, r: &OrbitResult, engine: &Engine) -> Table {
    let s: Vec<_> = (0..spec.x.steps)
        .map(|c| r.column_summary(&sweep.x, c))
        .collect();
    let unit = spec.observable.unit();
    let num = |f: &dyn Fn(&crate::sweep::ColumnSummary) -> f64| s.iter().map(f).collect();
    let mut t = Table::default()
        .with(
            &spec.x.param,
            PARAMS[spec.x.index()].unit,
            num(&|c| c.value),
        )
        .with(
            "distinct",
            "-",
            num(&|c| {
                if c.ok > 0 {
                    c.distinct as f64
                } else {
                    f64::NAN
                }
            }),
        )
        .with("min", unit, num(&|c| c.min.unwrap_or(f64::NAN)))
        .with("max", unit, num(&|c| c.max.unwrap_or(f64::NAN)))
        .with("ok", "-", num(&|c| c.ok as f64))
        .with("diverged", "-", num(&|c| c.diverged as f64))
        .with("contact", "-", num(&|c| c.contact as f64))
        .with("outside", "-", num(&|c| c.out_of_range as f64));
    if r.by_direction.is_some() {
        for (k, name) in [(0, "period_up"), (1, "period_down")] {
            let p = (0..spec.x.steps)
                .map(|c| {
                    r.apparent_period(r.instance(c, k))
                        .map_or(f64::NAN, |p| p as f64)
                })
                .collect();
            t = t.with(name, "periods", p);
        }
    }
    t.notes = vec![
        format!(
            "one row per column of {} = {}; {} initial states per column",
            spec.x.param,
            spec.observable.name(),
            r.ics
        ),
        format!(
            "distinct: stroboscopic points in the last {} samples of the column's bounded \
             instances, merged closer than 1e-4 of the y range (the apparent period for a \
             single attractor); empty when every instance stopped",
            spec.tail
        ),
        "min, max: over all samples of the column; outside: samples beyond the y range (not \
         drawn)"
            .into(),
        format!("engine: {}", engine.describe()),
    ];
    if r.by_direction.is_some() {
        t.notes.push(
            "period_up, period_down: apparent period of the upward / downward sweep (empty: \
             stopped, or more than half the tail distinct)"
                .into(),
        );
    }
    t
}

fn check_points(sweep: &Sweep, m: &OrbitMeasure) -> Result<()> {
    if sweep.x0 == X0::Continue {
        return Err(Error::invalid(
            "--points",
            "not available for x0 = \"continue\"; use rest, a list or a grid",
        ));
    }
    let rows = sweep.instances() as u64 * m.strobe.samples as u64;
    if rows > MAX_POINTS {
        return Err(Error::invalid(
            "--points",
            format!(
                "the sweep has {rows} stroboscopic points, more than {MAX_POINTS}; reduce \
                 plot.x.steps, the initial states or plot.samples"
            ),
        ));
    }
    Ok(())
}

/// Every stroboscopic state of every instance, recomputed on the CPU in f64 (same protocol).
fn points(sweep: &Sweep, m: &OrbitMeasure, ctx: &RunContext) -> Result<Table> {
    let ics = sweep.x0.states();
    let rows: Vec<Vec<[f64; 7]>> = (0..sweep.instances())
        .into_par_iter()
        .map(|i| {
            if ctx.cancel.load(std::sync::atomic::Ordering::Relaxed) {
                return Vec::new();
            }
            let (col, ic) = ((i / ics.len()) as u32, i % ics.len());
            let model = crate::model::Maglev::new(sweep.variant, &sweep.params(col));
            let (samples, _) = strobe_samples(&model, ics[ic], &m.strobe);
            let x = sweep.x.value(col);
            samples
                .iter()
                .enumerate()
                .map(|(n, s)| [x, ic as f64, n as f64, s[0], s[1], s[2], s[3]])
                .collect()
        })
        .collect();
    if ctx.cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Error::Interrupted);
    }
    let flat: Vec<[f64; 7]> = rows.into_iter().flatten().collect();
    let col = |k: usize| flat.iter().map(|r| r[k]).collect();
    let name = PARAMS[sweep.x.param].name;
    let mut t = Table::default()
        .with(name, PARAMS[sweep.x.param].unit, col(0))
        .with("ic", "-", col(1))
        .with("n", "-", col(2))
        .with("u", "-", col(3))
        .with("du", "-", col(4))
        .with("v", "-", col(5))
        .with("dv", "-", col(6));
    t.notes = vec![
        "stroboscopic states (normalised), sample n after the transient, recomputed on the \
         CPU in f64 with the diagram's protocol"
            .into(),
    ];
    Ok(t)
}

fn summary(sweep: &Sweep, m: &OrbitMeasure, r: &OrbitResult, engine: &Engine) -> Vec<String> {
    let count = |f: fn(&Status) -> bool| r.status.iter().filter(|s| f(s)).count();
    let diverged = count(|s| matches!(s, Status::Diverged { .. }));
    let contact = count(|s| matches!(s, Status::Contact { .. }));
    let columns = (0..sweep.x.steps).filter(|&c| stopped(r, c) > 0).count();
    let outside: u64 = r.out_of_range.iter().map(|&o| o as u64).sum();
    vec![
        format!(
            "{}: {} columns x {} initial states, {} + {} periods of {} steps ({:.3e} instance-steps)",
            engine.describe(),
            sweep.x.steps,
            r.ics,
            m.strobe.transient_periods,
            m.strobe.samples,
            m.strobe.steps_per_period,
            r.steps as f64
        ),
        format!(
            "{diverged} instances diverged, {contact} touched the rail (in {columns} columns); \
             {outside} samples outside the y range [{:.6}, {:.6}]",
            r.y_range.0, r.y_range.1
        ),
    ]
}

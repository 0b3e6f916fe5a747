//! `kind = "chaos_map"`: the largest Lyapunov exponent (`measure = "lyapunov"`) or the
//! stroboscopic period (`measure = "period"`) over a plane of two model parameters. One kind
//! with a `measure` field, because both measures come out of the same tangent run per cell:
//! the CSV and `.npy` files always hold both, only the figure differs.

pub mod cells;
mod tiles;

pub use tiles::{tile_cells, tiles_line, TILE_BYTES};

use super::axis::AxisSpec;
use super::{Rendered, RunContext};
use crate::analysis::lyapunov::{Class, LyapunovSpec};
use crate::analysis::orbit::Strobe;
use crate::error::{Error, Result};
use crate::model::{check_range, Params, State, Variant, PARAMS};
use crate::output::{npy_bytes_f64, Dataset, Table};
use crate::render::{Axis, Colormap, Figure, Layer, Panel, Raster, Rgb, Scale};
use crate::scene::{check_model, Scene};
use crate::shard;
use cells::{CellJob, CellResult, CellRun};
use serde::{Deserialize, Serialize};

/// What the figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Measure {
    /// Largest Lyapunov exponent in 1/s, diverging colours centred on zero.
    #[default]
    Lyapunov,
    /// Period and class, categorical colours with a legend.
    Period,
}

/// `x0 = "rest"`: the equilibrium, X = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NamedState {
    /// X = (0, 0, 0, 0).
    Rest,
}

/// Initial states of every cell: `"rest"` or a list of normalised states (u, u', v, v').
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "plot.x0 must be \"rest\" or a list of normalised states [[u, du, v, dv], ...]"
)]
pub enum InitialStates {
    /// A named state.
    Named(NamedState),
    /// Explicit states; several reveal coexisting attractors.
    List(Vec<[f64; 4]>),
}

impl InitialStates {
    /// The states as vectors.
    pub fn states(&self) -> Vec<State> {
        match self {
            InitialStates::Named(NamedState::Rest) => vec![State::zeros()],
            InitialStates::List(v) => v.iter().map(|s| State::from(*s)).collect(),
        }
    }
}

/// The `[plot]` table of a chaos map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// "lyapunov" (default) or "period".
    #[serde(default)]
    pub measure: Measure,
    /// Horizontal parameter axis (2..=4096 steps).
    pub x: AxisSpec,
    /// Vertical parameter axis (2..=4096 steps), a different parameter.
    pub y: AxisSpec,
    /// Initial states: "rest" (default) or up to 16 normalised states; a cell reports the
    /// largest exponent over them and the number of distinct attractors.
    #[serde(default = "defaults::x0")]
    pub x0: InitialStates,
    /// Forcing periods discarded first (0..=1e6).
    #[serde(default = "defaults::transient_periods")]
    pub transient_periods: u32,
    /// Periods averaged for the exponent and searched for a period (2..=1e6). Chaotic
    /// exponents scatter by about 2.5/sqrt(periods) relative (kp = 4500).
    #[serde(default = "defaults::periods")]
    pub periods: u32,
    /// RK4 steps per forcing period (16..=10000).
    #[serde(default = "defaults::steps_per_period")]
    pub steps_per_period: u32,
    /// Largest period searched for (1..=1000, at most periods / 2).
    #[serde(default = "defaults::max_period")]
    pub max_period: u32,
    /// Periods drawn with a colour of their own in the period map (1..=12, at most
    /// max_period); longer ones share the "longer" colour.
    #[serde(default = "defaults::shown_periods")]
    pub shown_periods: u32,
    /// Aperiodic cells with |exponent| <= dead_band (1/tau) count as quasi-periodic (0..=1).
    #[serde(default = "defaults::dead_band")]
    pub dead_band: f64,
    /// Period tolerance relative to the attractor size (1e-12..=0.1; MODEL.md §7: 1e-5).
    #[serde(default = "defaults::period_tol")]
    pub period_tol: f64,
    /// Relative tolerance for two periodic attractors to count as one (1e-9..=1).
    #[serde(default = "defaults::attractor_tol")]
    pub attractor_tol: f64,
    /// Half range of the Lyapunov colour scale in 1/s (default: the largest |exponent|).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lle_limit: Option<f64>,
}

mod defaults {
    use super::{InitialStates, NamedState};
    pub fn x0() -> InitialStates {
        InitialStates::Named(NamedState::Rest)
    }
    pub fn transient_periods() -> u32 {
        300
    }
    pub fn periods() -> u32 {
        300
    }
    pub fn steps_per_period() -> u32 {
        200
    }
    pub fn max_period() -> u32 {
        32
    }
    pub fn shown_periods() -> u32 {
        8
    }
    pub fn dead_band() -> f64 {
        1e-3
    }
    pub fn period_tol() -> f64 {
        1e-5
    }
    pub fn attractor_tol() -> f64 {
        1e-3
    }
}

impl Spec {
    /// Checks every field and that every cell is a valid model; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Spec> {
        super::reject_pulse_inputs(params, "chaos_map")?;
        if self.x.param == self.y.param {
            return Err(Error::invalid(
                "plot.y.param",
                format!(
                    "choose a parameter different from plot.x.param = {}",
                    self.x.param
                ),
            ));
        }
        for (name, axis) in [("plot.x", &self.x), ("plot.y", &self.y)] {
            axis.validate(name, 2, 4096)?;
        }
        let n = self.x0.states().len();
        check_range("plot.x0 (number of states)", n as f64, 1.0, 16.0)?;
        for (i, s) in self.x0.states().iter().enumerate() {
            for (k, v) in s.iter().enumerate() {
                check_range(&format!("plot.x0[{i}][{k}]"), *v, -1e3, 1e3)?;
            }
        }
        let t = self.transient_periods as f64;
        check_range("plot.transient_periods", t, 0.0, 1e6)?;
        check_range("plot.periods", self.periods as f64, 2.0, 1e6)?;
        let steps = self.steps_per_period as f64;
        check_range("plot.steps_per_period", steps, 16.0, 1e4)?;
        let max_p = (self.periods / 2).min(1000) as f64;
        check_range("plot.max_period", self.max_period as f64, 1.0, max_p)
            .map_err(|e| e.map_allowed(|a| format!("{a}, and at most plot.periods / 2")))?;
        let shown = (self.max_period.min(12)) as f64;
        check_range("plot.shown_periods", self.shown_periods as f64, 1.0, shown)
            .map_err(|e| e.map_allowed(|a| format!("{a}, and at most plot.max_period")))?;
        check_range("plot.dead_band", self.dead_band, 0.0, 1.0)?;
        check_range("plot.period_tol", self.period_tol, 1e-12, 0.1)?;
        check_range("plot.attractor_tol", self.attractor_tol, 1e-9, 1.0)?;
        if let Some(l) = self.lle_limit {
            check_range("plot.lle_limit", l, 1e-12, 1e6)?;
        }
        self.check_cells(params, variant)?;
        Ok(self)
    }

    /// Every cell must be a valid model (e.g. ka keeps the apparent frame mass positive);
    /// the error names the axis whose range crosses the limit.
    fn check_cells(&self, params: &Params, variant: Variant) -> Result<()> {
        let (ix, iy) = (self.x.index(), self.y.index());
        for j in 0..self.y.steps {
            for i in 0..self.x.steps {
                let p = params.with(ix, self.x.value(i)).with(iy, self.y.value(j));
                if let Err(e) = check_model(&p, variant, "params.ka") {
                    let x_alone = check_model(&params.with(ix, self.x.value(i)), variant, "plot.x");
                    let field = if x_alone.is_err() { "plot.x" } else { "plot.y" };
                    return Err(Error::invalid(
                        format!("{field}.range"),
                        format!(
                            "the cell {} = {}, {} = {} is not a valid model: {e}",
                            self.x.param,
                            self.x.value(i),
                            self.y.param,
                            self.y.value(j)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The Lyapunov settings of every cell.
    pub fn lyapunov_spec(&self) -> LyapunovSpec {
        LyapunovSpec {
            strobe: Strobe {
                steps_per_period: self.steps_per_period,
                transient_periods: self.transient_periods,
                samples: self.periods,
            },
            max_period: self.max_period as usize,
            period_tol: self.period_tol,
            dead_band: self.dead_band,
        }
    }

    /// Full parameter sets of all cells, row by row from the smallest y; `cells[j * nx + i]`
    /// has x value `i` and y value `j`.
    pub fn cells(&self, base: &Params) -> Vec<Params> {
        self.cells_in(base, 0..self.x.steps as u64 * self.y.steps as u64)
    }

    /// The parameter sets of cells `range` of [`Spec::cells`] (a tile of the map).
    pub fn cells_in(&self, base: &Params, range: std::ops::Range<u64>) -> Vec<Params> {
        let (ix, iy, nx) = (self.x.index(), self.y.index(), self.x.steps as u64);
        range
            .map(|n| {
                let (i, j) = ((n % nx) as u32, (n / nx) as u32);
                base.with(ix, self.x.value(i)).with(iy, self.y.value(j))
            })
            .collect()
    }

    /// What every cell of this map computes.
    pub fn job(&self, model: Variant) -> CellJob {
        CellJob {
            model,
            x0: self.x0.states(),
            spec: self.lyapunov_spec(),
            attractor_tol: self.attractor_tol,
        }
    }
}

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

/// Legend labels and colours of the period map's categories; "rail contact" only for the
/// full model (the last category, so dropping it shifts no other).
fn categories(shown: usize, max_period: usize, variant: Variant) -> (Vec<String>, Vec<Rgb>) {
    let mut labels: Vec<String> = (1..=shown).map(|k| format!("P{k}")).collect();
    let mut colors = PERIOD_COLORS[..shown].to_vec();
    labels.push(format!(
        "longer (P{}..P{max_period} or none found, lle < 0)",
        shown + 1
    ));
    labels.extend(["chaotic", "quasi-periodic", "diverged", "rail contact"].map(String::from));
    colors.extend([
        Rgb(128, 128, 128),
        Rgb(214, 39, 40),
        Rgb(250, 225, 140),
        Rgb(25, 25, 25),
        Rgb(110, 70, 30),
    ]);
    if variant == Variant::Linearized {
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
    let job = spec.job(scene.model);
    let tile = tile_cells(&engine, &job, total)?;
    let run = shard::run_cells(
        &engine,
        total,
        &|r| spec.cells_in(&scene.params, r),
        &job,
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
    let (title, raster) = match spec.measure {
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
                Raster {
                    x: edges(&spec.x),
                    y: edges(&spec.y),
                    nx,
                    ny,
                    values: shown_values,
                    colormap: Colormap::Diverging,
                    scale: Scale::Linear {
                        lo: -limit,
                        hi: limit,
                    },
                    label: "largest Lyapunov exponent $λ_{max}$ [1/s]".into(),
                },
            )
        }
        Measure::Period => {
            let (labels, colors) = categories(shown, spec.max_period as usize, scene.model);
            (
                "stroboscopic period and class".to_string(),
                Raster {
                    x: edges(&spec.x),
                    y: edges(&spec.y),
                    nx,
                    ny,
                    values: shown_values,
                    colormap: Colormap::Viridis,
                    scale: Scale::Categorical { labels, colors },
                    label: "stroboscopic period / class".into(),
                },
            )
        }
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
            x: Axis::fixed(spec.x.label(), ex.0, ex.1),
            y: Axis::fixed(spec.y.label(), ey.0, ey.1),
            layers: vec![Layer::Raster(raster)],
            legend: spec.measure == Measure::Period,
        }],
        columns: 1,
    };
    let xs = (0..ny).flat_map(|_| (0..nx as u32).map(|i| spec.x.value(i)));
    let ys = (0..ny as u32).flat_map(|j| std::iter::repeat_n(spec.y.value(j), nx));
    let unit = |a: &AxisSpec| PARAMS[a.index()].unit;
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

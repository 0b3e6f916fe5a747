//! `kind = "time_response"`: chosen quantities (frame, body, relative, gap, current, track)
//! in SI units against time, integrated with RK4 on the CPU from a given initial state, with
//! every input of the model (sinusoid, shock, bump). An optional `vary` draws one series per
//! value of a parameter.

use super::vary::{family, Vary};
use super::Rendered;
use crate::error::{Error, Result};
use crate::integrate::{integrate_rk4, Driven, Outcome};
use crate::model::{bump, check_range, excitation, Derived, Maglev, Params, State, Variant};
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// A quantity of the time response, in SI units (lengths drawn in mm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    /// Frame displacement x = z1 (up = toward the rail).
    Frame,
    /// Car-body displacement z2.
    Body,
    /// Relative (spring) displacement y = z2 - z1.
    Relative,
    /// Air gap c0 + r - x.
    Gap,
    /// Coil current i.
    Current,
    /// Track irregularity r.
    Track,
}

impl Quantity {
    /// What it is, with its symbol (figure text, math markup).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Frame => "frame $x$",
            Quantity::Body => "body $z_2$",
            Quantity::Relative => "relative $y$",
            Quantity::Gap => "air gap $c_0 + r - x$",
            Quantity::Current => "coil current $i$",
            Quantity::Track => "track $r$",
        }
    }

    /// Axis label: the name with the unit.
    pub fn label(self) -> String {
        format!("{} [{}]", self.name(), self.column().1)
    }

    /// Name and unit for the CSV header.
    pub fn column(self) -> (&'static str, &'static str) {
        match self {
            Quantity::Frame => ("frame_x", "mm"),
            Quantity::Body => ("body_z2", "mm"),
            Quantity::Relative => ("relative_y", "mm"),
            Quantity::Gap => ("gap", "mm"),
            Quantity::Current => ("current", "A"),
            Quantity::Track => ("track_r", "mm"),
        }
    }

    /// The value at normalised time `tau` and state `s`.
    pub fn value(self, m: &Maglev, d: &Derived, c0: f64, tau: f64, s: &State) -> f64 {
        let mm = 1e3 * c0;
        match self {
            Quantity::Frame => mm * s[0],
            Quantity::Body => mm * (s[0] + s[2]),
            Quantity::Relative => mm * s[2],
            Quantity::Gap => mm * (1.0 + bump(&m.c, tau).0 - s[0]),
            Quantity::Current => d.i0 * m.accel(s, &excitation(&m.c, tau)).current,
            Quantity::Track => mm * bump(&m.c, tau).0,
        }
    }
}

/// How series are arranged in panels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layout {
    /// One panel per quantity, the `vary` values overlaid (default).
    #[default]
    PerQuantity,
    /// One panel per `vary` value, the quantities overlaid (they must share a unit).
    PerValue,
    /// Everything in one panel (the quantities must share a unit).
    Overlay,
}

/// The `[plot]` table of a time response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// End time, s (0 < t_end <= 1e4).
    pub t_end: f64,
    /// First time drawn, s (earlier times are integrated but not drawn).
    pub t_start: f64,
    /// RK4 step, s (1e-7..=1e-2).
    pub dt: f64,
    /// Quantities to draw.
    pub quantities: Vec<Quantity>,
    /// Initial state in SI units [x (m), x' (m/s), y (m), y' (m/s)] (the sweep kinds' `x0` is normalised).
    pub x0_si: [f64; 4],
    /// Panel arrangement.
    pub layout: Layout,
    /// Optional parameter variation, one series per value.
    pub vary: Option<Vary>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            t_end: 5.0,
            t_start: 0.0,
            dt: 1e-4,
            quantities: vec![Quantity::Frame, Quantity::Body],
            x0_si: [0.0; 4],
            layout: Layout::PerQuantity,
            vary: None,
        }
    }
}

/// Most rows written to the CSV and points drawn per series.
const MAX_ROWS: usize = 5000;

impl Spec {
    /// Checks ranges; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Spec> {
        check_range("plot.t_end", self.t_end, 1e-6, 1e4)?;
        check_range("plot.t_start", self.t_start, 0.0, self.t_end * (1.0 - 1e-9))?;
        check_range("plot.dt", self.dt, 1e-7, 1e-2)?;
        if self.t_end / self.dt > 2e8 {
            return Err(Error::invalid(
                "plot.dt",
                "t_end/dt exceeds 2e8 steps; raise dt",
            ));
        }
        if self.quantities.is_empty() {
            return Err(Error::invalid(
                "plot.quantities",
                "list at least one quantity",
            ));
        }
        if let Some(k) =
            (1..self.quantities.len()).find(|&k| self.quantities[..k].contains(&self.quantities[k]))
        {
            return Err(Error::invalid(
                format!("plot.quantities[{k}]"),
                "repeats an earlier quantity; list each at most once (up to 6)",
            ));
        }
        for (i, v) in self.x0_si.iter().enumerate() {
            check_range(&format!("plot.x0_si[{i}]"), *v, -10.0, 10.0)?;
        }
        if self.layout != Layout::PerQuantity {
            let unit = self.quantities[0].column().1;
            if self.quantities.iter().any(|q| q.column().1 != unit) {
                return Err(Error::invalid(
                    "plot.layout",
                    "overlay and per_value need quantities of one unit; use per_quantity",
                ));
            }
        }
        if let Some(v) = &self.vary {
            v.validate("plot.vary", params, variant, 12)?;
        }
        Ok(self)
    }
}

/// One integrated series: sampled times and quantity values, and how it ended.
struct Run {
    t: Vec<f64>,
    values: Vec<Vec<f64>>,
    outcome: Outcome,
}

fn integrate(spec: &Spec, p: &Params, variant: Variant) -> Run {
    let d = Derived::new(p);
    let m = Maglev::new(variant, p);
    let c0 = p.get("c0").expect("c0");
    let steps = (spec.t_end / spec.dt).round() as usize;
    let keep = (steps / MAX_ROWS).max(1);
    let h = spec.dt * d.w0;
    let x = spec.x0_si;
    let s0 = State::new(x[0] / c0, x[1] / (c0 * d.w0), x[2] / c0, x[3] / (c0 * d.w0));
    let mut run = Run {
        t: vec![],
        values: vec![vec![]; spec.quantities.len()],
        outcome: Outcome::Completed,
    };
    let mut n = 0usize;
    let (_, outcome) = integrate_rk4(&Driven(&m), 0.0, s0, h, steps, |tau, s| {
        let t = tau / d.w0;
        if n % keep == 0 && t >= spec.t_start - 0.5 * spec.dt {
            run.t.push(t);
            for (q, col) in spec.quantities.iter().zip(&mut run.values) {
                col.push(q.value(&m, &d, c0, tau, s));
            }
        }
        n += 1;
    });
    run.outcome = match outcome {
        Outcome::Stopped { stop, t } => Outcome::Stopped { stop, t: t / d.w0 },
        o => o,
    };
    run
}

/// Integrates every series and builds the figure and table.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let sets = family(spec.vary.as_ref(), &scene.params)?;
    let runs: Vec<Run> = sets
        .iter()
        .map(|(p, _)| integrate(spec, p, scene.model))
        .collect();
    let longest = runs.iter().max_by_key(|r| r.t.len()).expect("one run");
    let mut table = Table::default().with("t", "s", longest.t.clone());
    let mut summary = vec![];
    let mut marks = vec![];
    for ((_, label), run) in sets.iter().zip(&runs) {
        for (q, col) in spec.quantities.iter().zip(&run.values) {
            let (name, unit) = q.column();
            let name = match label {
                Some(l) => format!("{name} ({l})"),
                None => name.to_string(),
            };
            let mut col = col.clone();
            col.resize(longest.t.len(), f64::NAN);
            table = table.with(&name, unit, col);
        }
        if let Outcome::Stopped { stop, t } = run.outcome {
            let what = stop.to_string();
            let who = label.clone().unwrap_or_else(|| "the trajectory".into());
            summary.push(format!(
                "{who} {what} at t = {t:.4} s; drawn up to that time"
            ));
            marks.push(Layer::VLine {
                x: t,
                color: Rgb(200, 30, 30),
                label: Some(format!("{what} ({who})")),
            });
        }
    }
    if !summary.is_empty() {
        table.notes.push(summary.join("; "));
    }
    // Figure text of the family labels (the CSV keeps the plain ones).
    let legends: Vec<Option<String>> = sets
        .iter()
        .map(|(_, l)| {
            let v = spec.vary.as_ref();
            l.as_ref().map(|l| v.map_or(l.clone(), |v| v.legend(l)))
        })
        .collect();
    let time_axis = || Axis::fixed("time $t$ [s]", spec.t_start, spec.t_end);
    let series = |run: &Run, qi: usize, label: Option<String>| {
        Layer::Line(Series::new(label, run.t.clone(), run.values[qi].clone()))
    };
    let mut panels = vec![];
    match spec.layout {
        Layout::PerQuantity => {
            for (qi, q) in spec.quantities.iter().enumerate() {
                let mut layers: Vec<Layer> = legends
                    .iter()
                    .zip(&runs)
                    .map(|(l, r)| series(r, qi, l.clone()))
                    .collect();
                layers.extend(marks.iter().cloned());
                panels.push(panel(None, time_axis(), Axis::auto(q.label()), layers));
            }
        }
        Layout::PerValue | Layout::Overlay => {
            let unit = spec.quantities[0].column().1;
            let groups: Vec<Vec<usize>> = if spec.layout == Layout::PerValue {
                (0..runs.len()).map(|i| vec![i]).collect()
            } else {
                vec![(0..runs.len()).collect()]
            };
            for g in groups {
                let mut layers = vec![];
                for &ri in &g {
                    for (qi, q) in spec.quantities.iter().enumerate() {
                        let l = match &legends[ri] {
                            Some(v) if g.len() > 1 => format!("{} ({v})", q.name()),
                            _ => q.name().to_string(),
                        };
                        layers.push(series(&runs[ri], qi, Some(l)));
                    }
                }
                layers.extend(marks.iter().cloned());
                let title = if g.len() == 1 {
                    legends[g[0]].clone()
                } else {
                    None
                };
                let names: Vec<&str> = spec.quantities.iter().map(|q| q.name()).collect();
                panels.push(panel(
                    title,
                    time_axis(),
                    Axis::auto(format!("{} [{unit}]", names.join(", "))),
                    layers,
                ));
            }
        }
    }
    let figure = Figure {
        title: scene.title.clone(),
        panels,
        columns: 1,
    };
    let mut out = Rendered::new(figure, table);
    out.summary = summary;
    Ok(out)
}

/// A panel with a legend only where it tells series apart (or names a marker).
fn panel(title: Option<String>, x: Axis, y: Axis, layers: Vec<Layer>) -> Panel {
    let legend = layers.len() > 1;
    Panel {
        title,
        x,
        y,
        layers,
        legend,
    }
}

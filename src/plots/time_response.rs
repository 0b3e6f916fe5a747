//! `kind = "time_response"`: chosen quantities (frame, body, relative, gap, current, track)
//! in SI units against time, integrated with RK4 on the CPU from a given initial state, with
//! every input of the model (sinusoid, shock, bump). An optional `vary` draws one series per
//! value of a parameter.

use super::Rendered;
use crate::error::Result;
use crate::integrate::{integrate_rk4, Driven, Outcome};
use crate::model::{Derived, Maglev, Params, State, Variant};
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series};
use crate::scene::plot::time_response::{Layout, Spec};
use crate::scene::plot::vary::family;
use crate::scene::Scene;

/// Most rows written to the CSV and points drawn per series.
const MAX_ROWS: usize = 5000;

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

//! `kind = "time_response"`: chosen observables or states of any model against time (in
//! seconds for a model with a time scale, else in model time), integrated with RK4 on the
//! CPU from a given initial state, with every input of the model (forcing, shock, bump:
//! whatever its right-hand side has). An optional `vary` draws one series per value of a
//! parameter.

use super::Rendered;
use crate::error::Result;
use crate::integrate::{integrate_rk4_flow, Outcome};
use crate::model::Model;
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series};
use crate::scene::plot::time_response::{Layout, Quantity, Spec};
use crate::scene::plot::vary::family;
use crate::scene::Scene;

/// Most rows written to the CSV and points drawn per series.
const MAX_ROWS: usize = 5000;

/// One integrated series: sampled times (s) and quantity values, and how it ended (the stop
/// time in s).
struct Run {
    t: Vec<f64>,
    values: Vec<Vec<f64>>,
    outcome: Outcome<u32>,
}

/// Integrates `model` at `values` from `spec`'s initial state over `spec`'s window, the
/// step `dt` seconds (`dt` times the time scale in model time), keeping at most
/// [`MAX_ROWS`] samples of `quantities`.
fn integrate(spec: &Spec, quantities: &[Quantity], model: &Model, values: &[f64]) -> Run {
    let mut ev = model.evaluator(values);
    let ts = ev.time_scale();
    let steps = (spec.t_end / spec.dt).round() as usize;
    let keep = (steps / MAX_ROWS).max(1);
    let h = spec.dt * ts;
    let mut x = spec.initial_state(model, values);
    let mut run = Run {
        t: vec![],
        values: vec![vec![]; quantities.len()],
        outcome: Outcome::Completed,
    };
    let mut obs = vec![0.0; model.observables().len()];
    let mut observer = model.evaluator(values);
    let mut n = 0usize;
    let outcome = integrate_rk4_flow(&mut ev, 0.0, &mut x, h, steps, |tau, x| {
        let t = tau / ts;
        if n.is_multiple_of(keep) && t >= spec.t_start - 0.5 * spec.dt {
            run.t.push(t);
            observer.observe(tau, x, &mut obs);
            for (q, col) in quantities.iter().zip(&mut run.values) {
                col.push(q.value(&obs, x));
            }
        }
        n += 1;
    });
    run.outcome = match outcome {
        Outcome::Stopped { stop, t } => Outcome::Stopped { stop, t: t / ts },
        o => o,
    };
    run
}

/// Integrates every series and builds the figure and table.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let model: &Model = &scene.model;
    let quantities = spec.resolve(model)?;
    let sets = family(spec.vary.as_ref(), model, &scene.values)?;
    let runs: Vec<Run> = sets
        .iter()
        .map(|(values, _)| integrate(spec, &quantities, model, values))
        .collect();
    let longest = runs.iter().max_by_key(|r| r.t.len()).expect("one run");
    let (time_unit, t_label) = match model.definition().time {
        Some(_) => ("s", "time $t$ [s]"),
        None => ("-", "time $t$ [-]"),
    };
    let mut table = Table::default().with("t", time_unit, longest.t.clone());
    let mut summary = vec![];
    let mut marks = vec![];
    for ((_, label), run) in sets.iter().zip(&runs) {
        for (q, col) in quantities.iter().zip(&run.values) {
            let name = match label {
                Some(l) => format!("{} ({l})", q.name),
                None => q.name.clone(),
            };
            let mut col = col.clone();
            col.resize(longest.t.len(), f64::NAN);
            table = table.with(&name, &q.unit, col);
        }
        if let Outcome::Stopped { stop, t } = run.outcome {
            let what = model.status_says(stop).to_string();
            let who = label.clone().unwrap_or_else(|| "the trajectory".into());
            let unit = match time_unit {
                "s" => " s",
                _ => "",
            };
            summary.push(format!(
                "{who} {what} at t = {t:.4}{unit}; drawn up to that time"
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
            l.as_ref()
                .map(|l| v.map_or(l.clone(), |v| v.legend(model, l)))
        })
        .collect();
    let time_axis = || Axis::fixed(t_label, spec.t_start, spec.t_end);
    let series = |run: &Run, qi: usize, label: Option<String>| {
        Layer::Line(Series::new(label, run.t.clone(), run.values[qi].clone()))
    };
    let mut panels = vec![];
    match spec.layout {
        Layout::PerQuantity => {
            for (qi, q) in quantities.iter().enumerate() {
                let mut layers: Vec<Layer> = legends
                    .iter()
                    .zip(&runs)
                    .map(|(l, r)| series(r, qi, l.clone()))
                    .collect();
                layers.extend(marks.iter().cloned());
                panels.push(panel(None, time_axis(), Axis::auto(q.axis_label()), layers));
            }
        }
        Layout::PerValue | Layout::Overlay => {
            let unit = &quantities[0].unit;
            let groups: Vec<Vec<usize>> = if spec.layout == Layout::PerValue {
                (0..runs.len()).map(|i| vec![i]).collect()
            } else {
                vec![(0..runs.len()).collect()]
            };
            for g in groups {
                let mut layers = vec![];
                for &ri in &g {
                    for (qi, q) in quantities.iter().enumerate() {
                        let l = match &legends[ri] {
                            Some(v) if g.len() > 1 => format!("{} ({v})", q.label),
                            _ => q.label.clone(),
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
                let names: Vec<&str> = quantities.iter().map(|q| q.label.as_str()).collect();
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

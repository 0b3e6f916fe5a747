//! `kind = "phase_portrait"`: after a transient, the trajectory of any model in a pair of
//! its states or observables as a thin line with the stroboscopic Poincare points overlaid
//! as dots; optionally a second panel with the Poincare section alone over many more periods
//! (paper figures 14-16). An autonomous model samples every `sample_interval` of model time.
//!
//! Samples follow the one stroboscopic convention of every kind ([`STROBOSCOPIC`]): the
//! Poincare point `n` is the state at the end of period `transient_periods + n + 1`, the same
//! state as sample `n` of a bifurcation column.

use super::Rendered;
use crate::analysis::orbit::{model_steps, sample_period, trig_table};
use crate::analysis::period::{detect_period, MAX_PERIOD};
use crate::error::{Error, Result};
use crate::model::{Evaluator, Model};
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series};
use crate::scene::plot::phase_portrait::Spec;
use crate::scene::schema::STROBOSCOPIC;
use crate::scene::Scene;

/// Integrates and builds the figure, the trajectory table and the Poincare points file.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let model: &Model = &scene.model;
    let (qx, qy) = spec.axes(model)?;
    let mut ev = model.evaluator(&scene.values);
    let ts = ev.time_scale();
    let t_period = sample_period(&ev, spec.sample_interval.unwrap_or(0.0))?;
    let n = spec.steps_per_period;
    let h = t_period / n as f64;
    let table = trig_table(n, model.is_forced());
    let x0 = match spec.x0.is_empty() {
        true => ev.equilibrium_guess(),
        false => spec.x0.clone(),
    };
    let dim = model.n_states();
    let extra = match spec.poincare_periods {
        0 => 0,
        p => p.saturating_sub(spec.periods),
    };
    let stopped = |stop: Option<(u32, u64)>| match stop {
        Some((code, g)) => Err(Error::Trajectory {
            what: model.status_says(code).to_string(),
            t: g as f64 * h / ts,
            hint: "choose parameters with a bounded response (see the bifurcation diagram)".into(),
        }),
        None => Ok(()),
    };
    let transient = spec.transient_periods;
    let (start, stop) = model_steps(&mut ev, &x0, h, &table, (0, transient, 0), |_, _, _, _| {});
    stopped(stop)?;
    // The line starts where the transient ends and follows every step of `periods` periods;
    // the Poincare points are the ends of those and of `extra` more periods.
    let mut obs = vec![0.0; model.observables().len()];
    let mut at = |ev: &mut Evaluator, t: f64, x: &[f64]| {
        ev.observe(t, x, &mut obs);
        [qx.value(&obs, x), qy.value(&obs, x)]
    };
    let t0 = transient as f64 * t_period;
    let (mut traj, mut section) = (start.clone(), Vec::new());
    let mut traj_xy = vec![at(&mut ev, t0, &start)];
    let mut sect_xy = Vec::new();
    let mut done = 0u32;
    let kept = (transient, 0, spec.periods + extra);
    let (_, stop) = model_steps(&mut ev, &start, h, &table, kept, |ev, t, x, end| {
        if done < spec.periods {
            traj.extend_from_slice(x);
            traj_xy.push(at(ev, t, x));
        }
        if end {
            section.extend_from_slice(x);
            sect_xy.push(at(ev, t, x));
            done += 1;
        }
    });
    stopped(stop)?;
    let period = detect_period(&section, dim, 1e-5, MAX_PERIOD);
    let period_text = match period {
        Some(p) => format!("period {p}"),
        None => format!("aperiodic (no period <= {MAX_PERIOD})"),
    };
    let n_points = section.len() / dim;
    let xy = |v: &[[f64; 2]], i: usize| v.iter().map(|p| p[i]).collect::<Vec<_>>();
    let dots = |v: &[[f64; 2]], label: &str, color: Rgb, size: f32| {
        let mut sr = Series::new(Some(label.into()), xy(v, 0), xy(v, 1));
        sr.color = Some(color);
        sr.size = size;
        Layer::Points(sr)
    };
    let mut line = Series::new(Some("trajectory".into()), xy(&traj_xy, 0), xy(&traj_xy, 1));
    line.size = 0.8;
    line.color = Some(Rgb(60, 90, 160));
    let shown = (spec.periods as usize).min(sect_xy.len());
    let mut panels = vec![Panel {
        title: Some(format!(
            "trajectory, {} periods after {} transient",
            spec.periods, spec.transient_periods
        )),
        x: Axis::auto(qx.axis_label()),
        y: Axis::auto(qy.axis_label()),
        layers: vec![
            Layer::Line(line),
            dots(&sect_xy[..shown], "Poincare points", Rgb(220, 40, 30), 5.0),
        ],
        legend: true,
    }];
    if spec.poincare_periods > 0 {
        panels.push(Panel {
            title: Some(format!(
                "Poincare section, {n_points} periods: {period_text}"
            )),
            x: Axis::auto(qx.axis_label()),
            y: Axis::auto(qy.axis_label()),
            layers: vec![dots(&sect_xy, "stroboscopic points", Rgb(20, 20, 20), 2.5)],
            legend: false,
        });
    }
    // Normalised models (with a time scale) count time as tau, others as t.
    let time = match model.definition().time {
        Some(_) => "tau",
        None => "t",
    };
    let states = |t: Table, v: &[f64]| {
        model.states().iter().enumerate().fold(t, |t, (j, s)| {
            let col = v.iter().skip(j).step_by(dim).copied().collect();
            t.with(&s.name.name, &s.unit, col)
        })
    };
    let steps = traj.len() / dim;
    let data = states(
        Table::default().with(time, "-", (0..steps).map(|i| t0 + i as f64 * h).collect()),
        &traj,
    );
    let mut points = states(
        Table::default()
            .with("n", "-", (0..n_points).map(|n| n as f64).collect())
            .long_name("sample index after the transient")
            .with(
                time,
                "-",
                (0..n_points)
                    .map(|n| t0 + (n + 1) as f64 * t_period)
                    .collect(),
            )
            .long_name("model time of the sample, (transient_periods + n + 1) T"),
        &section,
    );
    points.notes.push(format!(
        "stroboscopic section, {period_text}; samples {STROBOSCOPIC}"
    ));
    let figure = Figure {
        title: scene.title.clone(),
        panels,
        columns: 2,
    };
    let mut out = Rendered::new(figure, data);
    out.tables.push((".poincare.csv".into(), points));
    out.summary.push(format!("Poincare section: {period_text}"));
    Ok(out)
}

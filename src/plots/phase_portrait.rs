//! `kind = "phase_portrait"`: after a transient, the trajectory in a pair of state variables
//! as a thin line with the stroboscopic Poincare points overlaid as dots; optionally a second
//! panel with the Poincare section alone over many more periods (paper figures 14-16).
//!
//! Samples follow the one stroboscopic convention of every kind ([`STROBOSCOPIC`]): the
//! Poincare point `n` is the state at the end of period `transient_periods + n + 1`, the same
//! state as sample `n` of a bifurcation column.

use super::Rendered;
use crate::analysis::orbit::{cos_table, step_periods};
use crate::analysis::period::{detect_period, MAX_PERIOD};
use crate::error::{Error, Result};
use crate::model::{Derived, Maglev, State};
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series};
use crate::scene::plot::phase_portrait::Spec;
use crate::scene::schema::STROBOSCOPIC;
use crate::scene::Scene;

/// [`step_periods`] with a divergence or contact turned into an error with its time in s
/// (counted from the start of this stretch of integration).
fn run_periods(
    m: &Maglev,
    s: &mut State,
    table: &[f64],
    periods: u32,
    w0: f64,
    each_step: impl FnMut(&State),
    each_period: impl FnMut(&State),
) -> Result<()> {
    step_periods(m, s, table, periods, each_step, each_period).map_err(|(stop, tau)| {
        Error::Trajectory {
            what: stop.to_string(),
            t: tau / w0,
            hint: "choose parameters with a bounded response (see the bifurcation diagram)".into(),
        }
    })
}

/// Integrates and builds the figure, the trajectory table and the Poincare points file.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let m = Maglev::new(scene.model, &scene.params);
    let w0 = Derived::new(&scene.params).w0;
    let table = cos_table(spec.steps_per_period);
    let mut s = State::from(spec.x0);
    run_periods(
        &m,
        &mut s,
        &table,
        spec.transient_periods,
        w0,
        |_| {},
        |_| {},
    )?;
    let (ix, iy) = (spec.x.index(), spec.y.index());
    // The line starts where the transient ends; the points are the ends of kept periods.
    let mut traj: Vec<State> = vec![s];
    let mut section: Vec<State> = Vec::with_capacity(spec.periods as usize);
    run_periods(
        &m,
        &mut s,
        &table,
        spec.periods,
        w0,
        |x| traj.push(*x),
        |x| section.push(*x),
    )?;
    let mut long_section = section.clone();
    if spec.poincare_periods > 0 {
        let extra = spec.poincare_periods.saturating_sub(spec.periods);
        run_periods(
            &m,
            &mut s,
            &table,
            extra,
            w0,
            |_| {},
            |x| long_section.push(*x),
        )?;
    }
    let flat: Vec<f64> = long_section
        .iter()
        .flat_map(|x| x.iter().copied())
        .collect();
    let period = detect_period(&flat, 4, 1e-5, MAX_PERIOD);
    let period_text = match period {
        Some(p) => format!("period {p}"),
        None => format!("aperiodic (no period <= {MAX_PERIOD})"),
    };
    let h = m.c.period() / spec.steps_per_period as f64;
    let col = |v: &[State], i: usize| v.iter().map(|x| x[i]).collect::<Vec<_>>();
    let dots = |v: &[State], label: &str, color: Rgb, size: f32| {
        let mut sr = Series::new(Some(label.into()), col(v, ix), col(v, iy));
        sr.color = Some(color);
        sr.size = size;
        Layer::Points(sr)
    };
    let mut line = Series::new(Some("trajectory".into()), col(&traj, ix), col(&traj, iy));
    line.size = 0.8;
    line.color = Some(Rgb(60, 90, 160));
    let mut panels = vec![Panel {
        title: Some(format!(
            "trajectory, {} periods after {} transient",
            spec.periods, spec.transient_periods
        )),
        x: Axis::auto(spec.x.label()),
        y: Axis::auto(spec.y.label()),
        layers: vec![
            Layer::Line(line),
            dots(&section, "Poincare points", Rgb(220, 40, 30), 5.0),
        ],
        legend: true,
    }];
    if spec.poincare_periods > 0 {
        panels.push(Panel {
            title: Some(format!(
                "Poincare section, {} periods: {period_text}",
                long_section.len()
            )),
            x: Axis::auto(spec.x.label()),
            y: Axis::auto(spec.y.label()),
            layers: vec![dots(
                &long_section,
                "stroboscopic points",
                Rgb(20, 20, 20),
                2.5,
            )],
            legend: false,
        });
    }
    let t_period = m.c.period();
    let tau0 = spec.transient_periods as f64 * t_period;
    let data = Table::default()
        .with(
            "tau",
            "-",
            (0..traj.len()).map(|i| tau0 + i as f64 * h).collect(),
        )
        .with("u", "-", col(&traj, 0))
        .with("du", "-", col(&traj, 1))
        .with("v", "-", col(&traj, 2))
        .with("dv", "-", col(&traj, 3));
    let mut points = Table::default()
        .with(
            "n",
            "-",
            (0..long_section.len()).map(|n| n as f64).collect(),
        )
        .long_name("sample index after the transient")
        .with(
            "tau",
            "-",
            (0..long_section.len())
                .map(|n| tau0 + (n + 1) as f64 * t_period)
                .collect(),
        )
        .long_name("normalised time of the sample, (transient_periods + n + 1) T")
        .with("u", "-", col(&long_section, 0))
        .with("du", "-", col(&long_section, 1))
        .with("v", "-", col(&long_section, 2))
        .with("dv", "-", col(&long_section, 3));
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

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
use crate::model::{check_range, Derived, Maglev, Params, State, Variant};
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series};
use crate::scene::schema::STROBOSCOPIC;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// A normalised state variable (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateVar {
    /// Frame displacement u = x/c0.
    U,
    /// Frame velocity du/dtau.
    Du,
    /// Relative displacement v = y/c0.
    V,
    /// Relative velocity dv/dtau.
    Dv,
}

impl StateVar {
    /// Index into the state vector.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Axis label.
    pub fn label(self) -> &'static str {
        match self {
            StateVar::U => "$u = x/c_0$ [-]",
            StateVar::Du => "$u' = du/dτ$ [-]",
            StateVar::V => "$v = y/c_0$ [-]",
            StateVar::Dv => "$v' = dv/dτ$ [-]",
        }
    }
}

/// The `[plot]` table of a phase portrait.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// Forcing periods integrated and discarded first (0..=1e6).
    pub transient_periods: u32,
    /// Periods of trajectory drawn (1..=10000).
    pub periods: u32,
    /// RK4 steps per forcing period (16..=10000).
    pub steps_per_period: u32,
    /// Horizontal variable.
    pub x: StateVar,
    /// Vertical variable.
    pub y: StateVar,
    /// Periods of the extra Poincare-only panel (0 = no such panel; up to 1e6).
    pub poincare_periods: u32,
    /// Initial state (u, u', v, v'), normalised.
    pub x0: [f64; 4],
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            transient_periods: 1000,
            periods: 60,
            steps_per_period: 400,
            x: StateVar::U,
            y: StateVar::Du,
            poincare_periods: 3000,
            x0: [0.0; 4],
        }
    }
}

impl Spec {
    /// Checks ranges; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, _variant: Variant) -> Result<Spec> {
        super::reject_pulse_inputs(params, "phase_portrait")?;
        check_range(
            "plot.transient_periods",
            self.transient_periods as f64,
            0.0,
            1e6,
        )?;
        check_range("plot.periods", self.periods as f64, 1.0, 1e4)?;
        check_range(
            "plot.steps_per_period",
            self.steps_per_period as f64,
            16.0,
            1e4,
        )?;
        check_range(
            "plot.poincare_periods",
            self.poincare_periods as f64,
            0.0,
            1e6,
        )?;
        for (i, v) in self.x0.iter().enumerate() {
            check_range(&format!("plot.x0[{i}]"), *v, -1e3, 1e3)?;
        }
        if self.x == self.y {
            return Err(Error::invalid(
                "plot.y",
                "choose a variable different from plot.x",
            ));
        }
        Ok(self)
    }
}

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

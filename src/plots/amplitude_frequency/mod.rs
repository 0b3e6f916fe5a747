//! `kind = "amplitude_frequency"`: state amplitudes against forcing frequency from
//! incremental harmonic balance with arc-length continuation (stable branches solid,
//! unstable dashed, folds marked), optionally overlaid with brute-force RK4 sweeps up and
//! down in frequency, and one curve per value of a varied parameter (paper figures 5-10).
//! Any model with a periodic forcing whose frequency is a parameter (the harmonic balance
//! of `analysis::harmonic_balance`); amplitudes are (max - min)/2.
//!
//! The maglev models draw two panels, "body" v = y/c0 (the relative, spring, displacement
//! of the body, MODEL.md §7.5) and "frame" u = x/c0; other models one panel per state.

mod layers;
mod table;

use super::Rendered;
use crate::analysis::continuation::{continue_branch, Branch, ContinuationOptions};
use crate::analysis::frequency_sweep::{sweep_up_down, SweepOptions, UpDown};
use crate::analysis::harmonic_balance::frequency_parameter;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::render::{Axis, Figure, Panel};
use crate::scene::plot::amplitude_frequency::{FrequencyUnit, Spec};
use crate::scene::plot::axis::symbol;
use crate::scene::plot::vary::family;
use crate::scene::Scene;

/// A computed curve: its labels, branch, optional sweep, and frequency factor.
struct Curve {
    /// Plain label (tables, messages).
    label: Option<String>,
    /// Figure text of the label (math markup, with the unit).
    legend: Option<String>,
    factor: f64,
    branch: Branch,
    sweep: Option<UpDown>,
}

/// Continues the curve at parameter values `values` (and sweeps it, if asked); errors name
/// the curve when it has a label.
fn compute(
    model: &Model,
    spec: &Spec,
    values: &[f64],
    ci: usize,
    label: Option<String>,
    legend: Option<String>,
) -> Result<Curve> {
    let co = ContinuationOptions {
        ds: ContinuationOptions::default().ds.min(spec.ds_max),
        ds_max: spec.ds_max,
        max_points: spec.max_points,
        ..ContinuationOptions::default()
    };
    let [lo, hi] = spec.omega_range;
    let named = |e| in_curve(e, ci, label.as_deref());
    let branch =
        continue_branch(model, values, (lo, hi), &spec.hb_options(), &co).map_err(named)?;
    let sweep = match &spec.sweep {
        None => None,
        Some(s) => {
            let [a, b] = s.range.unwrap_or(spec.omega_range);
            let n = s.points as usize;
            let omegas: Vec<f64> = (0..n)
                .map(|j| a + (b - a) * j as f64 / (n - 1) as f64)
                .collect();
            let opts = SweepOptions {
                steps_per_period: s.steps_per_period,
                transient_periods: s.transient_periods,
                measure_periods: s.measure_periods,
            };
            let sw = sweep_up_down(model, values, &omegas, &opts).map_err(named)?;
            Some(sw)
        }
    };
    Ok(Curve {
        label,
        legend,
        factor: spec
            .frequency_unit
            .factor(model.evaluator(values).time_scale()),
        branch,
        sweep,
    })
}

/// Adds "(curve `ci`: `label`)" to what failed in a convergence or trajectory error, so
/// that a family's message says which curve (and, in the error, at which Omega).
fn in_curve(e: Error, ci: usize, label: Option<&str>) -> Error {
    let Some(label) = label else { return e };
    let tag = |what: String| format!("{what} (curve {ci}: {label})");
    match e {
        Error::NoConvergence { what, omega, hint } => Error::NoConvergence {
            what: tag(what),
            omega,
            hint,
        },
        Error::Trajectory { what, t, hint } => Error::Trajectory {
            what: tag(what),
            t,
            hint,
        },
        e => e,
    }
}

/// The words of a diagram: the frequency column and axis, and one panel per amplitude.
pub(super) struct Names {
    /// The normalised frequency's column in the tables and its name in summaries.
    omega_column: String,
    omega_name: String,
    /// The axis label in the spec's frequency unit.
    axis: String,
    /// One panel per drawn amplitude.
    panels: Vec<Amplitude>,
    /// What the amplitude columns are (a note of the curve table).
    note: String,
}

/// One drawn amplitude: the state, the panel title, its axis label and its column.
struct Amplitude {
    state: usize,
    title: String,
    label: String,
    column: String,
}

impl Names {
    /// The maglev models' body (v) and frame (u) panels and columns (`body_v`, `frame_u`,
    /// `Omega_normalised`), as the paper figures have them; another model's states by name
    /// (`x_amplitude`, ...) against its forcing-frequency parameter.
    fn of(model: &Model, maglev: bool, unit: FrequencyUnit) -> Result<Names> {
        let state = |name: &str| {
            model
                .states()
                .iter()
                .position(|s| s.name.name == name)
                .ok_or_else(|| {
                    Error::invalid(
                        "model",
                        format!("model {} has no state '{name}'", model.name()),
                    )
                })
        };
        if maglev {
            let amp = |state, title: &str, label: &str, column: &str| Amplitude {
                state,
                title: title.into(),
                label: label.into(),
                column: column.into(),
            };
            return Ok(Names {
                omega_column: "Omega_normalised".into(),
                omega_name: "Omega".into(),
                axis: unit.label().into(),
                panels: vec![
                    amp(
                        state("v")?,
                        "(a) body",
                        "body amplitude $|v| = |y|/c_0$ [-]",
                        "body_v",
                    ),
                    amp(
                        state("u")?,
                        "(b) frame",
                        "frame amplitude $|u| = |x|/c_0$ [-]",
                        "frame_u",
                    ),
                ],
                note: "body_v = (max-min)/2 of y/c0, frame_u of x/c0".into(),
            });
        }
        let freq = &model.params()[frequency_parameter(model)?];
        let name = freq.name.name.clone();
        let axis = match unit {
            FrequencyUnit::Normalised => {
                format!("forcing frequency {} [{}]", symbol(&name), freq.unit)
            }
            u => u.label().into(),
        };
        let panels = model
            .states()
            .iter()
            .enumerate()
            .map(|(j, s)| Amplitude {
                state: j,
                title: format!("({}) {}", (b'a' + (j % 26) as u8) as char, s.name.name),
                label: format!("amplitude of {} [{}]", s.name.name, s.unit),
                column: format!("{}_amplitude", s.name.name),
            })
            .collect();
        Ok(Names {
            omega_column: name.clone(),
            omega_name: name,
            axis,
            panels,
            note: "NAME_amplitude = (max-min)/2 of state NAME over one period".into(),
        })
    }
}

/// Continues every curve (and sweeps, if asked) and builds the figure and tables.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let model: &Model = &scene.model;
    let unit = spec.frequency_unit;
    let names = Names::of(model, scene.variant.is_some(), unit)?;
    let curves = family(spec.vary.as_ref(), model, &scene.values)?
        .into_iter()
        .enumerate()
        .map(|(ci, (values, label))| {
            let legend = spec
                .vary
                .as_ref()
                .zip(label.as_ref())
                .map(|(v, l)| v.legend(model, l));
            compute(model, spec, &values, ci, label, legend)
        })
        .collect::<Result<Vec<_>>>()?;
    let panels = names
        .panels
        .iter()
        .map(|a| Panel {
            title: Some(a.title.clone()),
            x: Axis::auto(names.axis.clone()),
            y: Axis::auto(a.label.clone()),
            layers: layers::layers(&curves, a.state),
            legend: true,
        })
        .collect();
    let figure = Figure {
        title: scene.title.clone(),
        panels,
        columns: 2,
    };
    let (curve_table, summary) = table::curve_table(&curves, spec, &names);
    let mut out = Rendered::new(figure, curve_table);
    if spec.sweep.is_some() {
        out.tables
            .push((".sweep.csv".into(), table::sweep_table(&curves, &names)));
    }
    out.summary = summary;
    out.provenance.push((
        "harmonic_balance".into(),
        format!(
            "H = {}, AFT {} samples, Floquet RK4 >= 400 steps/period; sweeps on the CPU",
            spec.harmonics, spec.time_samples
        ),
    ));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the message written out by hand; unlabelled curves and other errors unchanged.
    #[test]
    fn errors_name_the_curve_and_omega() {
        let e = Error::NoConvergence {
            what: "arc-length continuation (H = 5)".into(),
            omega: 0.75,
            hint: "lower ds_min".into(),
        };
        let msg = in_curve(e, 1, Some("k1 = 2e6")).to_string();
        assert_eq!(
            msg,
            "arc-length continuation (H = 5) (curve 1: k1 = 2e6) did not converge at \
             Omega = 0.75; lower ds_min"
        );
        let plain = Error::invalid("plot.x", "bad");
        assert_eq!(
            in_curve(plain, 0, Some("k1 = 2e6")).to_string(),
            "plot.x: bad"
        );
        let e = Error::Trajectory {
            what: "of the sweep up at Omega = 1 diverged".into(),
            t: 2.0,
            hint: "h".into(),
        };
        assert!(in_curve(e, 0, None)
            .to_string()
            .starts_with("the trajectory of the sweep up"));
    }
}

//! `kind = "amplitude_frequency"`: body and frame amplitude against forcing frequency from
//! incremental harmonic balance with arc-length continuation (stable branches solid,
//! unstable dashed, folds marked), optionally overlaid with brute-force RK4 sweeps up and
//! down in frequency, and one curve per value of a varied parameter (paper figures 5-10).
//!
//! "Body" is v = y/c0, the relative (spring) displacement of the body, as in MODEL.md §7.5;
//! "frame" is u = x/c0. Amplitudes are (max - min)/2, normalised by the gap c0.

mod layers;
mod table;

use super::Rendered;
use crate::analysis::continuation::{continue_branch, Branch, ContinuationOptions};
use crate::analysis::frequency_sweep::{sweep_up_down, SweepOptions, UpDown};
use crate::error::{Error, Result};
use crate::model::{Model, Params};
use crate::render::{Axis, Figure, Panel};
use crate::scene::plot::amplitude_frequency::Spec;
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

/// Continues the curve of parameter set `p` (and sweeps it, if asked); errors name the
/// curve when it has a label.
fn compute(
    model: &Model,
    spec: &Spec,
    p: &Params,
    ci: usize,
    label: Option<String>,
    legend: Option<String>,
) -> Result<Curve> {
    let values = p.values_for(model);
    let co = ContinuationOptions {
        ds: ContinuationOptions::default().ds.min(spec.ds_max),
        ds_max: spec.ds_max,
        max_points: spec.max_points,
        ..ContinuationOptions::default()
    };
    let [lo, hi] = spec.omega_range;
    let named = |e| in_curve(e, ci, label.as_deref());
    let branch =
        continue_branch(model, &values, (lo, hi), &spec.hb_options(), &co).map_err(named)?;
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
            let sw = sweep_up_down(model, &values, &omegas, &opts).map_err(named)?;
            Some(sw)
        }
    };
    Ok(Curve {
        label,
        legend,
        factor: spec
            .frequency_unit
            .factor(model.evaluator(&values).time_scale()),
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

/// The state indices of the body (v) and frame (u) amplitudes of a maglev model.
fn body_frame(model: &Model) -> Result<[usize; 2]> {
    let index = |name: &str| {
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
    Ok([index("v")?, index("u")?])
}

/// Continues every curve (and sweeps, if asked) and builds the figure and tables.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let model = scene.model.model();
    let curves = family(spec.vary.as_ref(), &scene.params)?
        .into_iter()
        .enumerate()
        .map(|(ci, (p, label))| {
            let legend = spec
                .vary
                .as_ref()
                .zip(label.as_ref())
                .map(|(v, l)| v.legend(l));
            compute(model, spec, &p, ci, label, legend)
        })
        .collect::<Result<Vec<_>>>()?;
    let unit = spec.frequency_unit;
    let states = body_frame(model)?;
    let panel = |title: &str, state: usize, ylabel: &str| Panel {
        title: Some(title.into()),
        x: Axis::auto(unit.label()),
        y: Axis::auto(ylabel),
        layers: layers::layers(&curves, state),
        legend: true,
    };
    let figure = Figure {
        title: scene.title.clone(),
        panels: vec![
            panel("(a) body", states[0], "body amplitude $|v| = |y|/c_0$ [-]"),
            panel(
                "(b) frame",
                states[1],
                "frame amplitude $|u| = |x|/c_0$ [-]",
            ),
        ],
        columns: 2,
    };
    let (curve_table, summary) = table::curve_table(&curves, spec, states);
    let mut out = Rendered::new(figure, curve_table);
    if spec.sweep.is_some() {
        out.tables
            .push((".sweep.csv".into(), table::sweep_table(&curves, states)));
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

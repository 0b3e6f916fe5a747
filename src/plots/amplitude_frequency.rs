//! `kind = "amplitude_frequency"`: body and frame amplitude against forcing frequency from
//! incremental harmonic balance with arc-length continuation (stable branches solid,
//! unstable dashed, folds marked), optionally overlaid with brute-force RK4 sweeps up and
//! down in frequency, and one curve per value of a varied parameter (paper figures 5-10).
//!
//! "Body" is v = y/c0, the relative (spring) displacement of the body, as in MODEL.md §7.5;
//! "frame" is u = x/c0. Amplitudes are (max - min)/2, normalised by the gap c0.

use super::vary::{family, Vary};
use super::Rendered;
use crate::analysis::continuation::{continue_branch, Branch, ContinuationOptions};
use crate::analysis::frequency_sweep::{sweep_up_down, SweepOptions, UpDown};
use crate::analysis::harmonic_balance::HbOptions;
use crate::error::{Error, Result};
use crate::model::{check_range, Derived, Maglev, Params, Variant};
use crate::output::Table;
use crate::render::{Axis, Figure, Layer, Panel, Rgb, Series, Stroke};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// Unit of the frequency axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FrequencyUnit {
    /// Omega = omega / w0 (w0 = sqrt(k1/m1) depends on k1 and m1).
    #[default]
    Normalised,
    /// omega in rad/s (compare families over k1 or m1 in this unit).
    RadPerS,
    /// omega / (2 pi) in Hz.
    Hz,
}

impl FrequencyUnit {
    /// Factor from Omega to this unit for a model with time scale `w0` (1/s).
    fn factor(self, w0: f64) -> f64 {
        match self {
            FrequencyUnit::Normalised => 1.0,
            FrequencyUnit::RadPerS => w0,
            FrequencyUnit::Hz => w0 / (2.0 * std::f64::consts::PI),
        }
    }

    fn label(self) -> &'static str {
        match self {
            FrequencyUnit::Normalised => "forcing frequency Omega = omega/w0 [-]",
            FrequencyUnit::RadPerS => "forcing frequency omega [rad/s]",
            FrequencyUnit::Hz => "forcing frequency [Hz]",
        }
    }

    fn column(self) -> (&'static str, &'static str) {
        match self {
            FrequencyUnit::Normalised => ("Omega", "-"),
            FrequencyUnit::RadPerS => ("omega", "rad/s"),
            FrequencyUnit::Hz => ("frequency", "Hz"),
        }
    }
}

/// Brute-force time-integration sweep drawn over the curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SweepSpec {
    /// Frequencies, evenly spaced over `range` (2..=2000).
    pub points: u32,
    /// Normalised frequency range of the sweep; `None` = the plot's `omega_range`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// RK4 steps per forcing period (16..=10000).
    pub steps_per_period: u32,
    /// Periods discarded at each frequency (0..=100000).
    pub transient_periods: u32,
    /// Periods measured at each frequency (1..=1000).
    pub measure_periods: u32,
}

impl Default for SweepSpec {
    fn default() -> Self {
        SweepSpec {
            points: 80,
            range: None,
            steps_per_period: 200,
            transient_periods: 60,
            measure_periods: 2,
        }
    }
}

/// The `[plot]` table of an amplitude-frequency diagram.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Spec {
    /// Normalised frequency range [start, end] of the continuation
    /// ([`OMEGA_MIN`] <= start < end <= [`OMEGA_MAX`]).
    pub omega_range: [f64; 2],
    /// Harmonics H of the balance (1..=64; DC is always included).
    pub harmonics: usize,
    /// AFT time samples per period (more than 4 H, at most 8192).
    pub time_samples: usize,
    /// Largest arc-length step of the continuation (1e-4..=10).
    pub ds_max: f64,
    /// Most points per branch (10..=1000000).
    pub max_points: usize,
    /// Unit of the frequency axis.
    pub frequency_unit: FrequencyUnit,
    /// Optional family: one curve per value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vary: Option<Vary>,
    /// Optional brute-force sweep overlay (per curve).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSpec>,
}

impl Default for Spec {
    fn default() -> Self {
        Spec {
            omega_range: [0.2, 8.0],
            harmonics: 5,
            time_samples: 64,
            ds_max: 0.5,
            max_points: 20000,
            frequency_unit: FrequencyUnit::Normalised,
            vary: None,
            sweep: None,
        }
    }
}

/// Smallest normalised frequency of the plot: each point's Floquet check takes
/// 2 pi / (Omega 0.01) RK4 steps (12 600 at 0.05; `harmonic_balance::MAX_FLOQUET_STEPS`).
pub const OMEGA_MIN: f64 = 0.05;
/// Largest normalised frequency of the plot.
pub const OMEGA_MAX: f64 = 100.0;

/// Curve colours (Okabe-Ito), explicit so that a curve's stable and unstable parts match.
const COLORS: [Rgb; 8] = [
    Rgb(0, 114, 178),
    Rgb(213, 94, 0),
    Rgb(0, 158, 115),
    Rgb(204, 121, 167),
    Rgb(86, 180, 233),
    Rgb(230, 159, 0),
    Rgb(120, 120, 120),
    Rgb(0, 0, 0),
];

impl Spec {
    /// Checks ranges; errors name `plot.<field>`.
    pub fn validate(self, params: &Params, variant: Variant) -> Result<Spec> {
        super::reject_pulse_inputs(params, "amplitude_frequency")?;
        if variant != Variant::Linearized {
            return Err(Error::invalid(
                "model",
                "amplitude_frequency uses harmonic balance of the linearized model; set \
                 model = \"linearized\"",
            ));
        }
        let [lo, hi] = self.omega_range;
        check_range("plot.omega_range[0]", lo, OMEGA_MIN, OMEGA_MAX)?;
        check_range("plot.omega_range[1]", hi, OMEGA_MIN, OMEGA_MAX)?;
        if lo >= hi {
            return Err(Error::invalid("plot.omega_range", "must be increasing"));
        }
        self.hb_options().validate().map_err(|e| match e {
            Error::OutOfRange {
                field,
                value,
                allowed,
            } => Error::OutOfRange {
                field: field.replace("hb.", "plot."),
                value,
                allowed,
            },
            e => e,
        })?;
        check_range("plot.ds_max", self.ds_max, 1e-4, 10.0)?;
        check_range("plot.max_points", self.max_points as f64, 10.0, 1e6)?;
        if let Some(v) = &self.vary {
            if v.param == "Omega" {
                return Err(Error::invalid(
                    "plot.vary.param",
                    "Omega is the horizontal axis; vary another parameter",
                ));
            }
            v.validate("plot.vary", params, variant, COLORS.len())?;
        }
        if let Some(s) = &self.sweep {
            check_range("plot.sweep.points", s.points as f64, 2.0, 2000.0)?;
            let [a, b] = s.range.unwrap_or(self.omega_range);
            check_range("plot.sweep.range[0]", a, OMEGA_MIN, OMEGA_MAX)?;
            check_range("plot.sweep.range[1]", b, OMEGA_MIN, OMEGA_MAX)?;
            if a >= b {
                return Err(Error::invalid("plot.sweep.range", "must be increasing"));
            }
            let spp = s.steps_per_period as f64;
            check_range("plot.sweep.steps_per_period", spp, 16.0, 1e4)?;
            let tp = s.transient_periods as f64;
            check_range("plot.sweep.transient_periods", tp, 0.0, 1e5)?;
            let mp = s.measure_periods as f64;
            check_range("plot.sweep.measure_periods", mp, 1.0, 1e3)?;
        }
        Ok(self)
    }

    fn hb_options(&self) -> HbOptions {
        HbOptions {
            harmonics: self.harmonics,
            time_samples: self.time_samples,
            ..HbOptions::default()
        }
    }
}

/// A computed curve: its branch, optional sweep, and frequency factor.
struct Curve {
    label: Option<String>,
    factor: f64,
    branch: Branch,
    sweep: Option<UpDown>,
}

fn compute(spec: &Spec, p: &Params, label: Option<String>) -> Result<Curve> {
    let m = Maglev::new(Variant::Linearized, p);
    let co = ContinuationOptions {
        ds: ContinuationOptions::default().ds.min(spec.ds_max),
        ds_max: spec.ds_max,
        max_points: spec.max_points,
        ..ContinuationOptions::default()
    };
    let [lo, hi] = spec.omega_range;
    let branch = continue_branch(&m, (lo, hi), &spec.hb_options(), &co)?;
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
            Some(sweep_up_down(Variant::Linearized, p, &omegas, &opts)?)
        }
    };
    Ok(Curve {
        label,
        factor: spec.frequency_unit.factor(Derived::new(p).w0),
        branch,
        sweep,
    })
}

/// Stable and unstable polylines of one curve: a segment is stable when both ends are;
/// non-finite points break each line between its runs.
fn split_by_stability(xs: &[f64], ys: &[f64], stable: &[bool]) -> [(Vec<f64>, Vec<f64>); 2] {
    let mut out: [(Vec<f64>, Vec<f64>, Option<usize>); 2] =
        [(vec![], vec![], None), (vec![], vec![], None)];
    for i in 0..xs.len().saturating_sub(1) {
        let k = usize::from(!(stable[i] && stable[i + 1]));
        let line = &mut out[k];
        if line.2 != Some(i) {
            if line.2.is_some() {
                line.0.push(f64::NAN);
                line.1.push(f64::NAN);
            }
            line.0.push(xs[i]);
            line.1.push(ys[i]);
        }
        line.0.push(xs[i + 1]);
        line.1.push(ys[i + 1]);
        line.2 = Some(i + 1);
    }
    out.map(|(x, y, _)| (x, y))
}

/// The layers of one panel (`dof` 0 = frame u, 1 = body v).
fn layers(curves: &[Curve], dof: usize) -> Vec<Layer> {
    let amp =
        |s: &crate::analysis::harmonic_balance::HbSolution| [s.amplitude_u, s.amplitude_v][dof];
    let mut out = vec![];
    let (mut fx, mut fy) = (vec![], vec![]);
    for (ci, c) in curves.iter().enumerate() {
        let color = COLORS[ci % COLORS.len()];
        let pts = &c.branch.points;
        let xs: Vec<f64> = pts.iter().map(|s| s.omega * c.factor).collect();
        let ys: Vec<f64> = pts.iter().map(amp).collect();
        let stable: Vec<bool> = pts.iter().map(|s| s.stable).collect();
        let [st, un] = split_by_stability(&xs, &ys, &stable);
        let label = c.label.clone().or_else(|| Some("harmonic balance".into()));
        for ((x, y), (stroke, label)) in [st, un]
            .into_iter()
            .zip([(Stroke::Solid, label), (Stroke::Dashed, None)])
        {
            if !x.is_empty() {
                let mut s = Series::new(label, x, y);
                s.color = Some(color);
                s.stroke = stroke;
                s.size = 2.0;
                out.push(Layer::Line(s));
            }
        }
        for f in &c.branch.folds {
            let (a, b) = (&pts[f.index], &pts[f.index + 1]);
            let near = if (a.omega - f.omega).abs() < (b.omega - f.omega).abs() {
                a
            } else {
                b
            };
            fx.push(f.omega * c.factor);
            fy.push(amp(near));
        }
        if let Some(sw) = &c.sweep {
            for (dir, pts, size, col) in [
                ("up", &sw.up, 6.0, color),
                ("down", &sw.down, 3.0, Rgb(20, 20, 20)),
            ] {
                let label = (ci == 0).then(|| format!("RK4 sweep {dir}"));
                let xs = pts.iter().map(|p| p.omega * c.factor).collect();
                let ys = pts
                    .iter()
                    .map(|p| [p.amplitude_u, p.amplitude_v][dof])
                    .collect();
                let mut s = Series::new(label, xs, ys);
                s.color = Some(col);
                s.size = size;
                out.push(Layer::Points(s));
            }
        }
    }
    if !fx.is_empty() {
        let mut s = Series::new(Some("fold".into()), fx, fy);
        s.color = Some(Rgb(200, 0, 0));
        s.size = 8.0;
        out.push(Layer::Points(s));
    }
    out
}

/// Continues every curve (and sweeps, if asked) and builds the figure and tables.
pub fn build(scene: &Scene, spec: &Spec) -> Result<Rendered> {
    let curves = family(spec.vary.as_ref(), &scene.params)?
        .into_iter()
        .map(|(p, label)| compute(spec, &p, label))
        .collect::<Result<Vec<_>>>()?;
    let unit = spec.frequency_unit;
    let panel = |title: &str, dof: usize, ylabel: &str| Panel {
        title: Some(title.into()),
        x: Axis::auto(unit.label()),
        y: Axis::auto(ylabel),
        layers: layers(&curves, dof),
        legend: true,
    };
    let figure = Figure {
        title: scene.title.clone(),
        panels: vec![
            panel("(a) body", 1, "body amplitude |v| = |y|/c0 [-]"),
            panel("(b) frame", 0, "frame amplitude |u| = |x|/c0 [-]"),
        ],
        columns: 2,
    };
    let mut cols: [Vec<f64>; 7] = Default::default();
    let mut sweep_cols: [Vec<f64>; 5] = Default::default();
    let mut summary = vec![];
    for (ci, c) in curves.iter().enumerate() {
        for s in &c.branch.points {
            let row = [
                ci as f64,
                s.omega,
                s.omega * c.factor,
                s.amplitude_v,
                s.amplitude_u,
                f64::from(u8::from(s.stable)),
                s.multiplier_max,
            ];
            cols.iter_mut().zip(row).for_each(|(col, v)| col.push(v));
        }
        if let Some(sw) = &c.sweep {
            for (dir, pts) in [(0.0, &sw.up), (1.0, &sw.down)] {
                for p in pts {
                    let row = [ci as f64, dir, p.omega, p.amplitude_v, p.amplitude_u];
                    sweep_cols
                        .iter_mut()
                        .zip(row)
                        .for_each(|(col, v)| col.push(v));
                }
            }
        }
        let name = c
            .label
            .as_ref()
            .map(|l| format!(" ({l})"))
            .unwrap_or_default();
        let folds: Vec<String> = c
            .branch
            .folds
            .iter()
            .map(|f| format!("{:.4}", f.omega))
            .collect();
        summary.push(format!(
            "curve {ci}{name}: {} points, folds at Omega = [{}]",
            c.branch.points.len(),
            folds.join(", ")
        ));
    }
    let (fname, funit) = unit.column();
    let mut table = Table::default().with("curve", "-", cols[0].clone()).with(
        "Omega_normalised",
        "-",
        cols[1].clone(),
    );
    if unit != FrequencyUnit::Normalised {
        table = table.with(fname, funit, cols[2].clone());
    }
    let names = ["body_v", "frame_u", "stable", "max_multiplier"];
    for (name, col) in names.iter().zip(&cols[3..]) {
        table = table.with(name, "-", col.clone());
    }
    table.notes.push(format!(
        "harmonic balance H = {}, {} AFT samples; stable = 1 when all Floquet multipliers \
         |mu| < 1; body_v = (max-min)/2 of y/c0, frame_u of x/c0",
        spec.harmonics, spec.time_samples
    ));
    table.notes.extend(summary.iter().cloned());
    let mut out = Rendered::new(figure, table);
    if spec.sweep.is_some() {
        let mut sweep = Table::default()
            .with("curve", "-", sweep_cols[0].clone())
            .with("direction", "-", sweep_cols[1].clone())
            .with("Omega_normalised", "-", sweep_cols[2].clone())
            .with("body_v", "-", sweep_cols[3].clone())
            .with("frame_u", "-", sweep_cols[4].clone());
        sweep.notes.push(
            "RK4 time-integration sweep, direction 0 = up, 1 = down (state carried between \
             frequencies); amplitudes (max-min)/2 over the measured periods"
                .into(),
        );
        out.extra
            .push((".sweep.csv".into(), sweep.to_csv().into_bytes()));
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

    /// Oracle: the segments worked out by hand (stable, stable, unstable, stable points).
    #[test]
    fn stability_split_keeps_lines_connected() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [0.0; 5];
        let [st, un] = split_by_stability(&xs, &ys, &[true, true, false, true, true]);
        assert_eq!(st.0[..2], [0.0, 1.0]);
        assert!(st.0[2].is_nan());
        assert_eq!(st.0[3..], [3.0, 4.0]);
        assert_eq!(un.0, vec![1.0, 2.0, 3.0]);
    }
}

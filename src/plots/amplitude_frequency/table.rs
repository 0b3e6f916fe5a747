//! The raw-data tables of an amplitude-frequency diagram: the continued curves (one row per
//! point) with a summary per curve, and the brute-force sweeps.

use super::Curve;
use crate::output::Table;
use crate::scene::plot::amplitude_frequency::{FrequencyUnit, Spec};

/// The curve table (curve, Omega, the axis frequency unless normalised, amplitudes,
/// stability, largest multiplier) and one summary line per curve (points, folds); `states`
/// are the indices of the body and frame states.
pub(super) fn curve_table(
    curves: &[Curve],
    spec: &Spec,
    states: [usize; 2],
) -> (Table, Vec<String>) {
    let mut cols: [Vec<f64>; 7] = Default::default();
    let mut summary = vec![];
    for (ci, c) in curves.iter().enumerate() {
        for s in &c.branch.points {
            let row = [
                ci as f64,
                s.omega,
                s.omega * c.factor,
                s.amplitudes[states[0]],
                s.amplitudes[states[1]],
                f64::from(u8::from(s.stable)),
                s.multiplier_max,
            ];
            cols.iter_mut().zip(row).for_each(|(col, v)| col.push(v));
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
    let unit = spec.frequency_unit;
    let (fname, funit) = unit.column();
    let [curve, omega, freq, rest @ ..] = cols;
    let mut table = Table::default()
        .with("curve", "-", curve)
        .with("Omega_normalised", "-", omega);
    if unit != FrequencyUnit::Normalised {
        table = table.with(fname, funit, freq);
    }
    let names = ["body_v", "frame_u", "stable", "max_multiplier"];
    for (name, col) in names.iter().zip(rest) {
        table = table.with(name, "-", col);
    }
    table.notes.push(format!(
        "harmonic balance H = {}, {} AFT samples; stable = 1 when all Floquet multipliers \
         |mu| < 1; body_v = (max-min)/2 of y/c0, frame_u of x/c0",
        spec.harmonics, spec.time_samples
    ));
    table.notes.extend(summary.iter().cloned());
    (table, summary)
}

/// The sweep table (curve, direction, Omega, body and frame amplitudes) of the curves that
/// have sweeps.
pub(super) fn sweep_table(curves: &[Curve], states: [usize; 2]) -> Table {
    let mut cols: [Vec<f64>; 5] = Default::default();
    for (ci, c) in curves.iter().enumerate() {
        let Some(sw) = &c.sweep else { continue };
        for (dir, pts) in [(0.0, &sw.up), (1.0, &sw.down)] {
            for p in pts {
                let [v, u] = states.map(|i| p.amplitudes[i]);
                let row = [ci as f64, dir, p.omega, v, u];
                cols.iter_mut().zip(row).for_each(|(col, v)| col.push(v));
            }
        }
    }
    let names = [
        "curve",
        "direction",
        "Omega_normalised",
        "body_v",
        "frame_u",
    ];
    let mut table = names
        .iter()
        .zip(cols)
        .fold(Table::default(), |t, (name, col)| t.with(name, "-", col));
    table.notes.push(
        "RK4 time-integration sweep, direction 0 = up, 1 = down (state carried between \
         frequencies); amplitudes (max-min)/2 over the measured periods"
            .into(),
    );
    table
}

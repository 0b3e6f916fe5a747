//! The raw-data tables of an amplitude-frequency diagram: the continued curves (one row per
//! point) with a summary per curve, and the brute-force sweeps.

use super::{Curve, Names};
use crate::output::Table;
use crate::scene::plot::amplitude_frequency::{FrequencyUnit, Spec};

/// The curve table (curve, Omega, the axis frequency unless normalised, amplitudes,
/// stability, largest multiplier) and one summary line per curve (points, folds), in the
/// words of `names`.
pub(super) fn curve_table(curves: &[Curve], spec: &Spec, names: &Names) -> (Table, Vec<String>) {
    let na = names.panels.len();
    let mut cols: Vec<Vec<f64>> = vec![vec![]; na + 5];
    let mut summary = vec![];
    for (ci, c) in curves.iter().enumerate() {
        for s in &c.branch.points {
            let amps = names.panels.iter().map(|a| s.amplitudes[a.state]);
            let row = [ci as f64, s.omega, s.omega * c.factor]
                .into_iter()
                .chain(amps)
                .chain([f64::from(u8::from(s.stable)), s.multiplier_max]);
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
            "curve {ci}{name}: {} points, folds at {} = [{}]",
            c.branch.points.len(),
            names.omega_name,
            folds.join(", ")
        ));
    }
    let unit = spec.frequency_unit;
    let (fname, funit) = unit.column();
    let mut cols = cols.into_iter();
    let mut next = || cols.next().expect("one column per name");
    let mut table =
        Table::default()
            .with("curve", "-", next())
            .with(&names.omega_column, "-", next());
    let freq = next();
    if unit != FrequencyUnit::Normalised {
        table = table.with(fname, funit, freq);
    }
    let amplitudes = names.panels.iter().map(|a| a.column.as_str());
    for name in amplitudes.chain(["stable", "max_multiplier"]) {
        table = table.with(name, "-", next());
    }
    table.notes.push(format!(
        "harmonic balance H = {}, {} AFT samples; stable = 1 when all Floquet multipliers \
         |mu| < 1; {}",
        spec.harmonics, spec.time_samples, names.note
    ));
    table.notes.extend(summary.iter().cloned());
    (table, summary)
}

/// The sweep table (curve, direction, Omega, the amplitudes) of the curves that have
/// sweeps.
pub(super) fn sweep_table(curves: &[Curve], names: &Names) -> Table {
    let mut cols: Vec<Vec<f64>> = vec![vec![]; names.panels.len() + 3];
    for (ci, c) in curves.iter().enumerate() {
        let Some(sw) = &c.sweep else { continue };
        for (dir, pts) in [(0.0, &sw.up), (1.0, &sw.down)] {
            for p in pts {
                let amps = names.panels.iter().map(|a| p.amplitudes[a.state]);
                let row = [ci as f64, dir, p.omega].into_iter().chain(amps);
                cols.iter_mut().zip(row).for_each(|(col, v)| col.push(v));
            }
        }
    }
    let heads = ["curve", "direction", names.omega_column.as_str()];
    let amplitudes = names.panels.iter().map(|a| a.column.as_str());
    let mut table = heads
        .into_iter()
        .chain(amplitudes)
        .zip(cols)
        .fold(Table::default(), |t, (name, col)| t.with(name, "-", col));
    table.notes.push(
        "RK4 time-integration sweep, direction 0 = up, 1 = down (state carried between \
         frequencies); amplitudes (max-min)/2 over the measured periods"
            .into(),
    );
    table
}

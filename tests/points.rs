//! `--points` of bifurcation diagrams: the stroboscopic states the backend that drew the
//! diagram computed, on the GPU its own (recorded by `shaders/orbit.wgsl`), held to the CPU's
//! f64 states and to the histogram they were binned into.

use crate::common::scenes::BOUNDARY_DIAGRAM;
use maglev_bif::output::{Table, Values};
use maglev_bif::plots::{build, Rendered, RunContext};
use maglev_bif::scene::Scene;
use maglev_bif::sweep::bin_index;

/// Two periodic columns at the default parameters (MODEL.md §7.9, tests/reference.rs):
/// kp = 7640 is P2, kp = 9000 is P1.
const PERIODIC: &str = r#"
title = "periodic"
output = "periodic"
[image]
width = 320
height = 200
[plot]
kind = "bifurcation"
x = { param = "kp", range = [7640.0, 9000.0], steps = 2 }
transient_periods = 1000
samples = 16
"#;

/// `BOUNDARY_DIAGRAM` (across the divergence boundary near kp = 3750, two initial states)
/// with no transient and 100 samples: some instances stop while they are being binned (the
/// y range is given, so there is no pilot), and their samples must leave the histogram
/// again; some samples lie outside the y range.
const STOPPING: [&str; 3] = [
    "plot.transient_periods=0",
    "plot.samples=100",
    "plot.y_range=[-5.0, 20.0]",
];

/// Renders `scene` with `sets` and `--points` on `backend` (and `precision` on the GPU).
fn render(scene: &str, sets: &[&str], backend: &str, precision: &str) -> Rendered {
    crate::common::gpu();
    let mut set: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    set.push(format!("backend={backend}"));
    set.push(format!("precision={precision}"));
    let scene = Scene::from_text("points", scene, &set).unwrap();
    let ctx = RunContext {
        points: true,
        ..RunContext::default()
    };
    build(&scene, &ctx).unwrap()
}

fn points(r: &Rendered) -> &Table {
    &r.tables
        .iter()
        .find(|(suffix, _)| suffix == ".points.csv")
        .expect("a points table")
        .1
}

/// The points as rows (kp, ic, n, u, du, v, dv).
fn rows(r: &Rendered) -> Vec<Vec<f64>> {
    let t = points(r);
    (0..t.columns[0].values.len())
        .map(|i| t.columns.iter().map(|c| c.values[i]).collect())
        .collect()
}

/// Largest difference of the states of two point sets with the same rows.
fn max_state_difference(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            assert_eq!(x[..3], y[..3], "same column, initial state and sample");
            (3..7).map(|k| (x[k] - y[k]).abs()).fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Oracle: the CPU f64 reference path (`strobe_samples`). A periodic orbit is not sensitive
/// to rounding, so the GPU's f32 states agree to 1e-3; in f64 the GPU runs the same
/// operations, to 1e-10.
#[test]
fn gpu_points_of_periodic_columns_equal_the_cpu_f64_points() {
    let cpu = render(PERIODIC, &[], "cpu", "f64");
    let cpu_rows = rows(&cpu);
    assert_eq!(cpu_rows.len(), 2 * 16, "every sample of both columns");
    let f32 = rows(&render(PERIODIC, &[], "gpu", "f32"));
    let d32 = max_state_difference(&f32, &cpu_rows);
    assert!(d32 <= 1e-3, "f32: {d32}");
    let f64 = rows(&render(PERIODIC, &[], "gpu", "f64"));
    let d64 = max_state_difference(&f64, &cpu_rows);
    assert!(d64 <= 1e-10, "f64: {d64}");
}

/// The histogram `count` and its y range [lo, hi] from the diagram's dataset.
fn histogram(r: &Rendered) -> (Vec<u32>, f64, f64) {
    let ds = r.data.as_ref().expect("a dataset");
    let count = ds.variables.iter().find(|v| v.name == "count").unwrap();
    let Values::U32(h) = &count.values else {
        panic!("u32 counts")
    };
    let y = ds
        .variables
        .iter()
        .find(|v| v.dims == [count.dims[0].clone()]);
    let range = &y.expect("the y coordinate").attrs["range"];
    let lo = range[0].as_f64().unwrap();
    let hi = range[1].as_f64().unwrap();
    (h.clone(), lo, hi)
}

/// Oracle: `sweep::bin_index`, the binning rule, applied to the exported points of the
/// completed instances (all `samples` rows present; a stopped instance's are never drawn).
/// In f64 the GPU bins with the same operations as `bin_index` (in f32 a point on a bin edge
/// may round to the other side, so f32 is held to the column totals only).
#[test]
fn gpu_points_are_exactly_the_samples_its_histogram_counted() {
    let (columns, bins, samples) = (12usize, 40u32, 100usize);
    for precision in ["f64", "f32"] {
        let r = render(BOUNDARY_DIAGRAM, &STOPPING, "gpu", precision);
        let (hist, lo, hi) = histogram(&r);
        let scale = bins as f64 / (hi - lo);
        let rows = rows(&r);
        let (kp_lo, kp_step) = (3000.0, 2000.0 / (columns - 1) as f64);
        let mut recount = vec![0u32; hist.len()];
        let (mut stopped, mut outside) = (0, 0);
        for inst in rows.chunk_by(|a, b| a[..2] == b[..2]) {
            if inst.len() < samples {
                stopped += 1;
                continue;
            }
            let col = ((inst[0][0] - kp_lo) / kp_step).round() as usize;
            for row in inst {
                match bin_index(row[3], lo, hi, scale, bins) {
                    Some(b) => recount[b as usize * columns + col] += 1,
                    None => outside += 1,
                }
            }
        }
        assert!(
            stopped > 0 && outside > 0,
            "{precision}: {stopped} stopped, {outside} out"
        );
        let totals = |h: &[u32]| -> Vec<u32> {
            (0..columns)
                .map(|c| (0..bins as usize).map(|b| h[b * columns + c]).sum())
                .collect()
        };
        assert_eq!(totals(&recount), totals(&hist), "{precision}");
        if precision == "f64" {
            assert_eq!(recount, hist);
        }
    }
}

/// Oracle: the run's own engine description; the points say which backend computed them.
#[test]
fn points_name_the_backend_that_computed_them() {
    for (backend, precision, want) in [("cpu", "f64", "cpu"), ("gpu", "f32", "(f32)")] {
        let r = render(PERIODIC, &[], backend, precision);
        let notes = points(&r).notes.join(" ");
        assert!(notes.contains(want), "{notes}");
        let used = r
            .provenance
            .iter()
            .find(|(k, _)| k == "points_backend")
            .unwrap();
        assert!(used.1.contains(want), "{used:?}");
    }
}

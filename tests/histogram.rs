//! Histogram binning against a direct count written here: every row edge, both halves of the
//! range, the top edge (clamped into the top row) and samples outside the range (counted per
//! instance, never binned), for `bin_index` and for the histograms that the CPU and GPU
//! sweeps return and bifurcation diagrams draw.

use crate::common::gpu;
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::engine::{Engine, Precision};
use maglev_bif::gpu::Tuning;
use maglev_bif::model::{param_index, Params, Variant};
use maglev_bif::sweep::{bin_index, Axis, OrbitMeasure, OrbitResult, Progress, Status};
use maglev_bif::sweep::{Sweep, X0};

/// The row of `y` by counting the row edges lo + k (hi - lo) / bins, k = 1 .. bins - 1, that
/// lie at or below it (no floor, no scale); y = hi is in the top row; `None` outside
/// [lo, hi] and for NaN.
fn counted_row(y: f64, lo: f64, hi: f64, bins: u32) -> Option<u32> {
    if !(lo <= y && y <= hi) {
        return None;
    }
    let edge = |k: u32| lo + (hi - lo) * k as f64 / bins as f64;
    Some((1..bins).filter(|&k| edge(k) <= y).count() as u32)
}

/// Oracle: the direct count. Ranges with exact (dyadic) edges, so every edge, a point just
/// below and just above it and the midpoints of all rows (both halves) are exact; the top
/// edge goes into the top row, anything beyond either end or NaN nowhere.
#[test]
fn bin_index_equals_a_direct_count_at_every_edge() {
    for (lo, hi, bins) in [(-3.0, 5.0, 8u32), (0.0, 1.0, 16), (-64.0, 64.0, 64)] {
        let w = (hi - lo) / bins as f64;
        let mut ys = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for k in 0..=bins {
            let e = lo + w * k as f64;
            ys.extend([e, e - w / 1024.0, e + w / 1024.0, e + w / 2.0]);
        }
        let mut rows = vec![0u32; bins as usize];
        for y in ys {
            let got = bin_index(y, lo, hi, bins as f64 / (hi - lo), bins);
            assert_eq!(got, counted_row(y, lo, hi, bins), "y = {y} in [{lo}, {hi}]");
            if let Some(r) = got {
                rows[r as usize] += 1;
            }
        }
        // Every row got its lower edge, a point above it, its midpoint and a point below its
        // upper edge; the top row also the top edge itself.
        let mut want = vec![4u32; bins as usize];
        want[bins as usize - 1] = 5;
        assert_eq!(rows, want, "[{lo}, {hi}] in {bins} rows");
    }
}

/// Eight chaotic columns (kp 4000-5500 from rest, MODEL.md §7.3: bounded, |u| < 145) whose
/// every sample is kept in the tail, so the test can count them itself.
fn chaotic_sweep() -> (Sweep, OrbitMeasure) {
    let sweep = crate::common::maglev_sweep(
        Variant::Linearized,
        &Params::default(),
        Axis::new(param_index("kp").unwrap(), 4000.0, 5500.0, 8),
        X0::Rest,
    );
    let measure = OrbitMeasure {
        strobe: Strobe {
            steps_per_period: 100,
            transient_periods: 100,
            samples: 200,
        },
        observable: crate::common::observable("u"),
        bins: 64,
        y_range: None,
        tail: 200,
    };
    (sweep, measure)
}

/// Asserts that the histogram and the outside counts of `r` equal a direct count of its
/// samples (the tails, which hold every sample) over its y range. A sample within 1e-4 of a
/// row height of an interior edge may sit in either neighbouring row (f32 rounds the row
/// position by ~1e-6 rows); every other sample must be in its counted row. Returns the
/// counted histogram.
fn assert_direct_count(what: &str, r: &OrbitResult) -> Vec<u32> {
    let (lo, hi) = r.y_range;
    let (bins, cols) = (r.bins as usize, r.columns as usize);
    let mut sure = vec![0u32; bins * cols];
    let mut maybe = vec![0u32; bins * cols];
    for (i, tail) in r.tail.iter().enumerate() {
        let col = i / r.ics;
        assert_eq!(r.status[i], Status::Ok, "{what}: instance {i}");
        assert_eq!(
            tail.len() as u32,
            r.samples_taken[i],
            "{what}: instance {i}"
        );
        let mut outside = 0;
        for &y in tail {
            let Some(row) = counted_row(y, lo, hi, r.bins) else {
                outside += 1;
                continue;
            };
            let x = (y - lo) / (hi - lo) * bins as f64;
            let edge = x.round() as usize;
            if (x - x.round()).abs() < 1e-4 && edge > 0 && edge < bins {
                maybe[(edge - 1) * cols + col] += 1;
                maybe[edge * cols + col] += 1;
            } else {
                sure[row as usize * cols + col] += 1;
            }
        }
        assert_eq!(r.out_of_range[i], outside, "{what}: outside, instance {i}");
    }
    let inside: u32 =
        r.tail.iter().map(|t| t.len() as u32).sum::<u32>() - r.out_of_range.iter().sum::<u32>();
    assert_eq!(r.histogram_total(), inside as u64, "{what}: total");
    for b in 0..bins * cols {
        assert!(
            sure[b] <= r.histogram[b] && r.histogram[b] <= sure[b] + maybe[b],
            "{what}: row {} column {}: {} binned, {} counted (+{} at an edge)",
            b / cols,
            b % cols,
            r.histogram[b],
            sure[b],
            maybe[b]
        );
    }
    sure
}

/// Oracle: the direct count (`assert_direct_count`), on the CPU and on the GPU (f32 and f64)
/// from their own samples, not from each other. First with the automatic range (the pilot
/// samples are binned after the range is known), then with the range from the smallest to
/// the largest sample of column 0: those two samples sit exactly on the bottom and top edges
/// (row 0 and, clamped, the top row), and the other columns' samples beyond it are outside.
/// Not vacuous: both halves of the rows are filled and samples fall outside.
#[test]
fn sweep_histograms_equal_a_direct_count_of_their_samples() {
    let (s, mut m) = chaotic_sweep();
    let gpu = |precision| Engine::Gpu {
        ctx: gpu().clone(),
        precision,
        tuning: Tuning::default(),
    };
    for e in [Engine::Cpu, gpu(Precision::F32), gpu(Precision::F64)] {
        let what = e.describe();
        m.y_range = None;
        let auto = e.run_orbits(&s, &m, &Progress::hidden()).unwrap();
        let counted = assert_direct_count(&format!("{what}, automatic range"), &auto);
        let half = counted.len() / 2;
        assert!(counted[..half].iter().sum::<u32>() > 0 && counted[half..].iter().sum::<u32>() > 0);

        let col0 = &auto.tail[0];
        let lo = col0.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = col0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        m.y_range = Some((lo, hi));
        let given = e.run_orbits(&s, &m, &Progress::hidden()).unwrap();
        assert_eq!(
            given.tail, auto.tail,
            "{what}: the range does not change the orbits"
        );
        assert_direct_count(&format!("{what}, range of column 0"), &given);
        let cols = given.columns as usize;
        let top = (given.bins as usize - 1) * cols;
        assert!(
            given.histogram[0] >= 1 && given.histogram[top] >= 1,
            "{what}: edges"
        );
        assert!(
            given.out_of_range.iter().sum::<u32>() > 0,
            "{what}: nothing outside"
        );
    }
}

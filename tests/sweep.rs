//! Sweep definitions and the CPU backend: axis and grid formulas, validation, the y range
//! protocol and continuation.

use crate::common::maglev_oracle::{Maglev, State};
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::engine::Engine;
use maglev_bif::model::{param_index, Params, Variant};
use maglev_bif::sweep::{Axis, OrbitMeasure, OrbitResult, Progress, Status, Sweep, X0};
use maglev_bif::Error;

fn kp_axis(lo: f64, hi: f64, steps: u32) -> Axis {
    Axis::new(param_index("kp").unwrap(), lo, hi, steps)
}

fn sweep(x: Axis, x0: X0) -> Sweep {
    crate::common::maglev_sweep(Variant::Linearized, &Params::default(), x, x0)
}

fn measure(transient: u32, samples: u32, y_range: Option<(f64, f64)>) -> OrbitMeasure {
    OrbitMeasure {
        strobe: Strobe {
            steps_per_period: 200,
            transient_periods: transient,
            samples,
        },
        observable: crate::common::observable("u"),
        bins: 32,
        y_range,
        tail: samples.min(8),
    }
}

fn cpu(s: &Sweep, m: &OrbitMeasure) -> OrbitResult {
    Engine::Cpu.run_orbits(s, m, &Progress::hidden()).unwrap()
}

/// Oracle: the formula lo + (hi - lo) c / (steps - 1) by hand.
#[test]
fn axis_values_and_grid_states_follow_their_formulas() {
    let a = kp_axis(1000.0, 3000.0, 5);
    let v: Vec<f64> = (0..5).map(|c| a.value(c)).collect();
    assert_eq!(v, [1000.0, 1500.0, 2000.0, 2500.0, 3000.0]);
    assert_eq!(kp_axis(1000.0, 3000.0, 1).value(0), 1000.0);
    let g = X0::Grid {
        lo: vec![0.0, 1.0, 2.0, 3.0],
        hi: vec![1.0, 1.0, 4.0, 3.0],
        counts: vec![2, 1, 3, 1],
    };
    let s = g.states(4);
    assert_eq!(g.per_column(), 6);
    assert_eq!(s[0], [0.0, 1.0, 2.0, 3.0]);
    assert_eq!(s[1], [0.0, 1.0, 3.0, 3.0]);
    assert_eq!(s[5], [1.0, 1.0, 4.0, 3.0]);
}

fn field_of(e: Error) -> String {
    match e {
        Error::OutOfRange { field, .. } | Error::Invalid { field, .. } => field,
        e => panic!("not a field error: {e}"),
    }
}

/// Bad sweeps and measures give an error naming the field, never a panic.
#[test]
fn invalid_sweeps_name_the_field() {
    let ok = sweep(kp_axis(8000.0, 9000.0, 4), X0::Rest);
    let m = measure(10, 8, None);
    let run = |s: &Sweep, m: &OrbitMeasure| {
        field_of(
            Engine::Cpu
                .run_orbits(s, m, &Progress::hidden())
                .unwrap_err(),
        )
    };
    let mut s = ok.clone();
    s.x.steps = 0;
    assert_eq!(run(&s, &m), "sweep.x.steps");
    let mut s = ok.clone();
    s.x.lo = -5.0;
    assert_eq!(run(&s, &m), "sweep.x.range");
    let mut s = ok.clone();
    s.x.param = 99;
    assert_eq!(run(&s, &m), "sweep.x.param");
    let mut s = ok.clone();
    s.x0 = X0::Grid {
        lo: vec![0.0; 4],
        hi: vec![0.0; 4],
        counts: vec![1, 0, 1, 1],
    };
    assert_eq!(run(&s, &m), "sweep.x0.counts");
    s.x0 = X0::List(vec![vec![f64::NAN, 0.0, 0.0, 0.0]]);
    assert_eq!(run(&s, &m), "sweep.x0[0][0]");
    s.x0 = X0::List(vec![vec![0.0; 4], vec![0.0; 3]]);
    assert_eq!(run(&s, &m), "sweep.x0[1]");
    let mut bad = m;
    bad.observable = 99;
    assert_eq!(run(&ok, &bad), "measure.observable");
    let mut bad = m;
    bad.bins = 0;
    assert_eq!(run(&ok, &bad), "measure.bins");
    let mut bad = m;
    bad.tail = 9;
    assert_eq!(run(&ok, &bad), "measure.tail");
    let mut bad = m;
    bad.y_range = Some((1.0, 1.0));
    assert_eq!(run(&ok, &bad), "measure.y_range");
    let mut bad = m;
    bad.strobe.steps_per_period = 3;
    assert_eq!(run(&ok, &bad), "measure.steps_per_period");
}

/// Oracle: MODEL.md §7.9 (kp = 9000 is P1 at u = 16.8263). A P1 column puts every sample
/// into one bin of the automatic range; a given range that excludes it counts every sample
/// as outside and bins none.
#[test]
fn y_range_automatic_or_given_and_outside_samples_counted() {
    let s = sweep(kp_axis(9000.0, 9000.0, 1), X0::Rest);
    let r = cpu(&s, &measure(1000, 40, None));
    assert_eq!(r.status[0], Status::Ok);
    assert!((r.tail[0][7] - 16.8263).abs() < 1e-3);
    let (lo, hi) = r.extent[0].unwrap();
    assert!(r.y_range.0 < lo && hi < r.y_range.1);
    assert!(
        r.y_range.1 - r.y_range.0 > 0.3,
        "1 % of |u| on each side: {:?}",
        r.y_range
    );
    assert_eq!(r.histogram_total(), 40);
    // The point sits at the centre of its padded range, a row edge for an even row count:
    // rounding noise may split it between the two middle rows, never further.
    let rows: Vec<usize> = (0..32).filter(|&b| r.histogram[b] > 0).collect();
    assert!(rows.iter().all(|&b| b == 15 || b == 16), "rows {rows:?}");
    let r = cpu(&s, &measure(600, 40, Some((0.0, 10.0))));
    assert_eq!(
        (r.histogram_total(), r.out_of_range[0], r.samples_taken[0]),
        (0, 40, 40)
    );
}

/// The observable u after each of the last `tail` periods of a column run from `x0` by the
/// hand-written oracle's one-period map (`Maglev::advance_period`), and the state after the
/// run's last period.
fn column_by_hand(kp: f64, x0: State, m: &OrbitMeasure) -> (Vec<f64>, State) {
    let model = Maglev::new(Variant::Linearized, &crate::common::params(&[("kp", kp)]));
    let total = m.strobe.transient_periods + m.strobe.samples;
    let mut x = x0;
    let mut tail = Vec::new();
    for p in 0..total {
        x = model.advance_period(&x, m.strobe.steps_per_period).unwrap();
        if p >= total - m.tail {
            tail.push(x[0]);
        }
    }
    (tail, x)
}

/// Oracle: the protocol by hand (`column_by_hand`, the one-period map chained in the test):
/// the upward sweep starts its first column from rest and every later column from the last
/// state of the previous one, the downward sweep the same from the other end; both
/// directions are kept and every direction's histogram adds up to the total.
#[test]
fn continuation_chains_columns_in_both_directions_from_rest() {
    let axis = kp_axis(7600.0, 9000.0, 5);
    let m = measure(200, 16, Some((-40.0, 60.0)));
    let cont = cpu(&sweep(axis, X0::Continue), &m);
    assert_eq!(cont.ics, 2);
    for (ic, order) in [(0, [0u32, 1, 2, 3, 4]), (1, [4, 3, 2, 1, 0])] {
        let mut x = State::zeros();
        for col in order {
            let (tail, last) = column_by_hand(axis.value(col), x, &m);
            let got = &cont.tail[cont.instance(col, ic)];
            let worst = got.iter().zip(&tail).map(|(a, b)| (a - b).abs());
            let worst = worst.fold(0.0f64, f64::max);
            assert!(
                worst < 1e-9,
                "direction {ic} column {col}: {got:?} vs {tail:?}"
            );
            x = last;
        }
    }
    let [up, down] = cont.by_direction.clone().unwrap();
    let sum: Vec<u32> = up.iter().zip(&down).map(|(a, b)| a + b).collect();
    assert_eq!(sum, cont.histogram);
    assert_eq!(up.iter().sum::<u32>(), 5 * 16);
    assert_eq!(down.iter().sum::<u32>(), 5 * 16);
    // Not vacuous: a continued column differs from the same column run from rest.
    let (from_rest, _) = column_by_hand(axis.value(2), State::zeros(), &m);
    assert_ne!(cont.tail[cont.instance(2, 0)], from_rest);
}

/// Oracle: the scalar reference `model_strobe` (one instance at a time through the model's
/// `Evaluator`, the tape unspecialised). The lanes path (`LaneGroup`: LANES instances side
/// by side, the tape specialised to them) gives every instance the same samples, last state
/// and stop, bit for bit, also when the run is split in two passes as the sweep splits it:
/// on the bench sweep's kp range, across the divergence boundary with a chaotic column
/// (kp 4500, MODEL.md §7.3) over 50 periods, and on the full model at 200 kN (rail contact,
/// a model event).
#[test]
fn lanes_path_equals_the_scalar_reference_bit_for_bit() {
    use maglev_bif::analysis::orbit::{model_strobe, sample_period, trig_table};
    use maglev_bif::sweep::lanes::{LaneGroup, LANES};
    let cases = [
        (
            Variant::Linearized,
            7700.0,
            13000.0,
            None,
            [0.0; 4],
            (0, 20, 16),
            "bench",
        ),
        (
            Variant::Linearized,
            3000.0,
            4500.0,
            None,
            [2.0, 0.0, -2.0, 0.0],
            (0, 10, 40),
            "boundary",
        ),
        (
            Variant::Full,
            7600.0,
            9000.0,
            Some(2e5),
            [0.0; 4],
            (0, 5, 20),
            "contact",
        ),
    ];
    for (variant, lo, hi, f0, x0, (first, transient, samples), what) in cases {
        let model = variant.model();
        let mut base = Params::default();
        if let Some(f) = f0 {
            base.set("F0", f, "F0").unwrap();
        }
        let kp = param_index("kp").unwrap();
        let values: Vec<Vec<f64>> = (0..LANES)
            .map(|l| {
                let v = lo + (hi - lo) * l as f64 / (LANES - 1) as f64;
                base.with(kp, v).values_for(model)
            })
            .collect();
        let n = 200;
        let h: Vec<f64> = values
            .iter()
            .map(|v| sample_period(&model.evaluator(v), 0.0).unwrap() / n as f64)
            .collect();
        let table = trig_table(n, model.is_forced());
        let obs = model.observable_index("u").unwrap();
        let lanes = |x: [&[f64]; LANES]| {
            LaneGroup::new(
                model,
                std::array::from_fn(|l| values[l].as_slice()),
                std::array::from_fn(|l| h[l]),
                x,
            )
        };
        let whole = lanes([&x0[..]; LANES]).run(&table, (first, transient, samples), obs);
        // Two passes: the transient and 4 samples, then the rest from the states reached.
        let a = lanes([&x0[..]; LANES]).run(&table, (first, transient, 4), obs);
        let mut second = lanes(std::array::from_fn(|l| a[l].x.as_slice()));
        for (l, r) in a.iter().enumerate() {
            if r.stop.is_some() {
                second.freeze(l);
            }
        }
        let b = second.run(&table, (first + transient + 4, 0, samples - 4), obs);
        let mut stopped = 0;
        for l in 0..LANES {
            let mut ev = model.evaluator(&values[l]);
            let want = model_strobe(&mut ev, &x0, h[l], &table, (first, transient, samples), obs);
            assert_eq!(whole[l], want, "{what}, lane {l}");
            let mut split = a[l].samples.clone();
            split.extend(&b[l].samples);
            let (x, stop) = match a[l].stop {
                Some(_) => (&a[l].x, a[l].stop),
                None => (&b[l].x, b[l].stop),
            };
            assert_eq!(
                (&split, x, stop),
                (&want.samples, &want.x, want.stop),
                "{what} split, lane {l}"
            );
            stopped += want.stop.is_some() as usize;
        }
        match what {
            "bench" => assert_eq!(stopped, 0),
            "boundary" => assert!(stopped > 0 && stopped < LANES, "{stopped} stopped"),
            _ => assert!(whole.iter().all(|r| matches!(r.stop, Some((2, _))))),
        }
    }
}

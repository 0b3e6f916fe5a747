//! Harmonic balance, continuation, Floquet stability and the brute-force frequency sweep
//! against MODEL.md reference values, closed forms and time integration.

use maglev_bif::analysis::continuation::{continue_branch, Branch, ContinuationOptions};
use maglev_bif::analysis::frequency_sweep::{sweep_up_down, SweepOptions, SweepPoint};
use maglev_bif::analysis::harmonic_balance::{solve_at, HbOptions};
use maglev_bif::integrate::{integrate_rk4_flow, Outcome};
use maglev_bif::model::{Evaluator, Model, Params, Variant};
use maglev_bif::Error;
use nalgebra::{Complex, Matrix2, Vector2};

/// Indices of the frame displacement u and the spring displacement v in the maglev state.
const U: usize = 0;
const V: usize = 2;

/// Default set with F0 = 2e6 N and the given overrides.
fn params(set: &[(&str, f64)]) -> Params {
    let mut p = Params::default();
    p.set("F0", 2e6, "F0").unwrap();
    for &(name, v) in set {
        p.set(name, v, name).unwrap();
    }
    p
}

/// The linearised maglev model and the values of `p` for it.
fn linearized(p: &Params) -> (&'static Model, Vec<f64>) {
    let model = Variant::Linearized.model();
    (model, p.values_for(model))
}

fn hb(harmonics: usize) -> HbOptions {
    HbOptions {
        harmonics,
        time_samples: 32,
        ..HbOptions::default()
    }
}

/// Oracle: MODEL.md §7.9 (IHB H = 1 and H >= 3 amplitudes, the stroboscopic point) and an
/// independent time integration (RK4, T/4000, 300 transient periods from rest, max - min
/// over one finely sampled period).
#[test]
fn ihb_matches_model_md_and_time_integration_at_omega_3_4() {
    let p = params(&[("kp", 7600.0), ("kd", -0.9), ("Omega", 3.4)]);
    let (m, values) = linearized(&p);
    let h1 = solve_at(m, &values, 3.4, None, &hb(1)).unwrap();
    assert!(
        (h1.amplitudes[U] - 6.2612).abs() < 1e-4,
        "{}",
        h1.amplitudes[U]
    );
    assert!(
        (h1.amplitudes[V] - 6.4497).abs() < 1e-4,
        "{}",
        h1.amplitudes[V]
    );
    for h in [3, 5] {
        let s = solve_at(m, &values, 3.4, None, &hb(h)).unwrap();
        assert!(
            (s.amplitudes[U] - 6.2647).abs() < 1e-4,
            "H {h}: {}",
            s.amplitudes[U]
        );
        assert!(
            (s.amplitudes[V] - 6.4553).abs() < 1e-4,
            "H {h}: {}",
            s.amplitudes[V]
        );
        assert!(s.stable && s.multiplier_max < 0.95);
    }
    let s = solve_at(m, &values, 3.4, None, &hb(5)).unwrap();
    let want = [6.23960, 1.90904, -6.44781, -1.06082];
    let x0 = s.initial_state();
    for i in 0..4 {
        assert!((x0[i] - want[i]).abs() < 1e-4, "state {x0:?}");
    }

    let [tu, tv] = rk4_steady_amplitudes(&mut m.evaluator(&values), 4000, 300, [U, V]);
    assert!(
        (s.amplitudes[U] - tu).abs() < 1e-4,
        "{} vs {tu}",
        s.amplitudes[U]
    );
    assert!(
        (s.amplitudes[V] - tv).abs() < 1e-4,
        "{} vs {tv}",
        s.amplitudes[V]
    );
}

/// (max - min)/2 of `states` over one period of RK4 steps T/`n` after `transient` periods
/// from the origin (the time-integration oracle).
fn rk4_steady_amplitudes(
    ev: &mut Evaluator,
    n: usize,
    transient: usize,
    states: [usize; 2],
) -> [f64; 2] {
    let h = 2.0 * std::f64::consts::PI / ev.frequency() / n as f64;
    let mut x = vec![0.0; ev.model().n_states()];
    let out = integrate_rk4_flow(ev, 0.0, &mut x, h, n * transient, |_, _| {});
    assert_eq!(out, Outcome::Completed);
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    let t0 = (n * transient) as f64 * h;
    integrate_rk4_flow(ev, t0, &mut x, h, n, |_, x| {
        for (d, &i) in states.iter().enumerate() {
            lo[d] = lo[d].min(x[i]);
            hi[d] = hi[d].max(x[i]);
        }
    });
    [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])]
}

/// The derived quantity `name` of the model at `values`.
fn derived(m: &Model, values: &[f64], name: &str) -> f64 {
    let k = m
        .derived()
        .iter()
        .position(|d| d.name.name == name)
        .unwrap();
    m.evaluator(values).derived()[k]
}

/// Closed-form steady response of the linear 2-DOF system (k3 = 0, MODEL.md §3.1):
/// (-Omega^2 M + i Omega C + K) X = Fv, amplitudes |X_u|, |X_v|.
fn linear_response(m: &Model, values: &[f64], om: f64) -> (f64, f64) {
    let c = |name: &str| derived(m, values, name);
    let i = Complex::new(0.0, 1.0);
    let mm = Matrix2::new(c("gam"), 0.0, c("mu"), c("mu")).map(|x| Complex::new(x, 0.0));
    let cc = Matrix2::new(c("dl"), -c("ze"), 0.0, c("ze")).map(|x| Complex::new(x, 0.0));
    let kk = Matrix2::new(c("kap"), -1.0, 0.0, 1.0).map(|x| Complex::new(x, 0.0));
    let a = kk + cc * (i * om) - mm * Complex::new(om * om, 0.0);
    let x = a.lu().solve(&Vector2::new(
        Complex::new(c("f"), 0.0),
        Complex::new(0.0, 0.0),
    ));
    let x = x.unwrap();
    (x[0].norm(), x[1].norm())
}

/// Oracle: the closed-form frequency response of the linear system (k3 = 0), solved
/// directly here; with k3 = 0 the balance is exact.
#[test]
fn linear_case_equals_closed_form_frequency_response() {
    let p = params(&[("k3", 0.0), ("kd", 20.0)]);
    let (m, values) = linearized(&p);
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    for j in 0..20 {
        let om = 0.2 * (40.0f64).powf(j as f64 / 19.0);
        let s = solve_at(m, &values, om, None, &hb(3)).unwrap();
        let (xu, xv) = linear_response(m, &values, om);
        assert!(
            rel(s.amplitudes[U], xu) < 1e-8,
            "Omega {om}: u {} vs {xu}",
            s.amplitudes[U]
        );
        assert!(
            rel(s.amplitudes[V], xv) < 1e-8,
            "Omega {om}: v {} vs {xv}",
            s.amplitudes[V]
        );
        assert!(s.stable);
    }
    let co = ContinuationOptions::default();
    let b = continue_branch(m, &values, (0.2, 8.0), &hb(3), &co).unwrap();
    assert!(b.folds.is_empty() && b.points.len() > 20);
    assert_eq!(
        (b.points[0].omega, b.points.last().unwrap().omega),
        (0.2, 8.0)
    );
    for s in &b.points {
        let (xu, xv) = linear_response(m, &values, s.omega);
        assert!(rel(s.amplitudes[U], xu) < 1e-8 && rel(s.amplitudes[V], xv) < 1e-8);
    }
    // Bad input is an error naming the field, never a panic: a model without forcing
    // cannot be balanced, too few AFT samples are refused.
    let lorenz = maglev_bif::model::bundled("lorenz").unwrap();
    match solve_at(&lorenz, &lorenz.defaults(), 1.0, None, &hb(3)) {
        Err(Error::Invalid { field, message }) => {
            assert_eq!(field, "model");
            assert!(message.contains("harmonic balance needs one"), "{message}");
        }
        other => panic!("expected Invalid, got {other:?}"),
    }
    let bad = HbOptions {
        time_samples: 12,
        ..hb(3)
    };
    match solve_at(m, &values, 1.0, None, &bad) {
        Err(Error::OutOfRange { field, .. }) => assert_eq!(field, "hb.time_samples"),
        other => panic!("expected OutOfRange, got {other:?}"),
    }
}

/// The frequency after which amplitude_v changes most between consecutive sweep points.
fn jump(points: &[SweepPoint]) -> (f64, f64) {
    let w = points
        .windows(2)
        .max_by(|a, b| {
            let da = (a[1].amplitudes[V] - a[0].amplitudes[V]).abs();
            let db = (b[1].amplitudes[V] - b[0].amplitudes[V]).abs();
            da.total_cmp(&db)
        })
        .unwrap();
    (w[0].omega, (w[1].amplitudes[V] - w[0].amplitudes[V]).abs())
}

/// Oracles: the fold geometry of the continued branch (Omega turns back and forth), the
/// Floquet multipliers (saddle-node: the middle branch is unstable), and a brute-force
/// up/down time-integration sweep whose jumps must sit at the fold frequencies.
///
/// Case: the MODEL.md §7.5 base set (F0 = 2e6 N, kp = 7600, kd = 20, ka = 0.5, default
/// k3 = 2.5e8 N/m^3): the hardening spring already folds the body resonance near Omega 0.7-0.8.
#[test]
fn hardening_fold_is_passed_and_matches_sweep_jumps() {
    let p = params(&[("kd", 20.0)]);
    let (m, values) = linearized(&p);
    let co = ContinuationOptions::default();
    let b = continue_branch(m, &values, (0.3, 1.5), &hb(3), &co).unwrap();
    assert_eq!(b.folds.len(), 2, "folds {:?}", b.folds);
    let (f1, f2) = (b.folds[0], b.folds[1]);
    assert!(f1.omega > f2.omega + 0.05, "folds {f1:?} {f2:?}");
    let om: Vec<f64> = b.points.iter().map(|s| s.omega).collect();
    assert!(om[..=f1.index].windows(2).all(|w| w[1] > w[0]));
    assert!(om[f1.index + 1..=f2.index].windows(2).all(|w| w[1] < w[0]));
    assert!(om[f2.index + 1..].windows(2).all(|w| w[1] > w[0]));
    let middle = &b.points[f1.index + 1..=f2.index];
    assert!(middle.iter().all(|s| !s.stable && s.multiplier_max > 1.0));
    assert!(middle.iter().any(|s| s.multiplier_max > 1.2));
    let outer = b.points[..=f1.index]
        .iter()
        .chain(&b.points[f2.index + 1..]);
    assert!(outer.clone().all(|s| s.stable && s.multiplier_max < 1.0));
    check_fold_interpolation(&b);

    let omegas: Vec<f64> = (0..=75).map(|j| 0.6 + 0.004 * j as f64).collect();
    let opts = SweepOptions {
        steps_per_period: 200,
        transient_periods: 60,
        measure_periods: 2,
    };
    let sweep = sweep_up_down(m, &values, &omegas, &opts).unwrap();
    let (up, up_size) = jump(&sweep.up);
    let (down, down_size) = jump(&sweep.down);
    assert!(up_size > 3.0 && down_size > 3.0, "{up_size} {down_size}");
    assert!(
        (up - f1.omega).abs() < 0.02 * f1.omega,
        "up jump {up} fold {f1:?}"
    );
    assert!(
        (down - f2.omega).abs() < 0.02 * f2.omega,
        "down jump {down} fold {f2:?}"
    );
}

/// The interpolated fold frequency is the extreme Omega near its bracket.
fn check_fold_interpolation(b: &Branch) {
    for f in &b.folds {
        let (a, c) = (b.points[f.index].omega, b.points[f.index + 1].omega);
        let (lo, hi) = (a.min(c), a.max(c));
        assert!(
            f.omega >= hi - 1e-12 || f.omega <= lo + 1e-12,
            "{f:?} {a} {c}"
        );
        assert!((f.omega - a).abs() < 0.01 && (f.omega - c).abs() < 0.01);
    }
}

/// Body peak (v, rad/s) and frame peak (u for Omega > 1.5) of the continued curve.
fn peaks(p: &Params) -> (f64, f64, f64) {
    let (m, values) = linearized(p);
    let co = ContinuationOptions::default();
    let b = continue_branch(m, &values, (0.2, 8.0), &hb(3), &co).unwrap();
    let body = b
        .points
        .iter()
        .max_by(|a, b| a.amplitudes[V].total_cmp(&b.amplitudes[V]))
        .unwrap();
    let frame = b.points.iter().filter(|s| s.omega > 1.5);
    let frame = frame.map(|s| s.amplitudes[U]).fold(0.0, f64::max);
    let w0 = m.evaluator(&values).time_scale();
    (body.amplitudes[V], body.omega * w0, frame)
}

/// Oracle: MODEL.md §7.5 (time-integration trends and frame peaks 8.71 / 4.76 for
/// kp = 5000 / 10000, read there on a frequency grid, hence 2 %): k1 moves the body peak to
/// higher physical frequency, kp lowers both peaks.
#[test]
fn family_trends_of_model_md_7_5() {
    let base = [("kd", 20.0), ("kp", 7600.0), ("ka", 0.5)];
    let with = |name: &str, v: f64| {
        let mut p = params(&base);
        p.set(name, v, name).unwrap();
        p
    };
    let (_, w_soft, _) = peaks(&with("k1", 1.5e6));
    let (_, w_stiff, _) = peaks(&with("k1", 2.5e6));
    assert!(
        w_stiff > w_soft * 1.05,
        "body peak {w_soft} -> {w_stiff} rad/s"
    );
    let (body_lo, _, frame_lo) = peaks(&with("kp", 5000.0));
    let (body_hi, _, frame_hi) = peaks(&with("kp", 10000.0));
    assert!(body_hi < 0.5 * body_lo, "body {body_lo} -> {body_hi}");
    assert!(frame_hi < frame_lo, "frame {frame_lo} -> {frame_hi}");
    assert!((frame_lo - 8.71).abs() < 0.02 * 8.71, "{frame_lo}");
    assert!((frame_hi - 4.76).abs() < 0.02 * 4.76, "{frame_hi}");
}

/// Oracle: the fold geometry of the same branch continued from below both folds. A softening
/// spring (k3 < 0) bends the resonance left, so a start between the two folds lies on the
/// part that turns back at the right fold and leaves through the start of the range: that is
/// an error naming the range, not a curve silently truncated at its start.
#[test]
fn branch_leaving_through_the_start_is_an_error() {
    let p = params(&[("kd", 20.0), ("k3", -1e9)]);
    let (m, values) = linearized(&p);
    let co = ContinuationOptions::default();
    let full = continue_branch(m, &values, (0.2, 1.5), &hb(3), &co).unwrap();
    assert_eq!(full.folds.len(), 2, "folds {:?}", full.folds);
    let (right, left) = (full.folds[0].omega, full.folds[1].omega);
    assert!(left < 0.3 && 0.3 < right, "folds {:?}", full.folds);
    match continue_branch(m, &values, (0.3, 1.5), &hb(3), &co) {
        Err(Error::NoConvergence { omega, hint, .. }) => {
            assert_eq!(omega, 0.3);
            assert!(hint.contains("[0.3, 1.5]"), "{hint}");
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

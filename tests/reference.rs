//! The model against the independent double-precision reference values of MODEL.md §7.9.

use maglev_bif::analysis::orbit::{model_periods, trig_table};
use maglev_bif::analysis::period::detect_period;
use maglev_bif::model::{Params, Variant};

/// A normalised state (u, u', v, v').
type State = [f64; 4];

/// 64 stroboscopic states of the bundled linearised model after 1000 transient periods
/// from rest, 400 RK4 steps per forcing period (its scalar reference path).
fn strobe(kp: f64, f0: f64, kd: f64) -> Vec<State> {
    let mut p = Params::default();
    p.set("kp", kp, "kp").unwrap();
    p.set("F0", f0, "F0").unwrap();
    p.set("kd", kd, "kd").unwrap();
    let m = Variant::Linearized.model();
    let mut ev = m.evaluator(&p.values_for(m));
    let h = 2.0 * std::f64::consts::PI / ev.frequency() / 400.0;
    let mut samples = Vec::new();
    let (_, stop) = model_periods(
        &mut ev,
        &[0.0; 4],
        h,
        &trig_table(400, true),
        (0, 1000, 64),
        |_, _, x| samples.push([x[0], x[1], x[2], x[3]]),
    );
    assert_eq!(stop, None);
    samples
}

/// Asserts that every component of `got` rounds to the printed `want`: |got - want| is at
/// most half a unit (`unit`) of the last printed decimal. Our side is the same RK4 (h = T/400)
/// in f64, so the only difference left is MODEL.md's rounding.
fn assert_rounds_to(got: &State, want: [f64; 4], unit: f64) {
    for i in 0..4 {
        assert!(
            (got[i] - want[i]).abs() <= 0.5 * unit,
            "component {i}: got {} want {} (state {got:?})",
            got[i],
            want[i]
        );
    }
}

/// The period of stroboscopic states by `detect_period` (tolerance 1e-5, up to 16).
fn period_of(s: &[State]) -> Option<usize> {
    let flat: Vec<f64> = s.iter().flat_map(|x| x.iter().copied()).collect();
    detect_period(&flat, 4, 1e-5, 16)
}

/// Oracle: MODEL.md §7.9 (RK4 h = T/400 checked against adaptive 8th order there), to its
/// printed precision.
#[test]
fn stroboscopic_fixed_points_match_model_md() {
    let s = strobe(9000.0, 1.1e7, -0.9);
    assert_eq!(period_of(&s), Some(1));
    assert_rounds_to(&s[63], [16.8263, 2.9437, -18.5548, -0.4555], 1e-4);
    let s = strobe(12000.0, 1.1e7, -0.9);
    assert_eq!(period_of(&s), Some(1));
    assert_rounds_to(&s[63], [9.2533, 0.7634, -9.6425, 0.5834], 1e-4);
    let s = strobe(7600.0, 2e6, -0.9);
    assert_eq!(period_of(&s), Some(1));
    assert_rounds_to(&s[63], [6.23960, 1.90904, -6.44781, -1.06082], 1e-5);
}

/// Oracle: MODEL.md §7.9, the P2 alternation u_P = 27.0194 / 1.0384 at kp = 7640, to its
/// printed precision (half a unit of the 4th decimal).
#[test]
fn period_two_alternation_at_kp_7640() {
    let s = strobe(7640.0, 1.1e7, -0.9);
    assert_eq!(period_of(&s), Some(2));
    let (hi, lo) = if s[63][0] > s[62][0] {
        (s[63][0], s[62][0])
    } else {
        (s[62][0], s[63][0])
    };
    assert!((hi - 27.0194).abs() <= 0.5e-4, "high branch {hi}");
    assert!((lo - 1.0384).abs() <= 0.5e-4, "low branch {lo}");
}

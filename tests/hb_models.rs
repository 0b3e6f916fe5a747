//! Harmonic balance, continuation and Floquet multipliers on a model other than maglev (the
//! bundled forced Duffing oscillator x'' + delta x' + alpha x + beta x^3 = gamma cos(omega t))
//! against adaptive time integration, the classical first-harmonic amplitude equation and
//! the closed-form monodromy of a linear oscillator.

use crate::common::dopri5_amplitude;
use maglev_bif::analysis::continuation::{continue_branch, ContinuationOptions};
use maglev_bif::analysis::floquet::floquet_multipliers;
use maglev_bif::analysis::harmonic_balance::{solve_at, HbOptions, HbSolution};
use maglev_bif::model::{bundled, Model, Params, Variant};
use std::f64::consts::PI;

/// The Duffing model and its values for (delta, alpha, beta, gamma, omega).
fn duffing(set: [f64; 5]) -> (Model, Vec<f64>) {
    let m = bundled("duffing").unwrap();
    let names = ["delta", "alpha", "beta", "gamma", "omega"];
    let mut v = m.defaults();
    for (name, x) in names.iter().zip(set) {
        v[m.param_index(name).unwrap()] = x;
    }
    (m, v)
}

fn hb(harmonics: usize) -> HbOptions {
    HbOptions {
        harmonics,
        time_samples: 8 * harmonics + 8,
        ..HbOptions::default()
    }
}

/// Oracle: DOPRI5 steady states (rtol 1e-11) of the same model, from rest for the lower
/// branch and from the harmonic-balance state for the upper branch of the hysteresis
/// (hardening Duffing, delta 0.1, alpha 1, beta 0.2, gamma 0.5: the resonance bends right
/// and folds). The middle solution between the folds is Floquet-unstable, the outer two
/// stable, as the time integrations (which settle on them) confirm.
#[test]
fn duffing_hb_amplitude_matches_dopri5_steady_state_on_both_branches() {
    let (m, values) = duffing([0.1, 1.0, 0.2, 0.5, 1.0]);
    let co = ContinuationOptions::default();
    let b = continue_branch(&m, &values, (0.5, 2.5), &hb(7), &co).unwrap();
    assert_eq!(b.folds.len(), 2, "folds {:?}", b.folds);
    let (right, left) = (b.folds[0].omega, b.folds[1].omega);
    assert!(left < 1.3 && 1.3 < right, "folds {left} {right}");
    // The three solutions at omega = 1.3: Newton from the nearest branch point of each part.
    let near = |part: &[HbSolution]| {
        let s = part
            .iter()
            .min_by(|a, b| (a.omega - 1.3).abs().total_cmp(&(b.omega - 1.3).abs()))
            .unwrap();
        solve_at(&m, &values, 1.3, Some(&s.coeffs), &hb(7)).unwrap()
    };
    let (f1, f2) = (b.folds[0].index, b.folds[1].index);
    let upper = near(&b.points[..=f1]);
    let middle = near(&b.points[f1 + 1..=f2]);
    let lower = near(&b.points[f2 + 1..]);
    assert!(upper.amplitudes[0] > middle.amplitudes[0] + 0.3);
    assert!(middle.amplitudes[0] > lower.amplitudes[0] + 0.3);
    assert!(upper.stable && lower.stable && !middle.stable);
    assert!(middle.multiplier_max > 1.01, "{}", middle.multiplier_max);

    let mut at = values.clone();
    at[m.param_index("omega").unwrap()] = 1.3;
    let rk_upper = dopri5_amplitude(&m, &at, &upper.initial_state(), 150, 0);
    let rk_lower = dopri5_amplitude(&m, &at, &[0.0, 0.0], 150, 0);
    for (hb, rk) in [(&upper, rk_upper), (&lower, rk_lower)] {
        let a = hb.amplitudes[0];
        assert!((a - rk).abs() < 1e-6 * rk, "HB {a} vs DOPRI5 {rk}");
    }
    // Single-valued frequencies below and above the hysteresis.
    for om in [0.8, 2.2] {
        let s = solve_at(&m, &values, om, None, &hb(7)).unwrap();
        let mut at = values.clone();
        at[m.param_index("omega").unwrap()] = om;
        let rk = dopri5_amplitude(&m, &at, &[0.0, 0.0], 150, 0);
        let a = s.amplitudes[0];
        assert!(
            s.stable && (a - rk).abs() < 1e-6 * rk,
            "omega {om}: {a} vs {rk}"
        );
    }
}

/// Oracle: the classical first-harmonic balance of x'' + delta x' + alpha x + beta x^3 =
/// gamma cos(omega t) with x = A cos(omega t - phi): cos^3 = (3 cos + cos 3)/4 gives
/// [(alpha - omega^2 + 3/4 beta A^2)^2 + (delta omega)^2] A^2 = gamma^2 (Nayfeh and Mook,
/// Nonlinear Oscillations, §4.1). H = 1 is exactly that truncation (to Newton's tolerance,
/// here 1e-13);
/// for a weakly nonlinear case (beta A^2 ~ 0.003) H = 5 differs from it by the third
/// harmonic's feedback only, O(beta A^2 / 32) relative.
#[test]
fn duffing_first_harmonic_satisfies_the_classical_amplitude_equation() {
    let (delta, alpha, beta, gamma) = (0.2, 1.0, 0.01, 0.1);
    let (m, values) = duffing([delta, alpha, beta, gamma, 1.0]);
    let classical = |om: f64, a: f64| {
        let k = alpha - om * om + 0.75 * beta * a * a;
        ((k * k + (delta * om).powi(2)) * a * a).sqrt() - gamma
    };
    for j in 0..12 {
        let om = 0.5 + 1.5 * j as f64 / 11.0;
        let tight = HbOptions {
            tol: 1e-13,
            ..hb(1)
        };
        let h1 = solve_at(&m, &values, om, None, &tight).unwrap();
        let a1 = h1.amplitudes[0];
        let c = h1.state_coeffs(0);
        assert!((a1 - c[1].hypot(c[2])).abs() < 1e-12 && c[0].abs() < 1e-12);
        assert!(
            classical(om, a1).abs() < 1e-10 * gamma,
            "omega {om}: A {a1}"
        );
        let a5 = solve_at(&m, &values, om, None, &hb(5)).unwrap().amplitudes[0];
        assert!(
            (a5 - a1).abs() < 1e-3 * a1,
            "omega {om}: H5 {a5} vs H1 {a1}"
        );
    }
}

/// Oracle: for the linear oscillator x'' + 2 zeta w0 x' + w0^2 x = gamma cos(omega t) (Duffing
/// with beta = 0) the variational equation is Phi' = A Phi with the constant A = [[0, 1],
/// [-w0^2, -2 zeta w0]], so the monodromy is exp(A T), T = 2 pi / omega, on every orbit. A's
/// eigenvalues are -zeta w0 +- i w0 sqrt(1 - zeta^2), hence the multipliers
/// exp(-zeta w0 T) exp(+-i w0 sqrt(1 - zeta^2) T): both of modulus exp(-zeta w0 T), with
/// arguments +-w0 sqrt(1 - zeta^2) T (mod 2 pi), and product exp(-2 zeta w0 T) (Liouville).
#[test]
fn floquet_multipliers_of_damped_linear_oscillator_match_closed_form() {
    let (w0, zeta, omega) = (2.0f64, 0.1, 1.3);
    let (m, values) = duffing([2.0 * zeta * w0, w0 * w0, 0.0, 1.0, omega]);
    let t = 2.0 * PI / omega;
    let modulus = (-zeta * w0 * t).exp();
    let wd = w0 * (1.0 - zeta * zeta).sqrt() * t;
    let want_arg = (wd + PI).rem_euclid(2.0 * PI) - PI;
    let mut ev = m.evaluator(&values);
    let mu = floquet_multipliers(&mut ev, &[0.3, -1.0], 4000).unwrap();
    assert_eq!(mu.len(), 2);
    for z in &mu {
        assert!((z.norm() - modulus).abs() < 1e-10, "{z} vs {modulus}");
        assert!(
            (z.arg().abs() - want_arg.abs()).abs() < 1e-9,
            "{z} vs {want_arg}"
        );
    }
    assert!(((mu[0] * mu[1]).re - modulus * modulus).abs() < 1e-10);
    // The harmonic-balance solution carries the same multipliers and is stable.
    let s = solve_at(&m, &values, omega, None, &hb(3)).unwrap();
    assert!(s.stable && (s.multiplier_max - modulus).abs() < 1e-6 * modulus);
}

/// Oracle: DOPRI5 steady state of the full maglev model (inverse-square magnet, a
/// non-polynomial nonlinearity that AFT only approximates) at a small forcing (F0 = 2e4 N,
/// u ~ 0.06: the clamp and the rail stay far), MODEL.md §7.9's gains and Omega = 3.4. The
/// linearised model's amplitude differs from it by the magnet nonlinearity, which the
/// balance must resolve: its error is far below that difference.
#[test]
fn full_maglev_hb_matches_dopri5_at_small_forcing() {
    let mut p = Params::default();
    for (name, v) in [("F0", 2e4), ("kp", 7600.0), ("kd", -0.9), ("Omega", 3.4)] {
        p.set(name, v, name).unwrap();
    }
    let full = Variant::Full.model();
    let values = p.values_for(full);
    let s = solve_at(full, &values, 3.4, None, &hb(5)).unwrap();
    assert!(s.stable);
    let lin = Variant::Linearized.model();
    let l = solve_at(lin, &p.values_for(lin), 3.4, None, &hb(5)).unwrap();
    for state in [0, 2] {
        let rk = dopri5_amplitude(full, &values, &[0.0; 4], 150, state);
        let (a, al) = (s.amplitudes[state], l.amplitudes[state]);
        assert!(
            (a - rk).abs() < 1e-6 * rk,
            "state {state}: HB {a} vs DOPRI5 {rk}"
        );
        assert!((a - al).abs() > 100.0 * (a - rk).abs(), "{a} {al} {rk}");
    }
}

//! The Lyapunov spectrum of any model (`analysis::model_spectrum`, the tangent method with
//! the exact Jacobian) against published values for Lorenz and Rossler, the divergence of the
//! field, and the eigenvalues of a stable equilibrium; `lyapunov --model NAME --json`.

use crate::common::lyapunov_json;
use maglev_bif::analysis::model_spectrum::{model_spectrum, Averaging, ModelSpectrum};
use maglev_bif::analysis::stability::linearise;
use maglev_bif::model::bundled;

fn spectrum(name: &str, x0: &[f64], avg: Averaging) -> ModelSpectrum {
    let m = bundled(name).unwrap();
    model_spectrum(&m, &m.defaults(), x0, &avg).unwrap()
}

/// Oracle: published Lorenz exponents at sigma 10, rho 28, beta 8/3 (0.9056, 0, -14.5723:
/// A. Wolf, J. B. Swift, H. L. Swinney and J. A. Vastano, Determining Lyapunov exponents from
/// a time series, Physica D 16, 285 (1985)), and their sum, which is the divergence of the
/// field, the constant -(sigma + 1 + beta) (to 1e-6: RK4 at dt 0.002 is off by about 2e-7).
#[test]
fn lorenz_spectrum_matches_published_values_and_its_divergence() {
    let avg = Averaging::Time {
        dt: 0.002,
        transient: 100.0,
        t_final: 2000.0,
    };
    let s = spectrum("lorenz", &[1.0, 1.0, 1.0], avg);
    let l = &s.exponents;
    assert!((l[0] - 0.9056).abs() < 0.01, "{l:?}");
    assert!(l[1].abs() < 0.01, "{l:?}");
    assert!((l[2] - -14.572).abs() < 0.03, "{l:?}");
    let sum: f64 = l.iter().sum();
    assert!((sum - -(10.0 + 1.0 + 8.0 / 3.0)).abs() < 1e-6, "sum {sum}");
    assert!((s.kaplan_yorke - 2.062).abs() < 0.01, "{}", s.kaplan_yorke);
}

/// Oracle: the published largest Rossler exponent 0.0714 at a = b = 0.2, c = 5.7 (Wolf et
/// al. 1985, as above); the second is the flow direction's 0.
#[test]
fn rossler_largest_exponent_matches_published_value() {
    let avg = Averaging::Time {
        dt: 0.01,
        transient: 200.0,
        t_final: 10000.0,
    };
    let s = spectrum("rossler", &[1.0, 1.0, 1.0], avg);
    assert!((s.exponents[0] - 0.0714).abs() < 0.005, "{:?}", s.exponents);
    assert!(s.exponents[1].abs() < 0.005, "{:?}", s.exponents);
}

/// Oracle: near a stable equilibrium the exponents are the real parts of the Jacobian's
/// eigenvalues (the generic linearisation, a Schur decomposition): the 1-DOF EMS model from a
/// small offset of its rest state, SI time (the oscillating pair converges as about 9/T:
/// its plane is far from orthogonal in SI units).
#[test]
fn exponents_at_a_stable_equilibrium_are_the_eigenvalue_real_parts() {
    let m = bundled("ems_1dof").unwrap();
    let l = linearise(&m, &m.defaults()).unwrap();
    let mut x0 = l.equilibrium.clone();
    x0[0] += 1e-5;
    let avg = Averaging::Time {
        dt: 5e-4,
        transient: 0.0,
        t_final: 1000.0,
    };
    let s = model_spectrum(&m, &m.defaults(), &x0, &avg).unwrap();
    for (got, want) in s.exponents.iter().zip(&l.eigenvalues) {
        assert!(
            (got - want[0]).abs() < 0.01 + 2e-3 * want[0].abs(),
            "{got} vs {want:?}"
        );
    }
}

/// Oracle: for the forced Duffing oscillator the divergence of the field is the constant
/// -delta, so the exponents averaged over forcing periods sum to it.
#[test]
fn forced_exponents_sum_to_the_divergence() {
    let avg = Averaging::Periods {
        steps_per_period: 200,
        transient: 50,
        periods: 300,
    };
    let s = spectrum("duffing", &[1.0, 0.0], avg);
    let sum: f64 = s.exponents.iter().sum();
    assert!((sum - -0.3).abs() < 1e-6, "{sum}");
    assert!(
        s.exponents[0] > 0.05,
        "the chaotic double well: {:?}",
        s.exponents
    );
}

/// Oracle: the library (same settings) and the shape the issue asks for: the exponents as a
/// JSON list, settings named; bad input names the field.
#[test]
fn lyapunov_model_json_prints_the_exponents_as_a_list() {
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_maglev-bif"))
            .arg("lyapunov")
            .args(args)
            .output()
            .unwrap()
    };
    let j = lyapunov_json(&[
        "--model",
        "lorenz",
        "--t-final",
        "50",
        "--t-transient",
        "10",
        "--dt",
        "0.005",
        "--x0",
        "1,1,1",
    ]);
    let want = spectrum(
        "lorenz",
        &[1.0, 1.0, 1.0],
        Averaging::Time {
            dt: 0.005,
            transient: 10.0,
            t_final: 50.0,
        },
    );
    let got: Vec<f64> = j["exponents"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(got, want.exponents);
    assert_eq!(j["averaging"], "time");
    let out = run(&["--model", "lorenz", "--dt", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("dt"));
    let out = run(&["--model", "lorenz", "--x0", "1,2"]);
    assert_eq!(out.status.code(), Some(2));
}

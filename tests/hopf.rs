//! Equilibria, eigenvalues, Routh-Hurwitz and Hopf points of any model (the generic path of
//! `analysis::equilibrium`, `analysis::stability`, `analysis::hopf`) against closed forms
//! derived here, published values, and `stability --model NAME --json` for every bundled
//! model.

use crate::common::cli_json;
use crate::common::maglev_oracle::MU0;
use maglev_bif::analysis::equilibrium::{equilibrium, equilibrium_from};
use maglev_bif::analysis::hopf::{hopf, Hopf};
use maglev_bif::analysis::stability::linearise;
use maglev_bif::model::{bundled, Model, Params, Variant, BUNDLED};
use nalgebra::Complex;

fn with(m: &Model, set: &[(&str, f64)]) -> Vec<f64> {
    let mut v = m.defaults();
    for &(n, x) in set {
        v[m.param_index(n).unwrap()] = x;
    }
    v
}

fn hopf_of(m: &Model, v: &[f64], param: &str) -> Hopf {
    hopf(m, v, m.param_index(param).unwrap())
        .unwrap()
        .unwrap_or_else(|| panic!("{}: no Hopf point of {param}", m.name()))
}

/// Oracle: MODEL.md §7.1 / §7.9 (published, independent computation): kd_crit = -3.150358
/// A s/m and wH = 76.2599 rad/s for the default set, from the generic finder on both maglev
/// model files (the full magnet model has the same Jacobian at rest, MODEL.md §2.6); the
/// frequency is converted from model time with the model's time scale w0.
#[test]
fn generic_hopf_finder_gives_published_maglev_kd_crit_and_frequency() {
    for variant in [Variant::Linearized, Variant::Full] {
        let m = variant.model();
        let v = Params::default().values_for(m);
        let h = hopf_of(m, &v, "kd");
        assert!(
            (h.value - -3.150358).abs() < 5e-7,
            "{variant:?}: {}",
            h.value
        );
        let w = h.omega.unwrap();
        assert!((w - 76.2599).abs() < 5e-5, "{variant:?}: {w}");
        assert!(h.stable_above);
    }
}

/// Oracle: the characteristic polynomial of the 1-DOF EMS model derived by hand. States
/// (z, z', i); at the equilibrium (z0, 0, i0) with Km (i0/z0)^2 = m g, a = 2g/z0 and
/// b = 2g/i0, the Jacobian is [[0, 1, 0], [a, 0, -b], [kp/tau, kd/tau, -1/tau]], so
/// tau det(sI - J) = tau s^3 + s^2 + (b kd - a tau) s + (b kp - a). Routh-Hurwitz for a
/// cubic (all coefficients > 0, a1 a2 > a0 a3) gives stability iff kp > i0/z0 and
/// kd > tau kp; at kd = tau kp the roots are -1/tau and +-i sqrt(b kp - a).
#[test]
fn ems_1dof_hopf_point_and_polynomial_match_the_closed_form() {
    let m = bundled("ems_1dof").unwrap();
    for set in [
        vec![],
        vec![("kp", 9000.0), ("tau", 0.002)],
        vec![("kp", 4000.0), ("tau", 0.02), ("kd", 100.0), ("m", 300.0)],
    ] {
        let v = with(&m, &set);
        let p = |n: &str| v[m.param_index(n).unwrap()];
        let (g, z0, kp, kd, tau) = (p("g"), p("z0"), p("kp"), p("kd"), p("tau"));
        let km = MU0 * p("N") * p("N") * p("A") / 4.0;
        let i0 = z0 * (p("m") * g / km).sqrt();
        let (a, b) = (2.0 * g / z0, 2.0 * g / i0);
        let l = linearise(&m, &v).unwrap();
        let want = [1.0, 1.0 / tau, (b * kd - a * tau) / tau, (b * kp - a) / tau];
        for (got, w) in l.characteristic_polynomial.iter().zip(want) {
            assert!((got - w).abs() < 1e-9 * w.abs(), "{set:?}: {got} vs {w}");
        }
        for (got, w) in l.equilibrium.iter().zip([z0, 0.0, i0]) {
            assert!((got - w).abs() < 1e-12 * i0, "{set:?}: {got} vs {w}");
        }
        assert_eq!(l.stable, kd > tau * kp);
        let h = hopf_of(&m, &v, "kd");
        assert!(
            (h.value - tau * kp).abs() < 1e-9 * tau * kp,
            "{set:?}: {}",
            h.value
        );
        let w = (b * kp - a).sqrt();
        assert!((h.omega.unwrap() - w).abs() < 1e-9 * w, "{set:?}");
        assert!(h.stable_above);
        // Implicit differentiation of p(s) = 0 in kd at s = i w: ds/dkd = -(b/tau) s / p'(s).
        let s = Complex::new(0.0, w);
        let dp = s * s * 3.0 + s * (2.0 / tau) + (b * h.value - a * tau) / tau;
        let slope = (-(s * (b / tau)) / dp).re;
        let t = h.transversality.unwrap();
        assert!((t - slope).abs() < 1e-6 * slope.abs(), "{t} vs {slope}");
    }
}

/// Oracle: the Lorenz equilibria 0 and C+- = (+-sqrt(beta (rho - 1)), same, rho - 1), and
/// the Hopf point of C+- at rho_H = sigma (sigma + beta + 3) / (sigma - beta - 1) (24.7368 for
/// sigma 10, beta 8/3) with frequency sqrt(beta (sigma + rho_H)), from the characteristic
/// polynomial s^3 + (sigma + beta + 1) s^2 + beta (sigma + rho) s + 2 sigma beta (rho - 1)
/// of C+- (Lorenz 1963; Sparrow, The Lorenz Equations, 1982).
#[test]
fn lorenz_equilibria_and_hopf_point_match_the_closed_forms() {
    let m = bundled("lorenz").unwrap();
    for (sigma, beta, rho) in [(10.0, 8.0 / 3.0, 28.0), (16.0, 4.0, 45.0)] {
        let v = with(&m, &[("sigma", sigma), ("rho", rho), ("beta", beta)]);
        let c = (beta * (rho - 1.0)).sqrt();
        let mut ev = m.evaluator(&v);
        let at = |s: Vec<f64>, ev: &mut _| equilibrium_from(ev, s).unwrap().state;
        let cases = [
            (equilibrium(&mut ev).unwrap().state, [c, c, rho - 1.0]),
            (at(vec![0.3, -0.2, 0.5], &mut ev), [0.0, 0.0, 0.0]),
            (
                at(vec![-c + 1.0, -c - 0.5, rho], &mut ev),
                [-c, -c, rho - 1.0],
            ),
        ];
        for (got, want) in cases {
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-12 * rho, "{got:?} vs {want:?}");
            }
        }
        let l = linearise(&m, &v).unwrap();
        let want = [
            1.0,
            sigma + beta + 1.0,
            beta * (sigma + rho),
            2.0 * sigma * beta * (rho - 1.0),
        ];
        for (g, w) in l.characteristic_polynomial.iter().zip(want) {
            assert!((g - w).abs() < 1e-10 * w, "{g} vs {w}");
        }
        let rho_h = sigma * (sigma + beta + 3.0) / (sigma - beta - 1.0);
        let h = hopf_of(&m, &v, "rho");
        assert!(
            (h.value - rho_h).abs() < 1e-9 * rho_h,
            "{} vs {rho_h}",
            h.value
        );
        let w = (beta * (sigma + rho_h)).sqrt();
        assert!((h.omega.unwrap() - w).abs() < 1e-9 * w);
        assert!(!h.stable_above);
    }
    let v = with(&m, &[("rho", 28.0)]);
    assert!((hopf_of(&m, &v, "rho").value - 24.7368).abs() < 5e-5);
}

/// Oracle: for every bundled model at its defaults, the eigenvalues (Schur) are roots of the
/// characteristic polynomial (Hessenberg, a separate computation), the Routh-Hurwitz verdict
/// agrees with their real parts, and the unforced residual at the equilibrium vanishes.
#[test]
fn every_bundled_model_has_a_consistent_linearisation() {
    for (name, _) in BUNDLED {
        let m = bundled(name).unwrap();
        let v = m.defaults();
        let l = linearise(&m, &v).unwrap();
        let mut ev = m.evaluator(&v);
        let mut f = vec![0.0; m.n_states()];
        ev.deriv_table(0.0, &l.equilibrium, [0.0, 0.0], &mut f);
        assert!(f.iter().all(|x| x.abs() < 1e-9), "{name}: residual {f:?}");
        let scale: f64 = l
            .eigenvalues
            .iter()
            .map(|z| z[0].hypot(z[1]))
            .fold(0.0, f64::max);
        for z in &l.eigenvalues {
            let s = Complex::new(z[0], z[1]);
            let n = l.characteristic_polynomial.len() - 1;
            let terms: Vec<Complex<f64>> = l
                .characteristic_polynomial
                .iter()
                .enumerate()
                .map(|(i, a)| s.powi((n - i) as i32) * *a)
                .collect();
            let size: f64 = terms.iter().map(|t| t.norm()).sum();
            let sum: Complex<f64> = terms.iter().sum();
            assert!(sum.norm() < 1e-9 * size, "{name}: p({s}) = {sum}");
        }
        if l.max_real.abs() > 1e-9 * scale {
            assert_eq!(l.stable, l.max_real < 0.0, "{name}");
        }
    }
}

/// Oracle: the command line agrees with the library (the same default Hopf parameters the
/// help text names) and the maglev JSON keeps its published keys and values.
#[test]
fn stability_json_works_for_every_bundled_model() {
    let legacy = cli_json(&["stability", "--json"]);
    assert!((legacy["kd_crit"].as_f64().unwrap() - -3.150358).abs() < 5e-7);
    assert!((legacy["hopf_omega"].as_f64().unwrap() - 76.2599).abs() < 5e-5);
    for key in [
        "a",
        "hurwitz",
        "eigenvalues",
        "stable",
        "failing",
        "kp_min",
        "ka_min",
        "transversality",
    ] {
        assert!(legacy.get(key).is_some(), "missing {key}");
    }
    let defaults = [
        ("maglev_linearized", "kd"),
        ("maglev_full", "kd"),
        ("ems_1dof", "kd"),
        ("lorenz", "rho"),
        ("rossler", "a"),
        ("duffing", "delta"),
        ("van_der_pol", "mu"),
    ];
    assert_eq!(defaults.len(), BUNDLED.len());
    for (name, param) in defaults {
        let j = cli_json(&["stability", "--model", name, "--json"]);
        let m = bundled(name).unwrap();
        let l = linearise(&m, &m.defaults()).unwrap();
        assert_eq!(j["model"], name);
        assert_eq!(j["stable"], l.stable, "{name}");
        assert_eq!(j["equilibrium"].as_object().unwrap().len(), m.n_states());
        let h = hopf_of(&m, &m.defaults(), param);
        assert_eq!(j["hopf"]["param"], param, "{name}");
        assert_eq!(j["hopf"]["value"].as_f64().unwrap(), h.value, "{name}");
    }
    // rho_H(sigma) = 20 has no real root for beta = 8/3: no Hopf point, and a note says so.
    let j = cli_json(&[
        "stability",
        "--model",
        "lorenz",
        "--set",
        "rho=20",
        "--hopf",
        "sigma",
        "--json",
    ]);
    assert_eq!(j["params"]["rho"], 20.0);
    assert!(j["hopf"].is_null());
    assert!(j["hopf_note"].as_str().unwrap().contains("sigma"), "{j}");
}

//! Lyapunov exponents and spectra (CPU, f64) against independent oracles: equilibrium
//! eigenvalues, the divergence of the field, Floquet multipliers, MODEL.md §7.3-7.9.

use crate::common::maglev_oracle::{Derived, Maglev, State};
use crate::common::{
    assert_windows_match_oracle, bounded, exact_linear_exponent, lyapunov_spec, params,
    two_trajectory_exponent, window_starts, KD_CRIT,
};
use maglev_bif::analysis::lyapunov::{
    largest_lyapunov, largest_lyapunov_every, Class, Lyapunov, LyapunovSpec,
};
use maglev_bif::analysis::spectrum::lyapunov_spectrum;
use maglev_bif::model::{Model, Params, Stop, Variant};
use nalgebra::{Complex, Matrix4};

/// `lyapunov_spec` comparing up to 64 periods.
fn spec(steps_per_period: u32, transient_periods: u32, samples: u32) -> LyapunovSpec {
    LyapunovSpec {
        max_period: 64,
        ..lyapunov_spec(steps_per_period, transient_periods, samples)
    }
}

/// The bundled model file of `variant` and the values of `p` for it.
fn model(variant: Variant, p: &Params) -> (&'static Model, Vec<f64>) {
    let m = variant.model();
    (m, p.values_for(m))
}

/// `bounded` of the CPU exponent of `variant` at `p` from `s0`.
fn cpu_bounded(p: &Params, variant: Variant, s0: State, spec: &LyapunovSpec) -> (f64, f64, Class) {
    let (m, v) = model(variant, p);
    bounded(&largest_lyapunov(m, &v, s0.as_slice(), 0.0, spec).unwrap())
}

/// Largest real part (1/s) of the eigenvalues of the dimensional equilibrium Jacobian A of
/// MODEL.md §5 (x1 = x, x2 = x', x3 = y, x4 = y'), computed here with nalgebra from the
/// hand-written oracle's derived quantities.
fn max_real_eigenvalue_si(p: &Params) -> f64 {
    let d = Derived::new(p);
    let (me, de, ke) = (d.me, d.de, d.ke);
    let (k1, c, m2) = (
        p.get("k1").unwrap(),
        p.get("c").unwrap(),
        p.get("m2").unwrap(),
    );
    let s = (me + m2) / (me * m2);
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 1.0, 0.0, 0.0,
        -ke / me, -de / me, k1 / me, c / me,
        0.0, 0.0, 0.0, 1.0,
        ke / me, de / me, -k1 * s, -c * s,
    );
    a.complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Oracle: with k3 = 0 the tangent dynamics is the equilibrium linearisation for any forcing,
/// so the largest exponent is the largest real part of the eigenvalues of MODEL.md §5's A
/// (nalgebra, here), and MODEL.md §7.1 prints it for the default set: -1.19687 1/s; per unit
/// tau it is that over MODEL.md's w0. The full model at rest (F0 = 0) has the same
/// linearisation.
#[test]
fn linear_case_exponent_equals_largest_eigenvalue_real_part() {
    let p = params(&[("k3", 0.0)]);
    let want = max_real_eigenvalue_si(&p);
    assert!((want + 1.19687).abs() < 1e-5, "eigenvalue oracle {want}");
    let sp = spec(100, 500, 16000);
    let (lle, per_s, class) = cpu_bounded(&p, Variant::Linearized, State::zeros(), &sp);
    assert!(
        (per_s - want).abs() < 1e-3 * want.abs(),
        "{per_s} vs {want}"
    );
    // Per unit tau: the eigenvalue over w0 = sqrt(k1/m1) = 18.25742 1/s (MODEL.md §3, §6).
    assert!(
        (lle - want / 18.25742).abs() < 1e-3 * want.abs() / 18.25742,
        "{lle}"
    );
    assert_eq!(class, Class::Period(1));

    let p = params(&[("F0", 0.0)]);
    let want = max_real_eigenvalue_si(&p);
    let (_, per_s, _) = cpu_bounded(&p, Variant::Full, State::zeros(), &sp);
    assert!(
        (per_s - want).abs() < 1e-3 * want.abs(),
        "full: {per_s} vs {want}"
    );
}

/// Oracle: the exact RK4 period map of the linear case (`exact_linear_exponent`, from
/// MODEL.md §3 written out in the tests; no tangent code). At rest with F0 = 0 every step sees
/// the equilibrium Jacobian, so the tangent grows exactly as that map's powers: growing
/// (kd = kd_crit - 0.5, 200 periods of growth) and decaying (default kd), both models (the
/// full one has the same Jacobian at rest), renormalised every period and every 7th. The
/// windows are short (40 + 200 periods) so that the oscillating part of a single vector's
/// growth (both pairs complex) stays visible: a period counted twice or lost at either end
/// (as when one renormalisation in ten is skipped) moves the exponent by about 2 %, against
/// 1e-9 allowed (rounding; both models' Jacobians are exact).
#[test]
fn linear_tangent_growth_equals_the_exact_rk4_period_map() {
    for kd in [KD_CRIT - 0.5, -0.9] {
        let p = params(&[("F0", 0.0), ("kd", kd)]);
        let want = exact_linear_exponent(&p, 100, 40, 200);
        assert_eq!(want > 0.0, kd < KD_CRIT, "kd {kd}: {want}");
        for variant in [Variant::Linearized, Variant::Full] {
            let (m, v) = model(variant, &p);
            let tol = 1e-9;
            for interval in [1, 7] {
                let r =
                    largest_lyapunov_every(m, &v, &[0.0; 4], 0.0, &spec(100, 40, 200), interval)
                        .unwrap();
                let Lyapunov::Bounded(r) = r else {
                    panic!("{r:?}")
                };
                assert!(
                    (r.lle - want).abs() < tol * want.abs(),
                    "kd {kd} {variant:?} every {interval}: {} vs {want}",
                    r.lle
                );
            }
        }
    }
}

/// Oracle: the same exponent cut into other pieces. The log-growth over a window telescopes,
/// so renormalising the tangent every 10th period (or every 7th, which does not divide the
/// window) instead of every period must give the same chaotic exponent (kp = 4500, MODEL.md
/// §7.3, over 2000 periods) to rounding, far inside its 15 % window-to-window scatter.
#[test]
fn renormalisation_interval_does_not_change_a_chaotic_exponent() {
    let p = params(&[("kp", 4500.0)]);
    let (m, v) = model(Variant::Linearized, &p);
    let sp = spec(200, 200, 2000);
    let lle = |interval| match largest_lyapunov_every(m, &v, &[0.0; 4], 0.0, &sp, interval) {
        Ok(Lyapunov::Bounded(r)) => r.lle,
        other => panic!("{other:?}"),
    };
    let every = lle(1);
    assert!((0.04..=0.09).contains(&every), "{every}");
    for interval in [7, 10] {
        let other = lle(interval);
        assert!(
            (other - every).abs() < 1e-9 * every,
            "every {interval}: {other} vs {every}"
        );
    }
}

/// Oracle: MODEL.md §7's two-trajectory estimate (`two_trajectory_exponent`: the one-period
/// map only, no tangent or Jacobian code) on the same windows. Chaotic exponents scatter by
/// ~15 % between 300-period windows, so the claim is paired: over six consecutive windows at
/// each chaotic point (kp = 4500 and 7590, MODEL.md §7.3/§7.4) the mean of the per-window
/// differences lies within four standard errors of their spread plus 1e-5 of the exponent
/// (the companion's finite 1e-7 separation), and that band is below 0.1 % of the mean
/// exponent (measured: 7e-5 and 3e-5), so a 1 % bias in the exponent fails.
#[test]
fn chaotic_exponents_match_the_two_trajectory_estimate_window_by_window() {
    for kp in [4500.0, 7590.0] {
        let p = params(&[("kp", kp)]);
        let m = Maglev::new(Variant::Linearized, &p);
        let starts = window_starts(&m, 200, 500, 300, 6);
        let (mut tangent, mut diff) = (Vec::new(), Vec::new());
        for s0 in starts {
            let (lle, _, _) = cpu_bounded(&p, Variant::Linearized, s0, &spec(200, 0, 300));
            let two = two_trajectory_exponent(&m, s0, 200, 300);
            tangent.push(lle);
            diff.push(lle - two);
        }
        assert_windows_match_oracle(kp, &tangent, &diff);
    }
}

/// Oracle: the sum of all exponents is the mean divergence of the field, for the linearised
/// model a constant. From MODEL.md §3: u'' = (... - dl u' + ze v' ...)/gam and
/// v'' = -u'' - (ze v' + ...)/mu, so tr J = -dl/gam - ze/gam - ze/mu. Checked at a chaotic
/// point, where the Jacobian changes along the orbit but its trace does not. The
/// Kaplan-Yorke dimension follows its definition from those exponents.
#[test]
fn spectrum_sum_equals_the_divergence_of_the_field() {
    let p = params(&[("kp", 4500.0)]);
    let c = Maglev::new(Variant::Linearized, &p).c;
    let div = -(c.dl + c.ze) / c.gam - c.ze / c.mu;
    let (model, v) = model(Variant::Linearized, &p);
    let mut jac = [0.0; 16];
    model
        .evaluator(&v)
        .jacobian(0.3, &[6.2, 1.9, -6.4, -1.1], &mut jac);
    let trace = jac[0] + jac[5] + jac[10] + jac[15];
    assert!((div - trace).abs() < 1e-12 * div.abs(), "{trace} vs {div}");
    let s = lyapunov_spectrum(model, &v, &[0.0; 4], 0.0, &spec(400, 200, 500)).unwrap();
    let sum: f64 = s.exponents.iter().sum();
    assert!((sum - div).abs() < 1e-4 * div.abs(), "sum {sum} vs {div}");
    assert!(s.exponents.windows(2).all(|w| w[0] >= w[1]));
    assert_eq!(s.class, Class::Chaotic);
    let ky = kaplan_yorke_by_definition(&s.exponents);
    assert!(
        (s.kaplan_yorke - ky).abs() < 1e-12,
        "{} vs {ky}",
        s.kaplan_yorke
    );
    // l_1 > 0 and a negative sum (the divergence) bound it: 1 < D < 4.
    assert!(
        s.exponents[0] > 0.0 && ky > 1.0 && ky < 4.0,
        "{ky} {:?}",
        s.exponents
    );
}

/// The Kaplan-Yorke dimension from its definition (Kaplan and Yorke 1979), written out here:
/// j + (l_1 + ... + l_j) / |l_(j+1)| for the largest j whose partial sum is not negative
/// (0 when l_1 < 0, the dimension n when every partial sum is non-negative).
fn kaplan_yorke_by_definition(sorted: &[f64]) -> f64 {
    let mut sum = 0.0;
    for (j, l) in sorted.iter().enumerate() {
        if sum + l < 0.0 {
            return j as f64 + sum / l.abs();
        }
        sum += l;
    }
    sorted.len() as f64
}

/// Oracle: at the P1 point kp = 12000 (MODEL.md §7.9) the exponents are log|rho_i| / T of
/// the Floquet multipliers rho_i, here the eigenvalues of a monodromy matrix from central
/// differences of the hand-written oracle's one-period map `Maglev::advance_period` (no
/// tangent code involved).
#[test]
fn p1_exponents_equal_log_floquet_multipliers_over_the_period() {
    let p = params(&[("kp", 12000.0)]);
    let m = Maglev::new(Variant::Linearized, &p);
    let mut x = State::zeros();
    for _ in 0..1000 {
        x = m.advance_period(&x, 400).unwrap();
    }
    let fixed = m.advance_period(&x, 400).unwrap();
    assert!(
        (fixed - x).amax() < 1e-9 * x.amax(),
        "not at the fixed point"
    );
    let mut mono = Matrix4::zeros();
    for k in 0..4 {
        let d = 1e-6 * (1.0 + x[k].abs());
        let (mut xp, mut xm) = (x, x);
        xp[k] += d;
        xm[k] -= d;
        let col =
            (m.advance_period(&xp, 400).unwrap() - m.advance_period(&xm, 400).unwrap()) / (2.0 * d);
        mono.set_column(k, &col);
    }
    let period = m.c.period();
    let mut floquet: Vec<f64> = mono
        .complex_eigenvalues()
        .iter()
        .map(|r: &Complex<f64>| r.norm().ln() / period)
        .collect();
    floquet.sort_by(|a, b| b.total_cmp(a));

    // Both multiplier pairs are complex: a single tangent vector's log-growth carries a
    // bounded oscillating term, so the window must be long for 1e-3; the area spanned by
    // two vectors grows exactly like |rho|^2, so pair sums of the spectrum are sharp.
    let sp = spec(400, 1000, 12000);
    let (lle, _, class) = cpu_bounded(&p, Variant::Linearized, State::zeros(), &sp);
    assert_eq!(class, Class::Period(1));
    assert!(lle < 0.0);
    assert!(
        (lle - floquet[0]).abs() < 1e-3 * floquet[0].abs(),
        "{lle} vs {floquet:?}"
    );
    let (model, v) = model(Variant::Linearized, &p);
    let s = lyapunov_spectrum(model, &v, &[0.0; 4], 0.0, &spec(400, 1000, 2000)).unwrap();
    let e = s.exponents;
    for (got, want) in e.iter().zip(&floquet) {
        assert!(
            (got - want).abs() < 1e-2 * want.abs(),
            "{e:?} vs {floquet:?}"
        );
    }
    for pair in [0, 2] {
        let (got, want) = (e[pair] + e[pair + 1], floquet[pair] + floquet[pair + 1]);
        assert!(
            (got - want).abs() < 1e-6 * want.abs(),
            "pair {pair}: {e:?} vs {floquet:?}"
        );
    }
    assert_eq!(s.kaplan_yorke, 0.0);
}

/// Oracle: MODEL.md §7.3/§7.4 (independent two-trajectory LLE): kp = 4500 chaotic with LLE
/// +0.04..+0.09, kp = 7590 chaotic and clearly positive (+0.002..+0.024 over 300 periods),
/// kp = 7640 period 2 (§7.9). Bands, not digits: chaotic exponents converge slowly.
#[test]
fn chaotic_points_are_positive_and_kp_7640_is_period_two() {
    let (lle, per_s, class) = cpu_bounded(
        &params(&[("kp", 4500.0)]),
        Variant::Linearized,
        State::zeros(),
        &spec(400, 500, 1000),
    );
    assert_eq!(class, Class::Chaotic);
    assert!((0.04..=0.09).contains(&lle), "kp 4500: {lle}");
    assert!(per_s > 0.0);
    let (lle, _, class) = cpu_bounded(
        &params(&[("kp", 7590.0)]),
        Variant::Linearized,
        State::zeros(),
        &spec(400, 500, 2000),
    );
    assert_eq!(class, Class::Chaotic);
    assert!((0.005..=0.04).contains(&lle), "kp 7590: {lle}");
    let (lle, _, class) = cpu_bounded(
        &params(&[("kp", 7640.0)]),
        Variant::Linearized,
        State::zeros(),
        &spec(400, 1000, 300),
    );
    assert_eq!(class, Class::Period(2));
    assert!(lle < -1e-3, "kp 7640: {lle}");
}

/// Oracle: MODEL.md §7.3 (kp <= 3750 diverges; kp = 3000 is below the a4 > 0 bound 3005.89)
/// and §7.6 (the full model at F0 = 200 kN reaches the rail).
#[test]
fn divergent_and_rail_touching_instances_report_their_status() {
    let p = params(&[("kp", 3000.0)]);
    let (m, v) = model(Variant::Linearized, &p);
    let sp = spec(400, 100, 100);
    let r = largest_lyapunov(m, &v, &[0.0; 4], 0.0, &sp).unwrap();
    assert!(
        matches!(
            r,
            Lyapunov::Stopped {
                stop: Stop::Diverged,
                ..
            }
        ),
        "{r:?}"
    );
    assert_eq!(r.class(), Class::Diverged);
    let e = lyapunov_spectrum(m, &v, &[0.0; 4], 0.0, &sp).unwrap_err();
    assert!(matches!(e, maglev_bif::Error::Trajectory { .. }), "{e:?}");

    let p = params(&[("F0", 2e5)]);
    let (m, v) = model(Variant::Full, &p);
    let r = largest_lyapunov(m, &v, &[0.0; 4], 0.0, &sp).unwrap();
    assert_eq!(r.class(), Class::Contact, "{r:?}");
}

/// Oracle: MODEL.md §7.3 (kp = 4500 bounded and chaotic, kp = 3000 divergent), the divergence
/// of the field (the trace of MODEL.md §3's Jacobian, written out in tests/common/mod.rs), w0 =
/// sqrt(k1/m1) = 18.25742 1/s (§6), the Kaplan-Yorke definition, and the command's stated
/// ranges: `maglev-bif lyapunov --json` reports four sorted exponents whose sum is the
/// divergence, per second as well, the class and the dimension; a divergent point is a
/// trajectory error and a bad flag is named.
#[test]
fn lyapunov_command_reports_the_spectrum_and_names_bad_flags() {
    use clap::Parser;
    use maglev_bif::cli::{run, Cli};
    crate::common::gpu();
    let v = crate::common::lyapunov_json(&[
        "--set",
        "kp=4500",
        "--periods",
        "300",
        "--transient",
        "50",
    ]);
    let list = |key: &str| -> Vec<f64> {
        let a = v[key].as_array().unwrap_or_else(|| panic!("{key}: {v}"));
        a.iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let (e, per_s) = (list("exponents"), list("exponents_per_s"));
    assert_eq!(e.len(), 4, "{v}");
    assert!(e.windows(2).all(|w| w[0] >= w[1]), "{e:?}");
    let div = crate::common::linear_system(&params(&[("kp", 4500.0)]))
        .0
        .trace();
    let sum: f64 = e.iter().sum();
    assert!((sum - div).abs() < 1e-4 * div.abs(), "sum {sum} vs {div}");
    for (a, b) in e.iter().zip(&per_s) {
        assert!((a * 18.25742 - b).abs() < 1e-6 * b.abs(), "{a} vs {b} 1/s");
    }
    assert_eq!(v["class"], "chaotic", "{v}");
    let ky = v["kaplan_yorke"].as_f64().unwrap();
    assert!((ky - kaplan_yorke_by_definition(&e)).abs() < 1e-12, "{v}");
    assert_eq!(v["periods"], 300);

    let cli = |args: &[&str]| {
        let mut all = vec!["maglev-bif", "lyapunov"];
        all.extend(args);
        Cli::try_parse_from(all).unwrap()
    };
    let e = run(cli(&["--set", "kp=3000", "--periods", "50"])).unwrap_err();
    assert!(matches!(e, maglev_bif::Error::Trajectory { .. }), "{e}");
    let e = run(cli(&["--periods", "0"])).unwrap_err().to_string();
    assert!(e.contains("--periods"), "{e}");
    let e = run(cli(&["--steps-per-period", "4"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("--steps-per-period"), "{e}");
    let e = run(cli(&["--model", "full", "--set", "ka=-0.1"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("params.ka"), "{e}");
}

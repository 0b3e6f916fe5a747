//! The maglev stability report (MODEL.md §5), computed by the generic path (Newton, exact
//! Jacobian, Hessenberg characteristic polynomial, Hopf finder), against the published values
//! of MODEL.md §7.1, closed forms and the normalised Jacobian written out in tests/common/mod.rs.

use crate::common::maglev_oracle::Derived;
use crate::common::scenes::column;
use crate::common::{linear_system, params};
use maglev_bif::analysis::stability::{
    analyze, coefficients, hurwitz, kd_crit, max_real_eigenvalue, StabilityReport,
};
use maglev_bif::model::{param_index, Params};
use maglev_bif::Error;
use nalgebra::Complex;

fn report(pairs: &[(&str, f64)]) -> StabilityReport {
    analyze(&params(pairs)).unwrap()
}

/// Largest eigenvalue modulus, the scale for "numerically zero" real parts.
fn scale(r: &StabilityReport) -> f64 {
    r.eigenvalues
        .iter()
        .map(|z| z[0].hypot(z[1]))
        .fold(0.0, f64::max)
}

/// Deterministic xorshift64 in [0, 1).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Oracle: MODEL.md §7.1 / §7.9 (published, independent computation): kd_crit = -3.150358,
/// wH = 76.2599 rad/s, d(Re lambda)/d(kd) = -0.620; and the transversality from implicit
/// differentiation of p(lambda) = 0, d lambda/d kd = -ki lambda (m2 lambda^2 + c lambda + k1)
/// / p'(lambda) at lambda = i wH (closed form, no finite differences).
#[test]
fn kd_crit_hopf_frequency_and_transversality_match_published() {
    let p = Params::default();
    let r = analyze(&p).unwrap();
    let k = r.kd_crit.unwrap();
    assert!((k - -3.150358).abs() < 5e-7, "kd_crit {k}");
    let alone = kd_crit(&p).unwrap();
    assert!((alone - -3.150358).abs() < 5e-7, "kd_crit() {alone}");
    let w = r.hopf_omega.unwrap();
    assert!((w - 76.2599).abs() < 5e-5, "hopf omega {w}");
    let t = r.transversality.unwrap();
    assert!((t - -0.620).abs() < 5e-4, "transversality {t}");

    let d = Derived::new(&p.with(param_index("kd").unwrap(), k));
    let (m2, k1, c) = (
        p.get("m2").unwrap(),
        p.get("k1").unwrap(),
        p.get("c").unwrap(),
    );
    let a = coefficients(&p.with(param_index("kd").unwrap(), k));
    let lam = Complex::new(0.0, w);
    let dp = lam.powi(3) * (4.0 * a[0]) + lam.powi(2) * (3.0 * a[1]) + lam * (2.0 * a[2]) + a[3];
    let dlam = -(lam * (lam * lam * m2 + lam * c + k1)) * d.ki / dp;
    assert!(
        (t - dlam.re).abs() < 1e-6 * dlam.re.abs(),
        "FD {t} vs exact {}",
        dlam.re
    );
}

/// Oracle: MODEL.md §7.1 (published): a-coefficients, D3 and eigenvalues at kd = -0.9,
/// kp_min = i0/c0 = 3005.89 A/m.
#[test]
fn coefficients_and_eigenvalues_match_section_7_1() {
    let r = analyze(&Params::default()).unwrap();
    let want = [3.78979e8, 1.96449e9, 2.23756e12, 5.36235e12, 1.79920e14];
    for (got, want) in r.a.iter().zip(want) {
        assert!((got - want).abs() < 1e-5 * want, "a: {got} vs {want}");
    }
    assert!((r.hurwitz[2] - 1.198e34).abs() < 1e-3 * 1.198e34);
    let want = [
        [-1.19687, 8.95529],
        [-1.19687, -8.95529],
        [-1.39494, 76.2492],
        [-1.39494, -76.2492],
    ];
    for (got, want) in r.eigenvalues.iter().zip(want) {
        assert!(
            (got[0] - want[0]).abs() < 1e-5 && (got[1] - want[1]).abs() < 1e-4,
            "eigenvalue {got:?} vs {want:?}"
        );
    }
    assert!(r.stable && !r.inverted && r.failing.is_none());
    assert_eq!(r.max_real, r.eigenvalues[0][0]);
    assert!((r.kp_min - 3005.89).abs() < 0.005);
}

/// Oracle: the Jacobian of the normalised linear model written out from MODEL.md in
/// `common::linear_system` (not the crate's model) scaled by w0, and the characteristic
/// polynomial (seed eq. 23), which must vanish at every eigenvalue.
#[test]
fn eigenvalues_agree_with_normalised_jacobian_and_polynomial() {
    let sets: [&[(&str, f64)]; 4] = [
        &[],
        &[("kp", 2000.0)],
        &[("kd", 20.0), ("ka", 0.0), ("c", 1e4)],
        &[("kp", 1000.0), ("kd", -100.0), ("ka", -3.0)],
    ];
    for set in sets {
        let p = params(set);
        let r = analyze(&p).unwrap();
        let w0 = Derived::new(&p).w0;
        let jn = linear_system(&p).0;
        let mut en: Vec<[f64; 2]> = jn
            .complex_eigenvalues()
            .iter()
            .map(|z| [z.re * w0, z.im * w0])
            .collect();
        en.sort_by(|x, y| y[0].total_cmp(&x[0]).then(y[1].total_cmp(&x[1])));
        let s = scale(&r);
        for (a, b) in r.eigenvalues.iter().zip(&en) {
            assert!(
                (a[0] - b[0]).abs() < 1e-9 * s && (a[1] - b[1]).abs() < 1e-9 * s,
                "{set:?}: {a:?} vs {b:?}"
            );
        }
        for z in &r.eigenvalues {
            let lam = Complex::new(z[0], z[1]);
            let terms: Vec<Complex<f64>> =
                (0..5).map(|i| lam.powi(4 - i as i32) * r.a[i]).collect();
            let size: f64 = terms.iter().map(|t| t.norm()).sum();
            let sum: Complex<f64> = terms.iter().sum();
            assert!(sum.norm() < 1e-10 * size, "{set:?}: p({lam}) = {sum}");
        }
    }
}

/// Oracle: MODEL.md §7.1 table (published) of kd_crit versus c, and the small-c closed form
/// of MODEL.md §5, De_crit ~ c (-B + sqrt(B^2 - 4 k1^2 m2^4 Ke^2)) / (2 k1^2 m2^2), which
/// MODEL.md evaluates to -3.1537 at the default c and which becomes exact as c -> 0.
#[test]
fn kd_crit_versus_c_matches_table_and_small_c_limit() {
    for (c, want) in [
        (1e3, -0.05256),
        (1e4, -0.52560),
        (3e4, -1.57643),
        (1e5, -5.24071),
    ] {
        let k = report(&[("c", c)]).kd_crit.unwrap();
        assert!((k - want).abs() < 6e-6, "c = {c}: kd_crit {k} vs {want}");
    }
    let small_c = |c: f64| {
        let p = params(&[("c", c)]);
        let d = Derived::new(&p);
        let (m2, k1) = (p.get("m2").unwrap(), p.get("k1").unwrap());
        let b = (k1 * (d.me + m2) - m2 * d.ke).powi(2) + 2.0 * k1 * m2 * m2 * d.ke;
        let disc = b * b - 4.0 * k1 * k1 * m2.powi(4) * d.ke * d.ke;
        c * (-b + disc.sqrt()) / (2.0 * k1 * k1 * m2 * m2) / d.ki
    };
    assert!((small_c(6e4) - -3.1537).abs() < 5e-5);
    let k = report(&[("c", 10.0)]).kd_crit.unwrap();
    assert!(
        (k - small_c(10.0)).abs() < 1e-4 * k.abs(),
        "{k} vs {}",
        small_c(10.0)
    );
}

/// Oracle: MODEL.md §5 (D3 = k1^2 m2^2 De^2 for c = 0, critical kd = 0 exactly) and §7.1
/// (published max Re: kd = -0.5 -> +0.310, kd = 0 -> 0 with both pairs imaginary,
/// kd = +0.5 -> -9.9e-5).
#[test]
fn undamped_secondary_gives_kd_crit_zero() {
    let r = report(&[("c", 0.0), ("kd", 0.0)]);
    assert_eq!(r.kd_crit, Some(0.0));
    assert_eq!(r.hopf_omega, None);
    let s = scale(&r);
    assert!(r
        .eigenvalues
        .iter()
        .all(|z| z[0].abs() < 1e-12 * s && z[1] != 0.0));
    assert!(!r.stable);
    let r = report(&[("c", 0.0), ("kd", -0.5)]);
    assert!((r.max_real - 0.310).abs() < 5e-4, "{}", r.max_real);
    assert!(!r.stable && r.failing.as_deref().unwrap().starts_with("a1 <= 0"));
    let r = report(&[("c", 0.0), ("kd", 0.5)]);
    assert!((r.max_real - -9.9e-5).abs() < 5e-7, "{}", r.max_real);
    assert!(r.stable);
}

/// Oracle: the eigenvalues (nalgebra Schur) decide stability independently of the Hurwitz
/// determinants; the two must agree on random gains over wide ranges, including kp below
/// i0/c0, kd far below kd_crit and ka below -m1/ki (the inverted regime a0 < 0). Where
/// kd_crit exists, "stable iff kd beyond kd_crit" must agree as well.
#[test]
fn hurwitz_verdict_agrees_with_eigenvalues_on_random_gains() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let base = Params::default();
    let (ikp, ikd, ika) = (
        param_index("kp").unwrap(),
        param_index("kd").unwrap(),
        param_index("ka").unwrap(),
    );
    let n = 2000;
    let (mut skipped, mut stable, mut unstable, mut inverted_stable) = (0, 0, 0, 0);
    for _ in 0..n {
        let kd = rng.range(-200.0, 100.0);
        let p = base
            .with(ikp, rng.range(0.0, 3e4))
            .with(ikd, kd)
            .with(ika, rng.range(-2.0, 3.0));
        let r = analyze(&p).unwrap();
        if r.max_real.abs() < 1e-9 * scale(&r) {
            skipped += 1;
            continue;
        }
        assert_eq!(
            r.stable,
            r.max_real < 0.0,
            "{:?}: {r}",
            &p.values[ikp..=ika]
        );
        assert_eq!(r.failing.is_none(), r.stable);
        assert_eq!(max_real_eigenvalue(&p), r.max_real);
        if let Some(k) = r.kd_crit {
            assert_eq!(r.stable, if r.inverted { kd < k } else { kd > k }, "{r}");
        } else {
            assert!(!r.stable);
        }
        if r.stable {
            stable += 1;
            inverted_stable += r.inverted as usize;
        } else {
            unstable += 1;
        }
    }
    assert!(skipped <= n / 100, "skipped {skipped}");
    assert!(
        stable > n / 10 && unstable > n / 10,
        "{stable} / {unstable}"
    );
    assert!(inverted_stable > 0);
}

/// Oracle: the Hopf condition D3 = 0 (MODEL.md §5) puts a pair exactly on the imaginary
/// axis, the others in the left half-plane: max Re = 0 at kd_crit (normal and inverted
/// regimes, several dampings and gains).
#[test]
fn max_real_eigenvalue_vanishes_at_kd_crit() {
    let sets: [&[(&str, f64)]; 7] = [
        &[],
        &[("c", 1e3)],
        &[("c", 1e6)],
        &[("kp", 4000.0), ("ka", 0.0)],
        &[("kp", 20000.0), ("ka", 2.0), ("c", 2e5)],
        &[("kp", 1000.0), ("ka", -3.0)],
        &[("m2", 5000.0), ("k1", 1e7)],
    ];
    let ikd = param_index("kd").unwrap();
    for set in sets {
        let p = params(set);
        let k = kd_crit(&p).unwrap();
        let r = analyze(&p.with(ikd, k)).unwrap();
        assert!(r.max_real.abs() < 1e-9 * scale(&r), "{set:?}: {r}");
        let w = r.hopf_omega.unwrap();
        assert!(r
            .eigenvalues
            .iter()
            .any(|z| (z[1].abs() - w).abs() < 1e-7 * w));
    }
}

/// Oracle: MODEL.md §5 and §7.1 (published i0/c0 = 3005.89 A/m and kd_crit = -3.150358):
/// the failing condition names the gain and its bound; the Display names units; Hurwitz
/// determinants of a hand-computed polynomial.
#[test]
fn failing_conditions_name_the_gain_and_display_names_units() {
    let r = report(&[("kp", 2000.0)]);
    assert_eq!(
        r.failing.as_deref(),
        Some("a4 <= 0: kp must exceed i0/c0 = 3005.887 A/m")
    );
    assert_eq!(r.kd_crit, None);
    // Just below kd_crit only D3 fails: at D3 = 0, D2 = a1^2 a4 / a3 > 0 (D2 itself turns
    // negative between kd = -3.16 and -3.2).
    let r = report(&[("kd", -3.16)]);
    assert_eq!(
        r.failing.as_deref(),
        Some("D3 <= 0: kd must exceed kd_crit = -3.150358 A s/m")
    );
    let text = analyze(&Params::default()).unwrap().to_string();
    for piece in [
        "kd_crit           -3.150358 A s/m",
        "76.25994 rad/s",
        "3005.887 A/m",
        "1/s",
    ] {
        assert!(text.contains(piece), "missing '{piece}' in\n{text}");
    }
    let json = serde_json::to_value(analyze(&Params::default()).unwrap()).unwrap();
    for key in [
        "a",
        "hurwitz",
        "eigenvalues",
        "stable",
        "failing",
        "kd_crit",
        "hopf_omega",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(json["eigenvalues"].as_array().unwrap().len(), 4);
    assert_eq!(
        hurwitz(&[1.0, 2.0, 3.0, 4.0, 5.0]),
        [2.0, 2.0, -12.0, -60.0]
    );
}

/// Oracle: the parameter table's ranges (MODEL.md §6) and the singular point Me = 0.
#[test]
fn bad_input_names_the_field() {
    let mut p = Params::default();
    p.values[param_index("kp").unwrap()] = f64::NAN;
    assert!(matches!(analyze(&p), Err(Error::OutOfRange { field, .. }) if field == "params.kp"));
    let p = Params {
        i0: Some(-1.0),
        ..Params::default()
    };
    assert!(matches!(analyze(&p), Err(Error::OutOfRange { field, .. }) if field == "params.i0"));
    let ka_min = analyze(&Params::default()).unwrap().ka_min;
    let p = params(&[("ka", ka_min)]);
    assert!(matches!(analyze(&p), Err(Error::Invalid { field, .. }) if field == "params.ka"));
}

/// Largest real part (1/s) of the eigenvalues of the normalised equilibrium Jacobian of
/// MODEL.md §3 written out in tests/common/mod.rs (`linear_system`), times w0 = sqrt(k1/m1).
fn max_re_oracle(p: &Params) -> f64 {
    let w0 = (p.get("k1").unwrap() / p.get("m1").unwrap()).sqrt();
    let a = linear_system(p).0;
    // A bounded QR iteration (nalgebra's complex_eigenvalues can loop forever here).
    let schur = nalgebra::Schur::try_new(a, f64::EPSILON, 1000)
        .or_else(|| nalgebra::Schur::try_new(a.transpose(), f64::EPSILON, 1000))
        .unwrap_or_else(|| panic!("the QR iteration does not converge for {a}"));
    let eig = schur.complex_eigenvalues();
    w0 * eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
}

/// Oracle: the equilibrium Jacobian of MODEL.md §3 written out in tests/common/mod.rs (no model
/// file, no Newton, no Hopf finder): a 12 x 10 stability map of the kd x kp scene, through
/// the generic equilibrium and eigenvalues of the model file, has every cell's largest real
/// part to 1e-9 relative (1e-12 1/s absolute) and its verdict, and the drawn boundary
/// kd_crit(kp) is where the oracle's largest real part changes sign (bisected here, to
/// 1e-7 A s/m), at every kp of the fine line.
#[test]
fn stability_map_cells_and_boundary_match_the_independent_jacobian() {
    use maglev_bif::plots::{build, RunContext};
    use maglev_bif::render::Layer;
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/stability_map_kd_kp.toml");
    let sets: Vec<String> = ["plot.x.steps=12", "plot.y.steps=10"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let scene = maglev_bif::scene::Scene::load(Some(&path), &sets).unwrap();
    let r = build(&scene, &RunContext::default()).unwrap();
    let (kd, kp, max_re, stable) = (
        column(&r, "kd"),
        column(&r, "kp"),
        column(&r, "max_re"),
        column(&r, "stable"),
    );
    assert_eq!(max_re.len(), 120);
    for k in 0..120 {
        let p = scene
            .params
            .with(param_index("kd").unwrap(), kd[k])
            .with(param_index("kp").unwrap(), kp[k]);
        let want = max_re_oracle(&p);
        let err = (max_re[k] - want).abs();
        assert!(
            err < 1e-9 * want.abs() + 1e-12,
            "kd {} kp {}: {} vs {want}",
            kd[k],
            kp[k],
            max_re[k]
        );
        assert_eq!(stable[k], if want < 0.0 { 1.0 } else { 0.0 });
    }
    let line = r.figure.panels[0]
        .layers
        .iter()
        .find_map(|l| match l {
            Layer::Line(s) => Some(s),
            _ => None,
        })
        .expect("the boundary line");
    let mut checked = 0;
    // Below kp_min = i0/c0 = 3005.89 A/m (a4 < 0) no kd stabilises: no point there.
    for (&kd_crit, &kp) in line.xs.iter().zip(&line.ys).step_by(40) {
        if kp < 3005.89 {
            assert!(kd_crit.is_nan(), "kp {kp}: {kd_crit}");
            continue;
        }
        let at = |kd: f64| {
            max_re_oracle(
                &scene
                    .params
                    .with(param_index("kd").unwrap(), kd)
                    .with(param_index("kp").unwrap(), kp),
            )
        };
        let (mut lo, mut hi) = (kd_crit - 0.5, kd_crit + 0.5);
        assert!(
            at(lo) > 0.0 && at(hi) < 0.0,
            "kp {kp}: no sign change around {kd_crit}"
        );
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if at(mid) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        assert!(
            (kd_crit - 0.5 * (lo + hi)).abs() < 1e-7,
            "kp {kp}: {kd_crit} vs {lo}"
        );
        checked += 1;
    }
    assert_eq!(checked, 9);
}

//! Models as data: the bundled maglev model files against the hand-written maglev oracle
//! (tests/common/maglev_oracle.rs: `Coeffs::new`, `Maglev::deriv`, `Maglev::jacobian`,
//! `excitation`, `stop`) and MODEL.md's derived values, and the compiler's error positions.

use crate::common::maglev_oracle::{excitation, Coeffs, Derived, Maglev, State, Stop};
use crate::common::scenes::{run_binary, s, temp_dir};
use crate::common::{maglev_oracle as oracle, Rng};
use maglev_bif::model::{self, Params, Variant, PARAMS};

/// A random parameter set around the defaults, with shock and bump switched on and, every
/// third time, an explicit equilibrium current.
fn random_params(r: &mut Rng, k: usize) -> Params {
    let mut p = Params::default();
    for (i, spec) in PARAMS.iter().enumerate() {
        let scale = r.uniform(0.6, 1.6);
        p.values[i] = match spec.name {
            "kd" => r.uniform(-3.0, 3.0),
            "ka" => {
                if k.is_multiple_of(4) {
                    -r.uniform(0.0, 0.5)
                } else {
                    r.uniform(0.0, 1.0)
                }
            }
            "k3" => r.uniform(-1e8, 5e8),
            "shock_force" => r.uniform(-2e6, 2e6),
            "bump_amplitude" => {
                if k.is_multiple_of(5) {
                    0.0
                } else {
                    r.uniform(-0.003, 0.003)
                }
            }
            "contact_margin" => r.uniform(0.0, 0.002),
            "Omega" => r.uniform(0.5, 6.0),
            _ => spec.default * scale,
        };
    }
    if k.is_multiple_of(3) {
        p.i0 = Some(r.uniform(15.0, 45.0));
    }
    p
}

/// The generic parameter vector of `p`: the 21 SI values by name, then i0 (0 = derived).
fn generic_values(m: &model::Model, p: &Params) -> Vec<f64> {
    m.params()
        .iter()
        .map(
            |d| match PARAMS.iter().position(|s| s.name == d.name.name) {
                Some(i) => p.values[i],
                None => {
                    assert_eq!(d.name.name, "i0");
                    p.i0.unwrap_or(0.0)
                }
            },
        )
        .collect()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale.max(a.abs()).max(b.abs()).max(1e-300)
}

fn derived_by_name(m: &model::Model, ev: &model::Evaluator, name: &str) -> f64 {
    let k = m
        .derived()
        .iter()
        .position(|d| d.name.name == name)
        .unwrap_or_else(|| panic!("{name}"));
    ev.derived()[k]
}

/// Oracle: `Derived::new` and `Coeffs::new` (the hand-written oracle) at 200 random
/// parameter points, for both model files, to 1e-13 relative.
#[test]
fn generic_maglev_derived_quantities_equal_coeffs_new() {
    let mut r = Rng(3);
    for (variant, name) in [
        (Variant::Linearized, "maglev_linearized"),
        (Variant::Full, "maglev_full"),
    ] {
        let m = model::bundled(name).unwrap();
        for k in 0..200 {
            let p = random_params(&mut r, k);
            let (d, c) = (Derived::new(&p), Coeffs::new(&p));
            let values = generic_values(&m, &p);
            m.check(&values).unwrap();
            let ev = m.evaluator(&values);
            let mut pairs = vec![
                ("W", d.w),
                ("Km", d.km),
                ("ieq", d.i0),
                ("ki", d.ki),
                ("kc", d.kc),
                ("Me", d.me),
                ("De", d.de),
                ("Ke", d.ke),
                ("w0", d.w0),
                ("gam", c.gam),
                ("mu", c.mu),
                ("dl", c.dl),
                ("ze", c.ze),
                ("kap", c.kap),
                ("al", c.al),
                ("f", c.f),
                ("gp", c.gp),
                ("gd", c.gd),
                ("ga", c.ga),
                ("shock_f", c.shock_f),
                ("shock_t0", c.shock_t0),
                ("shock_t1", c.shock_t1),
                ("bump_a", c.bump_a),
                ("bump_t0", c.bump_t0),
                ("bump_len", c.bump_len),
            ];
            if variant == Variant::Full {
                pairs.extend([("wn", c.wn), ("wm", c.wm), ("margin", c.margin)]);
            }
            for (n, want) in pairs {
                let got = derived_by_name(&m, &ev, n);
                assert!(rel(got, want, 0.0) < 1e-13, "{name} {n}: {got} vs {want}");
            }
            assert_eq!(ev.frequency(), c.omega);
            assert!(rel(ev.time_scale(), d.w0, 0.0) < 1e-15);
        }
    }
}

/// Oracle: the derived values printed in MODEL.md §6 (independent computation), read from
/// the bundled model files' `[derived]` groups at the default parameters.
#[test]
fn default_derived_values_match_model_md() {
    let rel = |a: f64, b: f64| ((a - b) / b).abs();
    for variant in [Variant::Linearized, Variant::Full] {
        let m = variant.model();
        let ev = m.evaluator(&Params::default().values_for(m));
        let d = |n: &str| derived_by_name(m, &ev, n);
        assert!(rel(d("W"), 294300.0) < 1e-9);
        assert!(rel(d("Km"), 0.0325720) < 1e-5);
        assert!(rel(d("ieq"), 30.0589) < 1e-5);
        assert!(rel(d("ki"), 19581.6) < 1e-5);
        assert!(rel(d("kc"), 5.88600e7) < 1e-5);
        assert!(rel(d("Me"), 15790.8) < 1e-5);
        assert!(rel(d("De"), -17623.4) < 1e-5);
        assert!(rel(d("Ke"), 8.99599e7) < 1e-5);
        assert!(rel(d("w0"), 18.25742) < 1e-6);
        assert!(rel(ev.frequency() * ev.time_scale(), 62.0752) < 1e-5);
        let c0 = Params::default().get("c0").unwrap();
        let balance = d("Km") * d("ieq") * d("ieq") / (c0 * c0) / d("W");
        assert!((balance - 1.0).abs() < 1e-12);
        assert!(rel(d("gam"), 2.63180) < 1e-5);
        assert!(rel(d("mu"), 4.0) < 1e-12);
        assert!(rel(d("dl"), -0.160879) < 1e-5);
        assert!(rel(d("ze"), 0.547723) < 1e-5);
        assert!(rel(d("kap"), 44.9800) < 1e-5);
        assert!(rel(d("al"), 0.0125) < 1e-12);
        assert!(rel(d("f"), 550.0) < 1e-12);
        if variant == Variant::Full {
            assert!(rel(d("wm"), d("wn")) < 1e-12);
        }
    }
}

/// Oracle: central differences of the generic `deriv` (for the symbolic linearised
/// Jacobian), a directional difference with another step (full model), the linearised
/// Jacobian at and near rest (where the full model's must equal it, MODEL.md §2.6), and the
/// oracle's constant divergence -(dl + ze)/gam - ze/mu as the trace.
#[test]
fn generic_jacobians_match_finite_differences_and_each_other_at_rest() {
    // Unforced (F0 = 0), and forced with F0 = 60 kN: the normalised force f = F0/(k1 c0) = 3
    // at t = 0 (forcing phase 0).
    let (mut unforced, mut forced) = (Params::default(), Params::default());
    unforced.set("F0", 0.0, "F0").unwrap();
    forced.set("F0", 6e4, "F0").unwrap();
    let (lm, fm) = (Variant::Linearized.model(), Variant::Full.model());
    let mut lin = lm.evaluator(&unforced.values_for(lm));
    let mut full = fm.evaluator(&unforced.values_for(fm));
    let mut lin3 = lm.evaluator(&forced.values_for(lm));
    let mut full3 = fm.evaluator(&forced.values_for(fm));
    let jac = |ev: &mut model::Evaluator, s: &State| {
        let mut j = [0.0; 16];
        ev.jacobian(0.0, s.as_slice(), &mut j);
        nalgebra::Matrix4::from_row_slice(&j)
    };
    let deriv = |ev: &mut model::Evaluator, s: &State| {
        let mut d = State::zeros();
        ev.deriv(0.0, s.as_slice(), d.as_mut_slice());
        d
    };
    let s = State::new(0.3, -1.2, 2.5, 0.7);
    let ja = jac(&mut lin3, &s);
    let mut jfd = nalgebra::Matrix4::zeros();
    for k in 0..4 {
        let h = 1e-6;
        let (mut sp, mut sm) = (s, s);
        sp[k] += h;
        sm[k] -= h;
        jfd.set_column(
            k,
            &((deriv(&mut lin3, &sp) - deriv(&mut lin3, &sm)) / (2.0 * h)),
        );
    }
    assert!((ja - jfd).amax() < 1e-6 * ja.amax());
    let s_full = State::new(0.2, -0.8, 1.5, 0.4);
    let jf = jac(&mut full3, &s_full);
    let d = State::new(0.3, -0.7, 0.2, 0.5);
    let h = 1e-4;
    let dq =
        (deriv(&mut full3, &(s_full + d * h)) - deriv(&mut full3, &(s_full - d * h))) / (2.0 * h);
    assert!(
        (jf * d - dq).amax() < 1e-5 * dq.amax(),
        "{:?} vs {:?}",
        jf * d,
        dq
    );
    let tiny = s_full * 1e-5;
    let near = (jac(&mut full, &tiny) - jac(&mut lin, &tiny)).amax();
    assert!(near < 1e-3 * jac(&mut lin, &tiny).amax(), "near {near}");
    let rest = State::zeros();
    let diff = (jac(&mut full, &rest) - jac(&mut lin, &rest)).amax();
    assert!(diff < 1e-5 * jac(&mut lin, &rest).amax(), "diff {diff}");
    let div = Maglev::new(Variant::Linearized, &forced).divergence_linearized();
    assert!((ja.trace() - div).abs() < 1e-12);
}

/// Random state, and a time that often falls inside the shock or the bump window.
fn random_point(r: &mut Rng, c: &Coeffs) -> (f64, State) {
    let t = match r.next() % 3 {
        0 => r.uniform(c.shock_t0 - 0.01, c.shock_t1 + 0.01),
        1 => r.uniform(c.bump_t0 - 0.5, c.bump_t0 + c.bump_len + 0.5),
        _ => r.uniform(0.0, 100.0),
    };
    let s = State::new(
        r.uniform(-0.6, 0.6),
        r.uniform(-3.0, 3.0),
        r.uniform(-2.0, 2.0),
        r.uniform(-5.0, 5.0),
    );
    (t, s)
}

/// Oracle: `Maglev::deriv` under `excitation` (sinusoid, shock, bump), `Maglev::accel`'s
/// coil current and the observables of MODEL.md (written out below, with the time-response
/// quantities in mm and A), at 100 random states and times for each of 100
/// random parameter points per model file, to 1e-12 relative to the largest component.
#[test]
fn generic_maglev_right_hand_sides_equal_the_hand_written_ones() {
    // u, du, v, dv (normalised); x = c0 u, gap = c0 (1 - u), z2 = c0 (u + v) in m.
    let observables = |c0: f64, s: &State| {
        [
            s[0],
            s[1],
            s[2],
            s[3],
            c0 * s[0],
            c0 * (1.0 - s[0]),
            c0 * (s[0] + s[2]),
        ]
    };
    let names = ["u", "du", "v", "dv", "x", "gap", "z2"];
    let mut r = Rng(5);
    for (variant, name) in [
        (Variant::Linearized, "maglev_linearized"),
        (Variant::Full, "maglev_full"),
    ] {
        let m = model::bundled(name).unwrap();
        let obs: Vec<usize> = ["u", "du", "v", "dv", "x", "gap", "z2", "current"]
            .iter()
            .map(|o| m.observable_index(o).unwrap())
            .collect();
        let mut worst: f64 = 0.0;
        for k in 0..100 {
            let p = random_params(&mut r, k);
            let hand = Maglev::new(variant, &p);
            let mut ev = m.evaluator(&generic_values(&m, &p));
            let (mut out, mut o) = ([0.0; 4], vec![0.0; m.observables().len()]);
            for _ in 0..100 {
                let (t, s) = random_point(&mut r, &hand.c);
                let e = excitation(&hand.c, t);
                let want = hand.deriv(&s, &e);
                ev.deriv(t, s.as_slice(), &mut out);
                let scale = want.amax();
                for i in 0..4 {
                    let err = rel(out[i], want[i], scale);
                    worst = worst.max(err);
                    assert!(
                        err < 1e-12,
                        "{name} d{i} at t {t}, {s:?}: {} vs {}",
                        out[i],
                        want[i]
                    );
                }
                ev.observe(t, s.as_slice(), &mut o);
                let want = observables(p.get("c0").unwrap(), &s);
                for (j, ob) in names.iter().enumerate() {
                    assert!(rel(o[obs[j]], want[j], 0.0) < 1e-14, "{name} {ob}");
                }
                let current = hand.accel(&s, &e).1;
                assert!(
                    rel(o[obs[7]], current, 1.0) < 1e-12,
                    "{name} current {} vs {current}",
                    o[obs[7]]
                );
                // The time-response quantities in mm and A (MODEL.md §2: x = c0 u,
                // z2 = c0 (u + v), y = c0 v, gap c0 + r - x, r = c0 rho, i = i0 j).
                let mm = 1e3 * p.get("c0").unwrap();
                let i0 = Derived::new(&p).i0;
                let si = [
                    ("frame", mm * s[0], mm),
                    ("body", mm * (s[0] + s[2]), mm),
                    ("relative", mm * s[2], mm),
                    ("air_gap", mm * (1.0 + e.rho - s[0]), mm),
                    ("track", mm * e.rho, mm),
                    ("coil_current", i0 * current, i0),
                ];
                for (ob, want, scale) in si {
                    let got = o[m.observable_index(ob).unwrap()];
                    assert!(rel(got, want, scale) < 1e-12, "{name} {ob} {got} vs {want}");
                }
            }
        }
        eprintln!("{name}: worst relative difference of the right-hand side {worst:e}");
    }
}

/// Oracle: the analytic linearised Jacobian of `Maglev::jacobian` (to 1e-12), and for the
/// full model its central-difference Jacobian (to 1e-6 of the largest entry, the accuracy
/// of that difference quotient) and a directional difference of the generic `deriv` with
/// a smaller step.
#[test]
fn generic_maglev_jacobians_equal_the_hand_written_ones() {
    let mut r = Rng(9);
    for (variant, name, tol) in [
        (Variant::Linearized, "maglev_linearized", 1e-12),
        (Variant::Full, "maglev_full", 1e-6),
    ] {
        let m = model::bundled(name).unwrap();
        for k in 0..60 {
            let p = random_params(&mut r, k);
            let hand = Maglev::new(variant, &p);
            let mut ev = m.evaluator(&generic_values(&m, &p));
            let mut jac = [0.0; 16];
            for _ in 0..20 {
                let (t, s) = random_point(&mut r, &hand.c);
                let s = s * 0.3; // keep the full model's gap open
                let want = hand.jacobian(&s, &excitation(&hand.c, t));
                ev.jacobian(t, s.as_slice(), &mut jac);
                let scale = want.amax();
                for i in 0..4 {
                    for j in 0..4 {
                        let (got, w) = (jac[i * 4 + j], want[(i, j)]);
                        if variant == Variant::Full && (got - w).abs() > tol * scale {
                            // A kink of the clamp between the difference points: compare the
                            // generic Jacobian with one-sided differences of the generic rhs.
                            let h = 1e-7 * (1.0 + s[j].abs());
                            let (mut a, mut b, mut c) = ([0.0; 4], [0.0; 4], [0.0; 4]);
                            let mut sp = s;
                            sp[j] += h;
                            ev.deriv(t, sp.as_slice(), &mut a);
                            ev.deriv(t, s.as_slice(), &mut b);
                            sp[j] -= 2.0 * h;
                            ev.deriv(t, sp.as_slice(), &mut c);
                            let (fwd, bwd) = ((a[i] - b[i]) / h, (b[i] - c[i]) / h);
                            let near = |d: f64| (got - d).abs() <= 1e-5 * scale;
                            assert!(
                                near(fwd) || near(bwd),
                                "{name} J{i}{j}: {got} vs hand {w}, fwd {fwd}, bwd {bwd}"
                            );
                        } else {
                            assert!(
                                (got - w).abs() <= tol * scale,
                                "{name} J{i}{j}: {got} vs {w}"
                            );
                        }
                    }
                }
            }
        }
    }
}

/// Oracle: `Maglev::stop` with the bump's rho (`maglev_oracle::bump`), at random, huge and
/// non-finite states, and for the full model at gaps around the contact margin.
#[test]
fn generic_maglev_stop_conditions_equal_the_hand_written_ones() {
    let mut r = Rng(13);
    for (variant, name) in [
        (Variant::Linearized, "maglev_linearized"),
        (Variant::Full, "maglev_full"),
    ] {
        let m = model::bundled(name).unwrap();
        let mut seen = [0usize; 3];
        for k in 0..100 {
            let p = random_params(&mut r, k);
            let hand = Maglev::new(variant, &p);
            let mut ev = m.evaluator(&generic_values(&m, &p));
            for n in 0..60 {
                let (t, mut s) = random_point(&mut r, &hand.c);
                let rho = oracle::bump(&hand.c, t).0;
                match n % 6 {
                    0 => s[n % 4] = f64::NAN,
                    1 => s[0] = r.uniform(-2e4, 2e4),
                    2 => s[2] = r.uniform(-2e4, 2e4),
                    3 => s[1] = f64::INFINITY,
                    4 => s[0] = 1.0 + rho - hand.c.margin + r.uniform(-0.01, 0.01),
                    _ => {}
                }
                let want = match hand.stop(&s, rho) {
                    None => 0,
                    Some(Stop::Diverged) => 1,
                    Some(Stop::Contact) => 2,
                };
                let got = ev.stop(t, s.as_slice()).unwrap_or(0);
                assert_eq!(got, want, "{name} at t {t}, {s:?}");
                seen[want as usize] += 1;
            }
        }
        assert!(seen[0] > 100 && seen[1] > 100, "{name}: {seen:?}");
        if variant == Variant::Full {
            assert!(seen[2] > 50, "contact cases {seen:?}");
            assert_eq!(m.status_name(2), "contact");
        }
    }
}

/// Oracle: the two maglev files share their parameter table, derived quantities, forcing,
/// inputs and observables (one place to change them would otherwise be two).
#[test]
fn maglev_model_files_share_their_common_sections() {
    let (lin, full) = (
        model::bundled("maglev_linearized").unwrap(),
        model::bundled("maglev_full").unwrap(),
    );
    let (a, b) = (lin.definition(), full.definition());
    let strip = |p: &model::definition::ParamDef| {
        (
            p.name.name.clone(),
            p.unit.clone(),
            p.default,
            p.min,
            p.max,
            p.doc.clone(),
            p.provenance,
        )
    };
    assert_eq!(
        a.params.iter().map(strip).collect::<Vec<_>>(),
        b.params.iter().map(strip).collect::<Vec<_>>()
    );
    let text = |v: &[model::definition::ExprDef]| {
        v.iter()
            .map(|d| (d.name.name.clone(), d.expr.text.clone()))
            .collect::<Vec<_>>()
    };
    let full_derived = text(&b.derived);
    for d in text(&a.derived) {
        assert!(full_derived.contains(&d), "{d:?}");
    }
    assert_eq!(text(&a.observables), text(&b.observables));
    let inputs = ["bump_on", "bump_ph", "rho", "drho", "ddrho", "force", "fs"];
    let pick = |v: &[model::definition::ExprDef]| {
        text(v)
            .into_iter()
            .filter(|(n, _)| inputs.contains(&n.as_str()))
            .collect::<Vec<_>>()
    };
    assert_eq!(pick(&a.intermediates), pick(&b.intermediates));
    assert_eq!(lin.n_params(), PARAMS.len() + 1);
}

/// Oracle: the bundled maglev model file, the declaration of record. The library's maglev
/// parameter table `PARAMS` (scene `[params]`, `--set`, `params`) lists the same
/// parameters in the same order, with the same unit, default, range, provenance and doc,
/// so that the two cannot drift apart.
#[test]
fn maglev_parameter_table_equals_the_model_file() {
    let m = Variant::Linearized.model();
    assert_eq!(m.params()[PARAMS.len()].name.name, "i0");
    for (spec, d) in PARAMS.iter().zip(m.params()) {
        let file = (
            d.name.name.as_str(),
            d.unit.as_str(),
            d.default,
            d.min,
            d.max,
            d.provenance,
            d.doc.as_str(),
        );
        let table = (
            spec.name,
            spec.unit,
            spec.default,
            spec.min,
            spec.max,
            Some(spec.source),
            spec.doc,
        );
        assert_eq!(file, table);
    }
}

const GOOD: &str = r#"[model]
name = "oscillator"
title = "a linear oscillator"
source = "test"

[states]
x = { unit = "m" }
y = { unit = "m/s" }

[parameters]
a = { default = 1.0, min = 0.0, max = 2.0, unit = "1/s^2" }

[rhs]
x = "y"
y = "-a * x"
"#;

/// `file:line:col` of the `nth` occurrence of `needle` in `text`, counted independently of
/// the compiler (by searching the text).
fn where_is(text: &str, needle: &str, nth: usize) -> String {
    let at = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("{needle}"))
        .0;
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    format!("bad.toml:{line}:{col}")
}

/// Oracle: positions found by searching the file text. Each bad file names the file, line,
/// column and the offending symbol.
#[test]
fn bad_model_files_name_file_line_col_and_symbol() {
    assert!(model::from_toml("good.toml", GOOD).is_ok());
    let cases: [(&str, &str, &str, usize, &str); 9] = [
        // (replace, with, needle for the position, occurrence, words of the message)
        ("-a * x", "-a * q", "q\"", 0, "unknown name 'q'"),
        ("-a * x", "-a * (x + 1", "(x", 0, "never closed"),
        (
            "-a * x",
            "-a * sin(x, a)",
            "sin",
            0,
            "sin takes 1 argument, found 2",
        ),
        (
            "y = \"-a * x\"\n",
            "",
            "y = {",
            0,
            "state 'y' has no derivative",
        ),
        (
            "a = { default = 1.0",
            "x = { default = 1.0",
            "x = { default",
            0,
            "duplicate name 'x'",
        ),
        (
            "default = 1.0",
            "default = 3.0",
            "3.0",
            0,
            "default = 3 is outside its range 0..=2",
        ),
        ("-a * x", "-a * x + z", "z\"", 0, "unknown name 'z'"),
        (
            "x = \"y\"",
            "x = \"y\"\nw = \"x\"",
            "w = ",
            0,
            "'w' is not a state",
        ),
        (
            "-a * x",
            "-a * x + sinh(x)",
            "sinh",
            0,
            "unknown function 'sinh'",
        ),
    ];
    for (from, to, needle, nth, words) in cases {
        let text = GOOD.replacen(from, to, 1);
        let e = model::from_toml("bad.toml", &text).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!("{}: ", where_is(&text, needle, nth))),
            "{msg}\n{text}"
        );
        assert!(msg.contains(words), "{msg}");
        assert_eq!(e.exit_code(), 2);
    }
}

/// Oracle: positions found by searching the text. The forcing phase is usable only as
/// cos(phase) or sin(phase), and derived quantities see parameters and earlier derived
/// quantities only.
#[test]
fn forcing_phase_and_derived_scope_errors_are_located() {
    let forced = GOOD.replacen(
        "[rhs]",
        "[forcing]\nphase = \"th\"\nfrequency = \"a\"\n\n[derived]\nb = \"2 * a\"\n\n[rhs]",
        1,
    );
    let ok = forced.replacen("-a * x", "-b * x + cos(th) - 2 * sin(th)", 1);
    model::from_toml("bad.toml", &ok).unwrap();
    let cases = [
        (
            forced.replacen("-a * x", "-a * x + cos(2 * th)", 1),
            "th)",
            "may appear only as cos(th) or sin(th)",
        ),
        (
            forced.replacen("b = \"2 * a\"", "b = \"2 * x\"", 1),
            "x\"\n\n[rhs]",
            "'x' is a state",
        ),
        (
            forced.replacen("b = \"2 * a\"", "b = \"2 * c\"\nc = \"a\"", 1),
            "c\"\nc",
            "'c' is defined later",
        ),
        (
            forced.replacen("b = \"2 * a\"", "b = \"t\"", 1),
            "t\"\n\n[rhs]",
            "'t' is the time",
        ),
    ];
    for (text, needle, words) in cases {
        let e = model::from_toml("bad.toml", &text).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: ", where_is(&text, needle, 0))),
            "{e}\n{text}"
        );
        assert!(e.contains(words), "{e}");
    }
}

/// Oracle: the equilibria worked out by hand in the model files' comments (Lorenz C+, the
/// Rossler inner point, the EMS weight balance, maglev at rest without force): the
/// right-hand side vanishes at each model's equilibrium guess.
#[test]
fn bundled_equilibrium_guesses_are_equilibria() {
    for (name, set) in [
        ("lorenz", vec![]),
        ("rossler", vec![]),
        ("ems_1dof", vec![]),
        ("maglev_linearized", vec![("F0", 0.0)]),
        ("maglev_full", vec![("F0", 0.0)]),
    ] {
        let m = model::bundled(name).unwrap();
        let mut p = m.defaults();
        for (n, v) in set {
            p[m.param_index(n).unwrap()] = v;
        }
        let mut ev = m.evaluator(&p);
        let x = ev.equilibrium_guess();
        let mut out = vec![0.0; m.n_states()];
        ev.deriv(0.0, &x, &mut out);
        let scale = x.iter().fold(1.0f64, |a, b| a.max(b.abs()));
        assert!(
            out.iter().all(|d| d.abs() < 1e-12 * scale),
            "{name}: {out:?} at {x:?}"
        );
    }
}

/// Oracle: the characteristic polynomial derived by hand in models/ems_1dof.toml,
/// tau s^3 + s^2 + (b kd - a tau) s + (b kp - a) with a = 2 g/z0, b = 2 g/i0, against the
/// trace, principal minors and determinant of the compiled (symbolic) Jacobian at the
/// equilibrium.
#[test]
fn ems_1dof_jacobian_has_the_hand_derived_characteristic_polynomial() {
    let m = model::bundled("ems_1dof").unwrap();
    let p = m.defaults();
    let get = |n: &str| p[m.param_index(n).unwrap()];
    let mut ev = m.evaluator(&p);
    let x = ev.equilibrium_guess();
    let i0 = x[2];
    let mut j = [0.0; 9];
    ev.jacobian(0.0, &x, &mut j);
    let jm = nalgebra::Matrix3::from_row_slice(&j);
    let minors = jm[(0, 0)] * jm[(1, 1)] - jm[(0, 1)] * jm[(1, 0)] + jm[(0, 0)] * jm[(2, 2)]
        - jm[(0, 2)] * jm[(2, 0)]
        + jm[(1, 1)] * jm[(2, 2)]
        - jm[(1, 2)] * jm[(2, 1)];
    // det(sI - J) = s^3 - tr s^2 + minors s - det
    let (g, z0, kp, kd, tau) = (get("g"), get("z0"), get("kp"), get("kd"), get("tau"));
    let (a, b) = (2.0 * g / z0, 2.0 * g / i0);
    let want = [1.0 / tau, (b * kd - a * tau) / tau, (b * kp - a) / tau];
    let got = [-jm.trace(), minors, -jm.determinant()];
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() < 1e-9 * want[k].abs(),
            "coefficient {k}: {} vs {}",
            got[k],
            want[k]
        );
    }
}

/// The example file of docs/models.md, exactly as printed there.
pub fn doc_example() -> String {
    let doc = include_str!("../docs/models.md");
    let start = doc
        .find("<!-- example: pendulum -->\n```toml\n")
        .expect("marker")
        + "<!-- example: pendulum -->\n```toml\n".len();
    let len = doc[start..].find("```").expect("end of block");
    doc[start..start + len].to_string()
}

/// Oracle: the linearised pendulum phi'' + b phi' + w0^2 phi = 0 at rest (Jacobian
/// [[0, 1], [-w0^2, -b]]), and the equation of motion evaluated by hand at one point. The
/// example of docs/models.md compiles and means what the document says.
#[test]
fn the_docs_example_model_compiles_and_is_the_pendulum() {
    let m = model::from_toml("pendulum.toml", &doc_example()).unwrap();
    assert_eq!((m.n_states(), m.n_params(), m.is_forced()), (2, 4, true));
    let p = m.defaults();
    let (b, w0, a, omega) = (p[0], p[1], p[2], p[3]);
    let mut ev = m.evaluator(&p);
    assert_eq!(ev.frequency(), omega);
    let mut j = [0.0; 4];
    ev.jacobian(0.0, &[0.0, 0.0], &mut j);
    assert_eq!(j, [0.0, 1.0, -w0 * w0, -b]);
    let (t, x) = (1.7, [0.9, -0.4]);
    let mut d = [0.0; 2];
    ev.deriv(t, &x, &mut d);
    let want = a * (omega * t).cos() - b * x[1] - w0 * w0 * x[0].sin();
    assert!(
        (d[1] - want).abs() < 1e-15 && d[0] == x[1],
        "{d:?} vs {want}"
    );
    // The document's error examples are what the compiler says for these edits.
    let edits = [
        ("- w0^2 * sin(phi)", "- omgea^2 * sin(phi)"),
        (
            "dphi = \"A * cos(theta) - b * dphi - w0^2 * sin(phi)\"\n",
            "",
        ),
        ("b = { default = 0.5", "b = { default = -1.0"),
        ("w0^2 * sin(phi)", "w0^2 * sin(phi, 2)"),
    ];
    for (from, to) in edits {
        let bad = doc_example().replacen(from, to, 1);
        let e = model::from_toml("pendulum.toml", &bad)
            .unwrap_err()
            .to_string();
        assert!(
            include_str!("../docs/models.md").contains(&format!("\n{e}\n")),
            "{e}"
        );
    }
}

/// Oracle: the bundled list and the files themselves. `models` lists every bundled model
/// with its state count; `model show` prints equations and parameters of a bundled model
/// and of a user file, adds the WGSL on request, and a bad file exits 2 with
/// `file:line:col` and the symbol.
#[test]
fn models_and_model_show_commands() {
    let r = run_binary(&["models"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let out = r.stdout;
    for (name, _) in model::BUNDLED {
        let n = model::bundled(name).unwrap().n_states();
        assert!(
            out.lines()
                .any(|l| l.starts_with(name) && l.contains(&format!(" {n} "))),
            "{name}\n{out}"
        );
    }
    let r = run_binary(&["model", "show", "lorenz"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let out = r.stdout;
    assert!(
        out.contains("x' = sigma * (y - x)")
            && out.contains("rho")
            && out.contains("-1000 ..= 10000"),
        "{out}"
    );
    let dir = temp_dir("model-show");
    let good = dir.join("pendulum.toml");
    std::fs::write(&good, doc_example()).unwrap();
    let r = run_binary(&["model", "show", s(&good), "--wgsl", "f64"]);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let out = r.stdout;
    assert!(
        out.contains("fn soft_sin(") && out.contains("fn model_rhs("),
        "{out}"
    );
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        doc_example().replace("- w0^2 * sin(phi)", "- w0^2 * sinh(phi)"),
    )
    .unwrap();
    let r = run_binary(&["model", "show", s(&bad)]);
    let err = r.stderr;
    assert_eq!(r.code, Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:22:44: unknown function 'sinh'", bad.display())),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Oracle: the test's own by-name mapping `generic_values` (independent of the library's).
#[test]
fn variant_models_and_params_values_for_match_the_by_name_mapping() {
    let mut r = Rng(11);
    for variant in [Variant::Linearized, Variant::Full] {
        let m = variant.model();
        assert_eq!(m.name(), format!("maglev_{}", variant.name()));
        for k in 0..20 {
            let p = random_params(&mut r, k);
            assert_eq!(p.values_for(m), generic_values(m, &p));
        }
    }
}

//! Generated WGSL of the bundled models: naga validates it in both precisions with no f64
//! transcendental built-in, and on the software adapter it computes what the CPU tape
//! computes (f64 to 1e-12, f32 to f32 accuracy); the f64 software transcendentals match
//! Rust's std.

use crate::common::{gpu, Rng};
use maglev_bif::engine::Precision;
use maglev_bif::expr::wgsl::Float;
use maglev_bif::gpu::probe::{probe, probe_source, ProbePoint};
use maglev_bif::model::{self, Model, BUNDLED};
use naga::valid::{Capabilities, ValidationFlags, Validator};

fn validate(label: &str, src: &str) -> naga::Module {
    let module = naga::front::wgsl::parse_str(src)
        .unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    Validator::new(ValidationFlags::all(), Capabilities::FLOAT64)
        .validate(&module)
        .unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(src)));
    module
}

/// Transcendental built-ins called anywhere in `module`.
fn transcendental_calls(module: &naga::Module) -> Vec<String> {
    use naga::MathFunction as F;
    let bad = [
        F::Sin,
        F::Cos,
        F::Tan,
        F::Exp,
        F::Exp2,
        F::Log,
        F::Log2,
        F::Pow,
        F::Tanh,
        F::Sinh,
        F::Cosh,
        F::Atan,
        F::Atan2,
    ];
    let mut out = Vec::new();
    for (_, f) in module.functions.iter() {
        for (_, e) in f.expressions.iter() {
            if let naga::Expression::Math { fun, .. } = e {
                if bad.contains(fun) {
                    out.push(format!("{fun:?} in {:?}", f.name));
                }
            }
        }
    }
    out
}

/// Oracle: naga's WGSL front end, validator and typed IR. Every bundled model's library and
/// probe shader (and those of the docs/models.md example, whose sin(phi) is a transcendental
/// of the state) validate in f32 and f64; the f64 ones call no transcendental built-in and
/// hold no f32 literal.
#[test]
fn generated_wgsl_of_every_bundled_model_validates_in_both_precisions() {
    let mut models: Vec<(String, Model)> = BUNDLED
        .iter()
        .map(|(n, _)| (n.to_string(), model::bundled(n).unwrap()))
        .collect();
    models.push((
        "pendulum".into(),
        model::from_toml("pendulum.toml", &crate::model_def::doc_example()).unwrap(),
    ));
    for (name, m) in &models {
        for float in [Float::F32, Float::F64] {
            let lib = m.wgsl(float).unwrap();
            validate(&format!("{name} {float:?} library"), lib);
            let src = probe_source(m, float).unwrap();
            let module = validate(&format!("{name} {float:?} probe"), &src);
            if float == Float::F64 {
                assert_eq!(
                    transcendental_calls(&module),
                    Vec::<String>::new(),
                    "{name}"
                );
                assert!(!src.contains("f32"), "{name}: f32 in the f64 build");
            }
            for p in m.params() {
                assert!(
                    lib.contains(&format!("const P_{}: u32 =", p.name.name)),
                    "{name}"
                );
            }
        }
    }
}

/// Random maglev points: parameters around the defaults (shock and bump on), times in and
/// out of the input windows, states of moderate size.
fn maglev_points(m: &Model, r: &mut Rng, n: usize) -> Vec<ProbePoint> {
    (0..n)
        .map(|k| {
            let mut params = m.defaults();
            for (v, p) in params.iter_mut().zip(m.params()) {
                *v = match p.name.name.as_str() {
                    "kd" => r.uniform(-3.0, 3.0),
                    "shock_force" => r.uniform(-2e6, 2e6),
                    "bump_amplitude" => r.uniform(-0.003, 0.003),
                    "bump_start" | "shock_start" => r.uniform(0.0, 0.2),
                    "i0" => {
                        if k % 3 == 0 {
                            r.uniform(20.0, 40.0)
                        } else {
                            0.0
                        }
                    }
                    _ if p.default > 0.0 => p.default * r.uniform(0.7, 1.4),
                    _ => p.default,
                };
            }
            let ev = m.evaluator(&params);
            let t = r.uniform(0.0, 6.0);
            let w = ev.frequency() * t;
            ProbePoint {
                params,
                t,
                x: (0..4)
                    .map(|i| r.uniform(-0.4, 0.4) * if i % 2 == 1 { 4.0 } else { 1.0 })
                    .collect(),
                trig: [w.cos(), w.sin()],
            }
        })
        .collect()
}

/// Largest difference relative to the largest magnitude of `want` (at least `floor`).
fn worst(got: &[f64], want: &[f64], floor: f64) -> f64 {
    let scale = want.iter().fold(floor, |a, b| a.max(b.abs()));
    got.iter()
        .zip(want)
        .map(|(a, b)| (a - b).abs() / scale)
        .fold(0.0, f64::max)
}

/// Oracle: the CPU tape (`Evaluator`) at the same points and forcing values. The generated
/// f64 code agrees to 1e-12 (relative to the largest entry of each output), the f32 code to
/// 2e-5 (f32 rounding through the derived chain; 1e-3 for the full model's Jacobian, whose
/// clamp branch may flip in f32 near its kink), and the stop status is identical in f64.
#[test]
fn generated_maglev_wgsl_on_the_gpu_equals_the_cpu_tape() {
    let ctx = gpu();
    let mut r = Rng(21);
    for name in ["maglev_linearized", "maglev_full"] {
        let m = model::bundled(name).unwrap();
        let points = maglev_points(&m, &mut r, 300);
        for (precision, tol) in [(Precision::F64, 1e-12), (Precision::F32, 2e-5)] {
            let jac_tol = if precision == Precision::F32 && name == "maglev_full" {
                1e-3
            } else {
                tol
            };
            let got = probe(ctx, &m, precision, &points).unwrap();
            let mut w = [0.0f64; 4];
            for (p, g) in points.iter().zip(&got) {
                let mut ev = m.evaluator(&p.params);
                let (ns, no) = (m.n_states(), m.observables().len());
                let (mut rhs, mut jac, mut obs) =
                    (vec![0.0; ns], vec![0.0; ns * ns], vec![0.0; no]);
                ev.deriv_table(p.t, &p.x, p.trig, &mut rhs);
                ev.jacobian(p.t, &p.x, &mut jac);
                ev.observe(p.t, &p.x, &mut obs);
                w[0] = w[0].max(
                    worst(&g.derived, &ev.derived(), 0.0).max(
                        g.derived
                            .iter()
                            .zip(ev.derived())
                            .map(|(a, b)| (a - b).abs() / b.abs().max(1e-30))
                            .fold(0.0, f64::max),
                    ),
                );
                w[1] = w[1].max(worst(&g.rhs, &rhs, 1.0));
                w[2] = w[2].max(worst(&g.jacobian, &jac, 1.0));
                w[3] = w[3].max(worst(&g.observables, &obs, 1e-3));
                if precision == Precision::F64 {
                    assert_eq!(g.status, ev.stop(p.t, &p.x).unwrap_or(0), "{name}");
                }
            }
            eprintln!("{name} {precision:?}: worst relative derived {:e}, rhs {:e}, jacobian {:e}, observables {:e}", w[0], w[1], w[2], w[3]);
            for (k, what) in ["derived", "rhs", "jacobian", "observables"]
                .iter()
                .enumerate()
            {
                let tol = if k == 2 { jac_tol } else { tol };
                assert!(w[k] < tol, "{name} {precision:?} {what}: {:e}", w[k]);
            }
        }
    }
}

const TRANSCENDENTALS: &str = r#"[model]
name = "transcendentals"
title = "every software transcendental as an observable"
source = "test"

[states]
a = {}
b = {}
c = {}
d = {}

[rhs]
a = "0"
b = "0"
c = "0"
d = "0"

[observables]
sin_a = "sin(a)"
cos_a = "cos(a)"
exp_b = "exp(b)"
log_c = "log(c)"
tanh_d = "tanh(d)"
pow_cd = "c ^ (d / 7)"
"#;

/// Oracle: Rust's std (`sin cos exp ln tanh powf`). The f64 software implementations of
/// the generated WGSL agree to 1e-14 relative (plus 1e-16 absolute for sin and cos; for
/// a^b, 1e-14 (1 + |b ln a|)) over wide argument ranges, including subnormal and huge
/// logarithm arguments.
#[test]
fn f64_software_transcendentals_match_rust_std_on_the_gpu() {
    let ctx = gpu();
    let m = model::from_toml("transcendentals.toml", TRANSCENDENTALS).unwrap();
    let mut r = Rng(33);
    let mut points = Vec::new();
    for k in 0..2000 {
        let a = match k % 4 {
            0 => r.uniform(-4.0, 4.0),
            1 => r.uniform(-1e3, 1e3),
            2 => r.uniform(-1e5, 1e5),
            _ => r.uniform(-1e-6, 1e-6),
        };
        let b = if k % 2 == 0 {
            r.uniform(-745.0, 709.0)
        } else {
            r.uniform(-2.0, 2.0)
        };
        let c = match k % 3 {
            0 => 10f64.powf(r.uniform(-307.0, 308.0)),
            1 => r.uniform(0.5, 2.0),
            _ => 5e-324 * r.uniform(1.0, 1e6),
        };
        let d = match k % 3 {
            0 => r.uniform(-30.0, 30.0),
            1 => r.uniform(-1e-4, 1e-4),
            _ => r.uniform(-1.0, 1.0),
        };
        points.push(ProbePoint {
            params: vec![],
            t: 0.0,
            x: vec![a, b, c, d],
            trig: [1.0, 0.0],
        });
    }
    let got = probe(ctx, &m, Precision::F64, &points).unwrap();
    let mut worst = [0.0f64; 6];
    for (p, g) in points.iter().zip(&got) {
        let [a, b, c, d] = [p.x[0], p.x[1], p.x[2], p.x[3]];
        let want = [a.sin(), a.cos(), b.exp(), c.ln(), d.tanh(), c.powf(d / 7.0)];
        for k in 0..6 {
            let abs = if k < 2 { 1e-16 } else { 0.0 };
            let err = (g.observables[k] - want[k]).abs();
            let same = g.observables[k] == want[k] || err <= abs;
            let rel = if same {
                0.0
            } else {
                err / want[k].abs().max(f64::MIN_POSITIVE)
            };
            // a^b = e^(b ln a): the rounding of b ln a is amplified by |b ln a|.
            let tol = if k == 5 {
                1e-14 * (1.0 + want[k].ln().abs())
            } else {
                1e-14
            };
            worst[k] = worst[k].max(rel / tol * 1e-14);
            assert!(
                rel < tol,
                "{}({:?}) = {} vs std {}",
                m.observables()[k].name.name,
                p.x,
                g.observables[k],
                want[k]
            );
        }
    }
    eprintln!("worst relative errors sin cos exp log tanh pow: {worst:?}");
}

/// Oracle: the CPU tape. For every bundled model, the generated f64 code on the GPU agrees
/// with it to 1e-12 (relative to the largest entry) at 200 random points near the defaults,
/// and the f32 code to 1e-3.
#[test]
fn generated_wgsl_of_every_bundled_model_on_the_gpu_equals_the_cpu_tape() {
    let ctx = gpu();
    let mut r = Rng(41);
    for (name, _) in BUNDLED {
        let m = model::bundled(name).unwrap();
        let points: Vec<ProbePoint> = (0..200)
            .map(|_| {
                let params: Vec<f64> = m
                    .defaults()
                    .iter()
                    .map(|d| d * r.uniform(0.9, 1.1))
                    .collect();
                let ev = m.evaluator(&params);
                let guess = ev.equilibrium_guess();
                let x: Vec<f64> = guess
                    .iter()
                    .map(|g| g + r.uniform(-0.3, 0.3) * g.abs().max(0.01))
                    .collect();
                let t = r.uniform(0.0, 10.0);
                let w = ev.frequency() * t;
                ProbePoint {
                    params,
                    t,
                    x,
                    trig: [w.cos(), w.sin()],
                }
            })
            .collect();
        for (precision, tol) in [(Precision::F64, 1e-12), (Precision::F32, 1e-3)] {
            let got = probe(ctx, &m, precision, &points).unwrap();
            for (p, g) in points.iter().zip(&got) {
                let mut ev = m.evaluator(&p.params);
                let ns = m.n_states();
                let (mut rhs, mut jac, mut obs) = (
                    vec![0.0; ns],
                    vec![0.0; ns * ns],
                    vec![0.0; m.observables().len()],
                );
                ev.deriv_table(p.t, &p.x, p.trig, &mut rhs);
                ev.jacobian(p.t, &p.x, &mut jac);
                ev.observe(p.t, &p.x, &mut obs);
                for (what, a, b) in [
                    ("rhs", &g.rhs, &rhs),
                    ("jacobian", &g.jacobian, &jac),
                    ("observables", &g.observables, &obs),
                ] {
                    let e = worst(a, b, 1e-6);
                    assert!(
                        e < tol,
                        "{name} {precision:?} {what} at {p:?}: {a:?} vs {b:?}"
                    );
                }
                if precision == Precision::F64 {
                    assert_eq!(g.status, ev.stop(p.t, &p.x).unwrap_or(0), "{name}");
                }
            }
        }
    }
}

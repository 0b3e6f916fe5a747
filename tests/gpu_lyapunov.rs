//! The GPU Lyapunov kernel (lavapipe in CI) against the equilibrium eigenvalues, MODEL.md
//! §7.3-7.9 and the f64 CPU backend, directly (`gpu::run_model_lyapunov` on the bundled
//! maglev model files) and through the chaos
//! map's per-cell function (`compute_model_cells`).

use crate::common::maglev_oracle::{Maglev, State};
use crate::common::{
    assert_windows_match_oracle, bounded, exact_linear_exponent, gpu, lyapunov_spec, params,
    two_trajectory_exponent, window_starts, KD_CRIT,
};
use maglev_bif::analysis::lyapunov::{largest_lyapunov, Class, Lyapunov, LyapunovSpec};
use maglev_bif::analysis::stability::max_real_eigenvalue;
use maglev_bif::engine::{compute_model_cells, CellResult, ModelJob};
use maglev_bif::engine::{Engine, Precision};
use maglev_bif::gpu::{run_model_lyapunov, ModelCells, ModelTangent, Tuning};
use maglev_bif::model::{Params, Stop, Variant};
use maglev_bif::plots::RunContext;
use maglev_bif::sweep::Progress;
use maglev_bif::Error;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Every (cell, initial state) of the bundled model file of `variant` on the GPU: instance i
/// is cell `i / x0.len()` from `x0[i % x0.len()]` at tau = 0.
fn gpu_try(
    precision: Precision,
    tuning: Tuning,
    variant: Variant,
    cells: &[Params],
    x0: &[State],
    spec: &LyapunovSpec,
    progress: &Progress,
) -> Result<Vec<ModelTangent>, Error> {
    let model = variant.model();
    let values: Vec<f64> = cells.iter().flat_map(|p| p.values_for(model)).collect();
    let x0: Vec<f64> = x0.iter().flat_map(|s| s.iter().copied()).collect();
    let run = ModelCells {
        model,
        cells: &values,
        x0: &x0,
        sample_interval: 0.0,
        spec,
    };
    run_model_lyapunov(gpu(), precision, &tuning, &run, progress)
}

fn gpu_run(
    precision: Precision,
    tuning: Tuning,
    variant: Variant,
    cells: &[Params],
    x0: &[State],
    spec: &LyapunovSpec,
) -> Vec<ModelTangent> {
    gpu_try(
        precision,
        tuning,
        variant,
        cells,
        x0,
        spec,
        &Progress::hidden(),
    )
    .unwrap()
}

/// `gpu_run` with the default tuning, every cell from rest.
fn gpu_from_rest(
    precision: Precision,
    variant: Variant,
    cells: &[Params],
    spec: &LyapunovSpec,
) -> Vec<ModelTangent> {
    let rest = [State::zeros()];
    gpu_run(precision, Tuning::default(), variant, cells, &rest, spec)
}

fn cpu_one(variant: Variant, p: &Params, s0: State, spec: &LyapunovSpec) -> Lyapunov {
    let m = variant.model();
    largest_lyapunov(m, &p.values_for(m), s0.as_slice(), 0.0, spec).unwrap()
}

const PRECISIONS: [Precision; 2] = [Precision::F32, Precision::F64];

/// Oracle: with k3 = 0 the tangent dynamics is the equilibrium linearisation whatever the
/// forcing, so the exponent is the largest real part of the equilibrium eigenvalues
/// (`analysis::stability`, a Schur decomposition; MODEL.md §7.1 prints -1.19687 1/s for the
/// default set). The full model at rest (F0 = 0) has the same linearisation. Both complex
/// pairs make one tangent vector's log-growth oscillate, so the window is long (8000
/// periods) for 1e-3.
#[test]
fn linear_case_exponent_equals_the_largest_eigenvalue_real_part() {
    let sp = lyapunov_spec(50, 200, 8000);
    let lin = [
        params(&[("k3", 0.0)]),
        params(&[("k3", 0.0), ("kp", 12000.0)]),
    ];
    let full = [params(&[("F0", 0.0)])];
    assert!((max_real_eigenvalue(&lin[0]) + 1.19687).abs() < 1e-5);
    for precision in PRECISIONS {
        for (variant, cells) in [(Variant::Linearized, &lin[..]), (Variant::Full, &full[..])] {
            let r = gpu_from_rest(precision, variant, cells, &sp);
            for (p, i) in cells.iter().zip(&r) {
                let want = max_real_eigenvalue(p);
                let (lle, per_s, class) = bounded(&i.lyapunov);
                let rel = (per_s - want).abs() / want.abs();
                assert!(rel < 1e-3, "{precision:?} {variant:?}: {per_s} vs {want}");
                // Per unit tau: over w0 = sqrt(k1/m1) = 18.25742 1/s (MODEL.md §3, §6).
                let rel_tau = (lle * 18.25742 - want).abs() / want.abs();
                assert!(rel_tau < 1e-3, "{precision:?} {variant:?}: {lle} per tau");
                assert_eq!(class, Class::Period(1));
            }
        }
    }
}

/// Oracle: the exact RK4 period map of the linear case (`exact_linear_exponent`; no tangent
/// code), as for the CPU in tests/lyapunov.rs: at rest with F0 = 0 the tangent grows exactly
/// as that map's powers, here over 40 + 200 periods, growing (kd = kd_crit - 0.5) and
/// decaying (default kd), both models. A period counted twice or lost at either end of the
/// window (as when one renormalisation in ten is skipped) moves the exponent by about 2 %;
/// allowed: 1e-9 in f64 (measured 1.3e-13), 5e-5 in f32 (measured 9e-6).
#[test]
fn linear_tangent_growth_equals_the_exact_rk4_period_map() {
    let sp = lyapunov_spec(100, 40, 200);
    let cells: Vec<Params> = [KD_CRIT - 0.5, -0.9]
        .iter()
        .map(|&kd| params(&[("F0", 0.0), ("kd", kd)]))
        .collect();
    for precision in PRECISIONS {
        let tol = if precision == Precision::F64 {
            1e-9
        } else {
            5e-5
        };
        for variant in [Variant::Linearized, Variant::Full] {
            let r = gpu_from_rest(precision, variant, &cells, &sp);
            for (p, i) in cells.iter().zip(&r) {
                let want = exact_linear_exponent(p, 100, 40, 200);
                let (lle, _, _) = bounded(&i.lyapunov);
                assert!(
                    (lle - want).abs() < tol * want.abs(),
                    "{precision:?} {variant:?} kd {}: {lle} vs {want}",
                    p.get("kd").unwrap()
                );
            }
        }
    }
}

/// Oracle: MODEL.md §7's two-trajectory estimate (`two_trajectory_exponent`: the CPU's
/// one-period map only, no tangent code) on the same six consecutive 300-period windows, as
/// for the CPU in tests/lyapunov.rs. f64 on the GPU follows the orbit closely enough to pair
/// the windows (f32 does not: chaotic orbits separate), so at kp = 4500 and 7590 the mean of
/// the per-window differences lies within four standard errors of their spread plus 1e-5 of
/// the exponent, a band below 0.1 % of the mean exponent: a 1 % bias fails.
#[test]
fn chaotic_exponents_match_the_two_trajectory_estimate_window_by_window() {
    for kp in [4500.0, 7590.0] {
        let p = params(&[("kp", kp)]);
        let m = Maglev::new(Variant::Linearized, &p);
        let starts = window_starts(&m, 200, 500, 300, 6);
        let r = gpu_run(
            Precision::F64,
            Tuning::default(),
            Variant::Linearized,
            std::slice::from_ref(&p),
            &starts,
            &lyapunov_spec(200, 0, 300),
        );
        let (mut exponents, mut diff) = (Vec::new(), Vec::new());
        for (s0, i) in starts.iter().zip(&r) {
            let (lle, _, _) = bounded(&i.lyapunov);
            exponents.push(lle);
            diff.push(lle - two_trajectory_exponent(&m, *s0, 200, 300));
        }
        assert_windows_match_oracle(kp, &exponents, &diff);
    }
}

/// Oracle: MODEL.md §7.3/§7.4 (an independent two-trajectory estimate): kp = 4500 chaotic
/// with LLE +0.04..+0.09, kp = 7590 chaotic and clearly positive, kp = 7640 period 2 (§7.9)
/// with a negative exponent; and the f64 CPU backend, which f64 on the GPU follows operation
/// for operation (to 1e-9 here even on the chaotic orbits over this window).
#[test]
fn chaotic_points_are_positive_and_kp_7640_is_period_two() {
    let cells: Vec<Params> = [4500.0, 7590.0, 7640.0]
        .iter()
        .map(|&kp| params(&[("kp", kp)]))
        .collect();
    let sp = lyapunov_spec(200, 1000, 1000);
    for precision in PRECISIONS {
        let r = gpu_from_rest(precision, Variant::Linearized, &cells, &sp);
        let (lle, per_s, class) = bounded(&r[0].lyapunov);
        assert_eq!(class, Class::Chaotic, "{precision:?} kp 4500");
        assert!(
            (0.04..=0.09).contains(&lle) && per_s > 0.0,
            "{precision:?} kp 4500: {lle}"
        );
        let (lle, _, class) = bounded(&r[1].lyapunov);
        assert!(
            class == Class::Chaotic && lle > 3e-3,
            "{precision:?} kp 7590: {lle}"
        );
        let (lle, _, class) = bounded(&r[2].lyapunov);
        assert_eq!(class, Class::Period(2), "{precision:?} kp 7640");
        assert!(lle < -1e-3, "{precision:?} kp 7640: {lle}");
        if precision == Precision::F64 {
            for (p, i) in cells.iter().zip(&r) {
                let (want, _, class) =
                    bounded(&cpu_one(Variant::Linearized, p, State::zeros(), &sp));
                let (got, _, gclass) = bounded(&i.lyapunov);
                assert!((got - want).abs() < 1e-9 * want.abs(), "{got} vs {want}");
                assert_eq!(gclass, class);
            }
        }
    }
}

/// The 32 x 32 map: kp 4000-13000 x kd -2..2 from rest (chaotic, P1..P12 and longer
/// orbits, a few divergent cells), h = T/100, 200 + 200 periods.
fn map_cells() -> Vec<Params> {
    (0..32)
        .flat_map(|j| {
            (0..32).map(move |i| {
                let kp = 4000.0 + 9000.0 * i as f64 / 31.0;
                let kd = -2.0 + 4.0 * j as f64 / 31.0;
                params(&[("kp", kp), ("kd", kd)])
            })
        })
        .collect()
}

/// The map's cells from rest on the linearised model, each cell at `spec`.
fn on(engine: &Engine, cells: &[Params], spec: &LyapunovSpec) -> Vec<CellResult> {
    let model = Variant::Linearized.model();
    let values: Vec<f64> = cells.iter().flat_map(|p| p.values_for(model)).collect();
    let job = ModelJob {
        model,
        x0: &[0.0; 4],
        sample_interval: 0.0,
        spec,
        attractor_tol: 1e-3,
    };
    compute_model_cells(&values, &job, engine, &RunContext::default())
        .unwrap()
        .results
}

fn gpu_engine(precision: Precision) -> Engine {
    Engine::Gpu {
        ctx: gpu().clone(),
        precision,
        tuning: Tuning::default(),
    }
}

/// Oracle: the f64 CPU backend over the 32 x 32 map (both classes substantial: at least 10 %
/// chaotic and 40 % periodic cells). f32 on the GPU is not bitwise comparable and chaotic
/// orbits separate point by point, so the claims are statistical: the sign of the exponent
/// (a cell within the dead band on either side counts as agreeing; stopped cells must be
/// stopped on both) in at least 95 % of the cells, the detected period in at least 95 % of
/// the non-chaotic bounded cells. f64 runs the CPU's operations: every non-chaotic cell has
/// the CPU's period, and periodic cells its exponent to 1e-9 relative.
#[test]
fn map_agrees_with_the_cpu_in_sign_and_period() {
    let cells = map_cells();
    let sp = lyapunov_spec(100, 200, 200);
    let cpu = on(&Engine::Cpu, &cells, &sp);
    let n = cells.len();
    let chaotic = cpu.iter().filter(|c| c.class == Class::Chaotic).count();
    let periodic = cpu.iter().filter(|c| c.period().is_some()).count();
    assert!(
        chaotic * 10 >= n && periodic * 10 >= 4 * n,
        "{chaotic} chaotic, {periodic} periodic"
    );
    let db = sp.dead_band;
    let sign = |x: f64| (x > db) as i32 - (x < -db) as i32;
    for precision in PRECISIONS {
        let gpu = on(&gpu_engine(precision), &cells, &sp);
        let mut signs = 0;
        let (mut periods, mut non_chaotic) = (0, 0);
        for (g, c) in gpu.iter().zip(&cpu) {
            let agree = match (g.lle.is_nan(), c.lle.is_nan()) {
                (true, true) => true,
                (false, false) => {
                    sign(g.lle) == sign(c.lle) || sign(g.lle) == 0 || sign(c.lle) == 0
                }
                _ => false,
            };
            signs += agree as usize;
            if !c.lle.is_nan() && c.class != Class::Chaotic {
                non_chaotic += 1;
                periods += (g.period() == c.period()) as usize;
                if precision == Precision::F64 {
                    assert_eq!(g.class, c.class);
                    if c.period().is_some() {
                        assert!(
                            (g.lle - c.lle).abs() < 1e-9 * c.lle.abs(),
                            "{} vs {}",
                            g.lle,
                            c.lle
                        );
                    }
                }
            }
        }
        assert!(
            signs * 100 >= 95 * n,
            "{precision:?}: sign agrees in {signs} of {n}"
        );
        assert!(
            periods * 100 >= 95 * non_chaotic,
            "{precision:?}: period agrees in {periods} of {non_chaotic}"
        );
    }
}

/// Oracle: the same run split differently. Batches of 64 instances, odd dispatch lengths
/// (97 steps, not aligned to periods), 1 or 2 lanes per invocation and workgroups folded into
/// a second dimension reproduce the default run bit for bit, divergent instances (kp = 3000)
/// and two initial states per cell included.
#[test]
fn batches_chunks_and_lanes_do_not_change_results() {
    let cells: Vec<Params> = (0..40)
        .map(|i| params(&[("kp", 3000.0 + 250.0 * i as f64)]))
        .collect();
    let x0 = [State::zeros(), State::new(10.0, 0.0, -10.0, 0.0)];
    let sp = lyapunov_spec(64, 30, 40);
    let run = |t: Tuning| gpu_run(Precision::F32, t, Variant::Linearized, &cells, &x0, &sp);
    let base = run(Tuning::default());
    assert!(base
        .iter()
        .any(|i| matches!(i.lyapunov, Lyapunov::Stopped { .. })));
    assert!(base
        .iter()
        .any(|i| matches!(i.lyapunov, Lyapunov::Bounded(_))));
    for t in [
        Tuning {
            batch: Some(64),
            steps_per_dispatch: Some(97),
            lanes: Some(1),
            workgroups_per_dim: Some(1),
            workgroup: Some(32),
        },
        Tuning {
            steps_per_dispatch: Some(1000),
            lanes: Some(2),
            ..Tuning::default()
        },
        // Workgroups larger than a batch (64 instances in one 256-invocation group).
        Tuning {
            batch: Some(64),
            workgroup: Some(256),
            ..Tuning::default()
        },
    ] {
        assert_eq!(run(t), base, "{t:?}");
    }
}

/// Oracle: MODEL.md §7.3 (kp = 3000 diverges from rest) and §7.6 (the full model reaches the
/// rail at 200 kN, oscillates at 30 kN), and the f64 CPU backend: the same status at the same
/// time; the bounded full-model cells with the CPU's exponent to 1e-8 relative in f64 (the
/// the model's exact Jacobian on both sides, evaluated by different code) and 1e-4 in f32.
#[test]
fn stops_and_the_full_model_match_the_cpu() {
    let sp = lyapunov_spec(200, 100, 100);
    let lin = [params(&[("kp", 3000.0)])];
    let full: Vec<Params> = [3e4, 1e5, 2e5]
        .iter()
        .map(|&f| params(&[("F0", f)]))
        .collect();
    for precision in PRECISIONS {
        for (variant, cells) in [(Variant::Linearized, &lin[..]), (Variant::Full, &full[..])] {
            let r = gpu_from_rest(precision, variant, cells, &sp);
            for (p, i) in cells.iter().zip(&r) {
                match (i.lyapunov, cpu_one(variant, p, State::zeros(), &sp)) {
                    (Lyapunov::Stopped { stop, t }, Lyapunov::Stopped { stop: s, t: tc }) => {
                        assert_eq!(stop, s);
                        assert!((t - tc).abs() < 1e-9 * tc, "{t} vs {tc}");
                        assert_eq!((&i.lo[..], &i.hi[..]), (&[0.0; 4][..], &[0.0; 4][..]));
                    }
                    (Lyapunov::Bounded(g), Lyapunov::Bounded(c)) => {
                        let tol = if precision == Precision::F64 {
                            1e-8
                        } else {
                            1e-4
                        };
                        assert!((g.lle - c.lle).abs() < tol * c.lle.abs(), "{g:?} vs {c:?}");
                        assert_eq!(g.class, c.class);
                    }
                    (g, c) => panic!("{precision:?} {variant:?}: {g:?} vs {c:?}"),
                }
            }
            let kinds: Vec<Class> = r.iter().map(|i| i.lyapunov.class()).collect();
            match variant {
                Variant::Linearized => assert_eq!(kinds, [Class::Diverged]),
                Variant::Full => {
                    assert_eq!(kinds, [Class::Period(1), Class::Period(1), Class::Contact]);
                    assert!(matches!(
                        r[2].lyapunov,
                        Lyapunov::Stopped {
                            stop: Stop::Contact,
                            ..
                        }
                    ));
                }
            }
        }
    }
}

/// Oracle: the kernel's documented limits (forcing table of 2048 steps, 4096 compared
/// periods) and the cancel flag, on the GPU and through a chaos map scene, where the field
/// is named as the scene writes it.
#[test]
fn gpu_limits_name_the_field_and_cancel_interrupts() {
    let cells = [Params::default()];
    let run = |sp: &LyapunovSpec, progress: &Progress| {
        gpu_try(
            Precision::F32,
            Tuning::default(),
            Variant::Linearized,
            &cells,
            &[State::zeros()],
            sp,
            progress,
        )
    };
    let job = |sp: &LyapunovSpec| run(sp, &Progress::hidden());
    let field = |r: Result<Vec<ModelTangent>, Error>| match r {
        Err(Error::OutOfRange { field, .. }) => field,
        other => panic!("{other:?}"),
    };
    assert_eq!(field(job(&lyapunov_spec(4000, 1, 10))), "steps_per_period");
    let mut sp = lyapunov_spec(100, 1, 10000);
    sp.max_period = 5000;
    assert_eq!(field(job(&sp)), "max_period");
    let progress = Progress {
        visible: false,
        cancel: Some(Arc::new(AtomicBool::new(true))),
    };
    let r = run(&lyapunov_spec(100, 1, 10), &progress);
    assert!(matches!(r, Err(Error::Interrupted)), "{r:?}");

    let text = r#"
title = "too fine"
output = "fine"
backend = "gpu"
[plot]
kind = "chaos_map"
x = { param = "kp", range = [7000.0, 8000.0], steps = 2 }
y = { param = "kd", range = [-1.0, 1.0], steps = 2 }
steps_per_period = 4000
"#;
    let s = maglev_bif::scene::Scene::from_text("test", text, &[]).unwrap();
    let e = maglev_bif::plots::build(&s, &RunContext::default()).unwrap_err();
    assert!(e.to_string().contains("plot.steps_per_period"), "{e}");
    // Under `auto` the map the GPU cannot run goes to the CPU instead, saying why.
    let auto =
        maglev_bif::scene::Scene::from_text("test", &text.replace("\"gpu\"", "\"auto\""), &[]);
    let r = maglev_bif::plots::build(&auto.unwrap(), &RunContext::default()).unwrap();
    assert!(
        r.summary
            .iter()
            .any(|l| l.starts_with("backend auto: cpu") && l.contains("plot.steps_per_period")),
        "{:?}",
        r.summary
    );
}

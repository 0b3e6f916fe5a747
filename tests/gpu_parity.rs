//! The GPU orbit kernel (lavapipe in CI) against the f64 CPU backend and MODEL.md §7.9.

use crate::common::gpu;
use crate::common::{maglev_sweep, observable as obs_index};
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::engine::{Engine, Precision};
use maglev_bif::gpu::Tuning;
use maglev_bif::model::{param_index, Params, Variant};
use maglev_bif::sweep::{Axis, OrbitMeasure, OrbitResult, Progress, Status, Sweep, X0};
use maglev_bif::Error;
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};

fn engine(precision: Precision) -> Engine {
    tuned(precision, Tuning::default())
}

fn tuned(precision: Precision, tuning: Tuning) -> Engine {
    Engine::Gpu {
        ctx: gpu().clone(),
        precision,
        tuning,
    }
}

fn kp_sweep(lo: f64, hi: f64, steps: u32, x0: X0) -> Sweep {
    let kp = Axis::new(param_index("kp").unwrap(), lo, hi, steps);
    maglev_sweep(Variant::Linearized, &Params::default(), kp, x0)
}

fn measure(observable: &str, n: u32, transient: u32, samples: u32, tail: u32) -> OrbitMeasure {
    OrbitMeasure {
        strobe: Strobe {
            steps_per_period: n,
            transient_periods: transient,
            samples,
        },
        observable: obs_index(observable),
        bins: 64,
        y_range: None,
        tail,
    }
}

fn run(e: &Engine, s: &Sweep, m: &OrbitMeasure) -> OrbitResult {
    e.run_orbits(s, m, &Progress::hidden()).unwrap()
}

/// Largest |a - b| over the tails of instance i, relative to the largest |value|.
fn tail_rel_diff(a: &OrbitResult, b: &OrbitResult, i: usize) -> f64 {
    let scale = b.tail[i]
        .iter()
        .fold(0.0f64, |m, y| m.max(y.abs()))
        .max(1e-300);
    let d = a.tail[i]
        .iter()
        .zip(&b.tail[i])
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    d / scale
}

/// Scale of each stroboscopic observable (u, u', v, v') at a fixed point `w`: the displacement
/// for u and v, Omega times it for the velocities. f32 rounds a velocity relative to its size
/// over the orbit (about Omega times the displacement), not to its value at the strobe phase,
/// which can pass near zero (v' = -0.4555 at kp = 9000 while |v| Omega = 63).
fn observable_scales(w: &[f64; 4]) -> [f64; 4] {
    let omega = Params::default().get("Omega").unwrap();
    [
        w[0].abs(),
        omega * w[0].abs(),
        w[2].abs(),
        omega * w[2].abs(),
    ]
}

/// Oracle: MODEL.md §7.9 (kp = 9000 and 12000 are P1 with the given stroboscopic points)
/// and the f64 CPU backend. f32 on the GPU agrees with the CPU to 1e-5 of each observable's
/// own scale (measured: at most 2.4e-6), and with MODEL.md to its printed precision (half a
/// unit of the 4th decimal) plus that same f32 allowance.
#[test]
fn gpu_f32_matches_cpu_and_model_md_at_p1_points() {
    let want: [[f64; 4]; 2] = [
        [16.8263, 2.9437, -18.5548, -0.4555],
        [9.2533, 0.7634, -9.6425, 0.5834],
    ];
    // Columns kp = 9000 and 12000, 1000 transient periods, h = T/400 as in §7.9.
    let s = kp_sweep(9000.0, 12000.0, 2, X0::Rest);
    let obs = ["u", "du", "v", "dv"];
    for (k, obs) in obs.into_iter().enumerate() {
        let m = measure(obs, 400, 1000, 8, 8);
        let g = run(&engine(Precision::F32), &s, &m);
        let c = run(&Engine::Cpu, &s, &m);
        for (col, w) in want.iter().enumerate() {
            let f32_tol = 1e-5 * observable_scales(w)[k];
            assert_eq!(g.status[col], Status::Ok);
            assert_eq!(g.apparent_period(col), Some(1), "{obs:?} {:?}", g.tail[col]);
            let (gv, cv) = (*g.tail[col].last().unwrap(), *c.tail[col].last().unwrap());
            assert!(
                (gv - w[k]).abs() < 0.5e-4 + f32_tol,
                "{obs:?} col {col}: gpu {gv}, MODEL.md {}",
                w[k]
            );
            assert!(
                (gv - cv).abs() < f32_tol,
                "{obs:?} col {col}: gpu {gv} cpu {cv}"
            );
        }
    }
}

/// Oracle: MODEL.md §7.9, the P2 alternation u_P = 27.0194 / 1.0384 at kp = 7640: the CPU
/// (f64) rounds to the printed values (half a unit of the 4th decimal), f32 on the GPU is
/// allowed 1e-5 of |u| more (its samples scatter by 6e-5 around the CPU's).
#[test]
fn period_two_alternation_at_kp_7640_on_gpu_and_cpu() {
    let s = kp_sweep(7640.0, 7640.0, 1, X0::Rest);
    let m = measure("u", 400, 1000, 8, 8);
    for (e, f32_allowance) in [(engine(Precision::F32), 1e-5 * 27.0194), (Engine::Cpu, 0.0)] {
        let tol = 0.5e-4 + f32_allowance;
        let r = run(&e, &s, &m);
        assert_eq!(
            r.apparent_period(0),
            Some(2),
            "{}: {:?}",
            e.describe(),
            r.tail[0]
        );
        let t = &r.tail[0];
        let (hi, lo) = (t[7].max(t[6]), t[7].min(t[6]));
        assert!((hi - 27.0194).abs() <= tol, "{}: high {hi}", e.describe());
        assert!((lo - 1.0384).abs() <= tol, "{}: low {lo}", e.describe());
        let settled = 2.0 * f32_allowance + 1e-9 * 27.0194;
        assert!((t[5] - t[7]).abs() <= settled, "alternation: {t:?}");
    }
}

/// 256 columns across kp 7700-13000 from rest (P1, P2, P3 and quasi-periodic bands,
/// MODEL.md §7.3), h = T/200, on the CPU backend (computed once for two tests).
fn wide_sweep() -> (Sweep, OrbitMeasure) {
    (
        kp_sweep(7700.0, 13000.0, 256, X0::Rest),
        measure("u", 200, 600, 64, 64),
    )
}

fn wide_cpu() -> &'static OrbitResult {
    static R: OnceLock<OrbitResult> = OnceLock::new();
    R.get_or_init(|| {
        let (s, m) = wide_sweep();
        run(&Engine::Cpu, &s, &m)
    })
}

/// Oracle: the f64 CPU backend; f32 is not bitwise comparable, so the claim is statistical:
/// the apparent period (distinct stroboscopic points) agrees in at least 95 % of columns.
#[test]
fn apparent_period_agrees_with_cpu_in_95_percent_of_256_columns() {
    let (s, m) = wide_sweep();
    let g = run(&engine(Precision::F32), &s, &m);
    let c = wide_cpu();
    let agree = (0..256)
        .filter(|&i| g.apparent_period(i) == c.apparent_period(i))
        .count();
    let periodic = (0..256).filter(|&i| c.apparent_period(i).is_some()).count();
    assert!(agree >= 244, "agree in {agree} of 256 columns");
    // Not vacuous: most of this range is periodic, with more than one period class.
    assert!(periodic > 128, "{periodic} periodic columns");
    let p2 = (0..256)
        .filter(|&i| c.apparent_period(i) == Some(2))
        .count();
    assert!(p2 > 10 && p2 < periodic, "{p2} P2 columns of {periodic}");
}

/// Oracle: the f64 CPU backend. f64 on the GPU runs the same operations in the same order
/// (forcing from the same table), so periodic columns must agree to 1e-10 relative.
#[test]
fn gpu_f64_matches_cpu_to_1e10_on_periodic_columns() {
    let (s, m) = wide_sweep();
    let g = run(&engine(Precision::F64), &s, &m);
    let c = wide_cpu();
    assert_eq!(g.status, c.status);
    let mut checked = 0;
    for i in (0..256).filter(|&i| c.apparent_period(i).is_some()) {
        assert!(
            tail_rel_diff(&g, c, i) < 1e-10,
            "column {i}: {:?} vs {:?}",
            g.tail[i],
            c.tail[i]
        );
        checked += 1;
    }
    assert!(checked > 128);
}

/// kp 3000-4500 crosses the divergence boundary near 3750 (MODEL.md §7.3): a mix of
/// diverging and bounded instances, four initial states per column.
fn boundary_sweep(columns: u32) -> Sweep {
    let x0 = X0::Grid {
        lo: vec![-2.0, 0.0, -2.0, 0.0],
        hi: vec![2.0, 0.0, 2.0, 0.0],
        counts: vec![2, 1, 2, 1],
    };
    kp_sweep(3000.0, 4500.0, columns, x0)
}

/// Oracle: counting. Stopped instances are never drawn, so the histogram holds columns x
/// ICs x samples minus every sample of the stopped instances (those they took before the
/// stop included: the GPU takes these back out by running them again). The range is wide
/// enough for every bounded orbit (MODEL.md §7.9: |u| < 145), so nothing completed falls
/// outside. On f64 the GPU's statuses and histogram equal the CPU's.
#[test]
fn histogram_total_is_all_samples_minus_those_of_stopped_instances() {
    let s = boundary_sweep(16);
    let mut m = measure("u", 100, 0, 48, 4);
    m.y_range = Some((-400.0, 400.0));
    let cpu = run(&Engine::Cpu, &s, &m);
    for e in [engine(Precision::F32), engine(Precision::F64), Engine::Cpu] {
        let r = run(&e, &s, &m);
        let stopped: Vec<usize> = (0..r.status.len())
            .filter(|&i| r.status[i] != Status::Ok)
            .collect();
        assert!(
            !stopped.is_empty() && stopped.len() < r.status.len(),
            "{}",
            e.describe()
        );
        let completed = (r.status.len() - stopped.len()) as u64;
        assert_eq!(r.histogram_total(), completed * 48, "{}", e.describe());
        assert!(r.out_of_range.iter().all(|&o| o == 0), "{}", e.describe());
        // Not vacuous: some stopped instances took samples before they stopped.
        assert!(
            stopped.iter().any(|&i| r.samples_taken[i] > 0),
            "{}",
            e.describe()
        );
        for &i in &stopped {
            // From rest with no transient, sample j is taken after period j: a stop in
            // period p leaves exactly p samples.
            match r.status[i] {
                Status::Diverged { period } | Status::Event { period, .. } => {
                    assert_eq!(r.samples_taken[i], period, "{}", e.describe())
                }
                Status::Ok => unreachable!(),
            }
        }
        if !matches!(
            e,
            Engine::Gpu {
                precision: Precision::F32,
                ..
            }
        ) {
            assert_eq!(r.status, cpu.status, "{}", e.describe());
            assert_eq!(r.histogram, cpu.histogram, "{}", e.describe());
        }
    }
}

/// Oracle: the same run split differently. Batches of 64 instances, odd dispatch lengths
/// (97 steps, not aligned to periods), 1 or 2 lanes per invocation, workgroups of 32 to 256
/// invocations and workgroups folded into a second dispatch dimension must reproduce the
/// default run bit for bit, including divergence, the automatic range and the pilot binning.
#[test]
fn one_batch_equals_many_batches_chunks_and_lanes() {
    let s = boundary_sweep(75);
    let m = measure("v", 64, 20, 40, 8);
    let whole = run(&engine(Precision::F32), &s, &m);
    assert!(whole.status.iter().any(|st| *st != Status::Ok));
    for tuning in [
        Tuning {
            batch: Some(64),
            ..Tuning::default()
        },
        Tuning {
            steps_per_dispatch: Some(97),
            ..Tuning::default()
        },
        Tuning {
            lanes: Some(1),
            batch: Some(128),
            steps_per_dispatch: Some(1000),
            ..Tuning::default()
        },
        Tuning {
            lanes: Some(2),
            ..Tuning::default()
        },
        // 300 instances in 5 workgroups of 64, dispatched as 2 x 3.
        Tuning {
            lanes: Some(1),
            workgroups_per_dim: Some(2),
            ..Tuning::default()
        },
        // 300 instances in 10 workgroups of 32, dispatched as 4 x 3.
        Tuning {
            lanes: Some(1),
            workgroup: Some(32),
            workgroups_per_dim: Some(4),
            ..Tuning::default()
        },
        // Batches of 64 in workgroups of 256: most invocations past the batch end.
        Tuning {
            batch: Some(64),
            workgroup: Some(256),
            ..Tuning::default()
        },
        Tuning {
            workgroup: Some(128),
            ..Tuning::default()
        },
    ] {
        assert_eq!(
            run(&tuned(Precision::F32, tuning), &s, &m),
            whole,
            "{tuning:?}"
        );
    }
}

/// Oracle: MODEL.md §7.3 (kp <= 3750 diverges from rest). Every instance is reported as
/// diverged, none of its samples (some taken before the divergence) is binned, and nothing
/// non-finite is kept.
#[test]
fn divergent_columns_are_reported_and_never_binned() {
    let s = kp_sweep(3000.0, 3600.0, 8, X0::Rest);
    let m = measure("u", 100, 0, 400, 16);
    for e in [engine(Precision::F32), Engine::Cpu] {
        let r = run(&e, &s, &m);
        for i in 0..8 {
            assert!(
                matches!(r.status[i], Status::Diverged { .. }),
                "{}: {:?}",
                e.describe(),
                r.status[i]
            );
        }
        assert!(
            r.samples_taken.iter().any(|&t| t > 0),
            "samples before the divergence"
        );
        assert_eq!(
            r.histogram_total(),
            0,
            "{}: stopped instances are never drawn",
            e.describe()
        );
        assert!(r.y_range.0.is_finite() && r.y_range.1.is_finite());
        assert!(r
            .extent
            .iter()
            .flatten()
            .all(|(a, b)| a.is_finite() && b.is_finite()));
        assert!(r.tail.iter().flatten().all(|y| y.is_finite()));
        let c = r.column_summary(&s.x, 0);
        assert_eq!((c.ok, c.diverged), (0, 1));
    }
}

fn full_sweep(f0: f64) -> Sweep {
    let p = crate::common::params(&[("F0", f0)]);
    let kp = Axis::new(param_index("kp").unwrap(), 7600.0, 9000.0, 2);
    maglev_sweep(Variant::Full, &p, kp, X0::Rest)
}

/// Oracle: the f64 CPU backend at a small amplitude (F0 = 30 kN, MODEL.md §7.6: steady, far
/// from the rail): f32 to 1e-5 (its samples scatter by 2e-6 of |x| around the CPU's), f64
/// to 1e-10 relative, for the frame displacement in metres.
#[test]
fn full_model_on_gpu_matches_cpu_at_30_kn() {
    let s = full_sweep(3e4);
    let m = measure("x", 400, 300, 8, 8);
    let c = run(&Engine::Cpu, &s, &m);
    for (p, tol) in [(Precision::F32, 1e-5), (Precision::F64, 1e-10)] {
        let g = run(&engine(p), &s, &m);
        for i in 0..2 {
            assert_eq!(c.apparent_period(i), Some(1));
            assert_eq!(g.status[i], Status::Ok);
            assert!(
                tail_rel_diff(&g, &c, i) < tol,
                "{p:?} col {i}: {:?} vs {:?}",
                g.tail[i],
                c.tail[i]
            );
        }
    }
}

/// Oracle: MODEL.md §7.6 (at 200 kN the full model reaches the rail): contact on both, the
/// full model's event named `contact` in models/maglev_full.toml.
#[test]
fn full_model_reports_rail_contact_at_200_kn_on_gpu_and_cpu() {
    let s = full_sweep(2e5);
    let m = measure("gap", 400, 50, 8, 8);
    for e in [engine(Precision::F32), Engine::Cpu] {
        let r = run(&e, &s, &m);
        assert!(
            r.status
                .iter()
                .all(|st| matches!(st, Status::Event { code, .. } if s.model.status_name(*code) == "contact")),
            "{}: {:?}",
            e.describe(),
            r.status
        );
    }
}

/// Oracle: the f64 CPU backend; exercises every observable of the kernel (f64, same ops).
#[test]
fn every_observable_matches_cpu_in_f64() {
    let s = kp_sweep(9000.0, 12000.0, 3, X0::Rest);
    for obs in ["u", "du", "v", "dv", "x", "gap", "z2"] {
        let m = measure(obs, 100, 20, 6, 6);
        let (g, c) = (
            run(&engine(Precision::F64), &s, &m),
            run(&Engine::Cpu, &s, &m),
        );
        for i in 0..3 {
            assert!(
                tail_rel_diff(&g, &c, i) < 1e-10,
                "{obs:?}: {:?} vs {:?}",
                g.tail[i],
                c.tail[i]
            );
        }
    }
}

/// Oracle: the f64 CPU backend. Sweeping c0 with an explicit equilibrium current exercises
/// the shader's `coeffs_from_params` on another parameter and on the i0 override.
#[test]
fn swept_c0_with_explicit_i0_matches_cpu_in_f64() {
    let mut p = crate::common::params(&[("F0", 2e6)]);
    p.i0 = Some(30.5);
    let c0 = Axis::new(param_index("c0").unwrap(), 0.0095, 0.0105, 3);
    let s = maglev_sweep(Variant::Linearized, &p, c0, X0::Rest);
    let m = measure("gap", 200, 100, 6, 6);
    let (g, c) = (
        run(&engine(Precision::F64), &s, &m),
        run(&Engine::Cpu, &s, &m),
    );
    for i in 0..3 {
        assert_eq!(c.status[i], Status::Ok);
        assert!(
            tail_rel_diff(&g, &c, i) < 1e-10,
            "{:?} vs {:?}",
            g.tail[i],
            c.tail[i]
        );
    }
    // Not vacuous: the columns differ (c0 enters the coefficients and the gap).
    assert!((c.tail[0][5] - c.tail[2][5]).abs() > 1e-4 * c.tail[0][5].abs());
}

/// Continuation is the CPU's: the GPU refuses it with an error that names the remedy.
#[test]
fn continuation_is_refused_on_the_gpu() {
    let s = kp_sweep(9000.0, 12000.0, 3, X0::Continue);
    let m = measure("u", 100, 20, 6, 6);
    let e = engine(Precision::F32)
        .run_orbits(&s, &m, &Progress::hidden())
        .unwrap_err();
    assert!(
        matches!(&e, Error::Unsupported(msg) if msg.contains("--backend cpu")),
        "{e}"
    );
}

/// Oracle: the GPU forcing table's capacity (`gpu::layout::TABLE_LEN` half-step pairs); a
/// longer period is refused with the field named, and the context still works afterwards.
#[test]
fn steps_per_period_beyond_the_forcing_table_is_refused_on_the_gpu() {
    let s = kp_sweep(9000.0, 12000.0, 3, X0::Rest);
    let n = maglev_bif::gpu::layout::TABLE_LEN as u32 + 1;
    let e = engine(Precision::F32)
        .run_orbits(&s, &measure("u", n, 2, 6, 6), &Progress::hidden())
        .unwrap_err();
    assert!(e.to_string().contains("measure.steps_per_period"), "{e}");
    run(&engine(Precision::F32), &s, &measure("u", 100, 2, 6, 6));
}

/// A run whose cancel flag is set stops with `Interrupted` on both backends.
#[test]
fn cancelled_runs_are_interrupted() {
    let s = kp_sweep(9000.0, 12000.0, 3, X0::Rest);
    let m = measure("u", 100, 20, 6, 6);
    let p = Progress {
        visible: false,
        cancel: Some(Arc::new(AtomicBool::new(true))),
    };
    for e in [engine(Precision::F32), Engine::Cpu] {
        assert!(
            matches!(e.run_orbits(&s, &m, &p), Err(Error::Interrupted)),
            "{}",
            e.describe()
        );
    }
}

//! The GPU orbit kernel (lavapipe in CI) against the f64 CPU backend and MODEL.md §7.9.

use crate::common::gpu;
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::engine::{Engine, Precision};
use maglev_bif::gpu::Tuning;
use maglev_bif::model::{param_index, Params, State, Variant};
use maglev_bif::sweep::{Axis, Observable, OrbitMeasure, OrbitResult, Progress, Status, Sweep, X0};

fn engine(precision: Precision) -> Engine {
    Engine::Gpu {
        ctx: gpu().clone(),
        precision,
        tuning: Tuning::default(),
    }
}

fn kp_sweep(lo: f64, hi: f64, steps: u32, x0: X0) -> Sweep {
    Sweep {
        variant: Variant::Linearized,
        base: Params::default(),
        x: Axis {
            param: param_index("kp").unwrap(),
            lo,
            hi,
            steps,
        },
        x0,
    }
}

fn measure(
    observable: Observable,
    n: u32,
    transient: u32,
    samples: u32,
    tail: u32,
) -> OrbitMeasure {
    OrbitMeasure {
        strobe: Strobe {
            steps_per_period: n,
            transient_periods: transient,
            samples,
        },
        observable,
        bins: 64,
        y_range: None,
        tail,
    }
}

fn run(e: &Engine, s: &Sweep, m: &OrbitMeasure) -> OrbitResult {
    e.run_orbits(s, m, &Progress::hidden()).unwrap()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// Oracle: MODEL.md §7.9 (kp = 9000 and 12000 are P1 with the given stroboscopic points)
/// and the f64 CPU backend; f32 on the GPU must agree to 1e-3 relative.
#[test]
fn gpu_f32_matches_cpu_and_model_md_at_p1_points() {
    let want: [[f64; 4]; 2] = [
        [16.8263, 2.9437, -18.5548, -0.4555],
        [9.2533, 0.7634, -9.6425, 0.5834],
    ];
    // Columns kp = 9000 and 12000 (two steps), 1000 transient periods, h = T/400 as in §7.9.
    let s = kp_sweep(9000.0, 12000.0, 2, X0::Rest);
    for (k, obs) in [Observable::U, Observable::Du, Observable::V, Observable::Dv]
        .into_iter()
        .enumerate()
    {
        let m = measure(obs, 400, 1000, 8, 8);
        let g = run(&engine(Precision::F32), &s, &m);
        let c = run(&Engine::Cpu, &s, &m);
        for col in 0..2 {
            let scale = want[col].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            assert_eq!(g.status[col], Status::Ok);
            assert_eq!(
                g.apparent_period(col),
                Some(1),
                "{obs:?} col {col}: {:?}",
                g.tail[col]
            );
            let (gv, cv) = (*g.tail[col].last().unwrap(), *c.tail[col].last().unwrap());
            assert!(
                rel(gv, cv, scale) < 1e-3,
                "{obs:?} col {col}: gpu {gv} cpu {cv}"
            );
            assert!(
                rel(gv, want[col][k], scale) < 1e-3,
                "{obs:?} col {col}: gpu {gv}"
            );
        }
    }
}

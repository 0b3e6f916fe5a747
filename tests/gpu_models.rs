//! The generated kernels for every bundled model: orbit sweeps on the GPU against a CPU RK4
//! written here on the model's `Evaluator` (the oracle: the model's tape in f64, the RK4
//! formulas and the forcing values computed independently of `src/gpu` and `src/integrate`).

use crate::common::gpu;
use maglev_bif::analysis::orbit::Strobe;
use maglev_bif::engine::Precision;
use maglev_bif::gpu::{run_model_orbits, ModelSweep, Tuning};
use maglev_bif::model::{self, Model, BUNDLED};
use maglev_bif::sweep::{OrbitMeasure, Progress};

/// One model's sweep: the swept parameter and its range, the base values it changes, the
/// time between samples when autonomous, steps per sample and the number of samples after
/// a transient of `TRANSIENT`.
struct Case {
    param: &'static str,
    range: [f64; 2],
    set: &'static [(&'static str, f64)],
    interval: f64,
    n: u32,
    samples: u32,
}

/// The sweep of each bundled model, short enough that chaotic runs (Lorenz, Rossler,
/// Duffing) amplify f32 rounding by at most ~1e2.
fn case(name: &str) -> Case {
    let c = |param, range, set, interval, n, samples| Case {
        param,
        range,
        set,
        interval,
        n,
        samples,
    };
    match name {
        "maglev_linearized" => c("kp", [7600.0, 7700.0], &[], 0.0, 64, 8),
        // 30 kN: the full model stays off the rail.
        "maglev_full" => c("kp", [7600.0, 7700.0], &[("F0", 3e4)], 0.0, 64, 8),
        "lorenz" => c("rho", [24.0, 32.0], &[], 0.1, 10, 8),
        "rossler" => c("c", [4.0, 6.0], &[], 0.5, 25, 8),
        "duffing" => c("gamma", [0.3, 0.5], &[], 0.0, 64, 3),
        "van_der_pol" => c("A", [1.0, 1.4], &[], 0.0, 200, 3),
        "ems_1dof" => c("kp", [5000.0, 7000.0], &[], 0.01, 100, 8),
        other => panic!("no sweep case for bundled model {other}: add one"),
    }
}

const TRANSIENT: u32 = 2;
const COLUMNS: usize = 4;

/// cos and sin of the forcing phase 2 pi m / (2 N) (1 and 0 for an autonomous model).
fn trig(m: &Model, k2: u32, n: u32) -> [f64; 2] {
    if !m.is_forced() {
        return [1.0, 0.0];
    }
    let ph = 2.0 * std::f64::consts::PI * (k2 % (2 * n)) as f64 / (2 * n) as f64;
    [ph.cos(), ph.sin()]
}

/// The oracle: samples of observable `obs` after each period past the transient, by RK4
/// steps h = T / N from (0, x0) with the forcing at the start, middle and end of each step;
/// `None` when the model stops the run.
fn cpu_samples(
    m: &Model,
    values: &[f64],
    x0: &[f64],
    (interval, n, samples): (f64, u32, u32),
    obs: usize,
) -> Option<Vec<f64>> {
    let mut ev = m.evaluator(values);
    let period = match m.is_forced() {
        true => 2.0 * std::f64::consts::PI / ev.frequency(),
        false => interval,
    };
    let (h, ns) = (period / n as f64, m.n_states());
    let half = 0.5 * h;
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4) =
        (vec![0.0; ns], vec![0.0; ns], vec![0.0; ns], vec![0.0; ns]);
    let mut o = vec![0.0; m.observables().len()];
    let mut out = Vec::new();
    for p in 0..TRANSIENT + samples {
        for k in 0..n {
            let t = (p * n + k) as f64 * h;
            let stage = |x: &[f64], d: &[f64], f: f64| -> Vec<f64> {
                x.iter().zip(d).map(|(a, b)| a + b * f).collect()
            };
            ev.deriv_table(t, &x, trig(m, 2 * k, n), &mut k1);
            ev.deriv_table(
                t + half,
                &stage(&x, &k1, half),
                trig(m, 2 * k + 1, n),
                &mut k2,
            );
            ev.deriv_table(
                t + half,
                &stage(&x, &k2, half),
                trig(m, 2 * k + 1, n),
                &mut k3,
            );
            ev.deriv_table(t + h, &stage(&x, &k3, h), trig(m, 2 * k + 2, n), &mut k4);
            let w = h / 6.0;
            let next: Vec<f64> = (0..ns)
                .map(|j| x[j] + (k1[j] + k2[j] * 2.0 + k3[j] * 2.0 + k4[j]) * w)
                .collect();
            ev.stop(t + h, &next).is_none().then_some(())?;
            x = next;
        }
        if p >= TRANSIENT {
            ev.observe((p + 1) as f64 * period, &x, &mut o);
            out.push(o[obs]);
        }
    }
    Some(out)
}

/// Oracle: `cpu_samples`. For every bundled model, a sweep of 4 columns over one parameter
/// from a point near the model's equilibrium guess, every observable: the GPU's samples in
/// f64 equal the CPU's to 1e-10 and in f32 to 1e-3, relative to the largest magnitude of
/// that observable in the run; no instance stops on either side.
#[test]
fn every_bundled_model_on_the_gpu_equals_the_cpu_in_f64_and_f32() {
    let ctx = gpu();
    for (name, _) in BUNDLED {
        let m = model::bundled(name).unwrap();
        let Case {
            param,
            range,
            set,
            interval,
            n,
            samples,
        } = case(name);
        let mut base = m.defaults();
        for &(p, v) in set {
            base[m.param_index(p).unwrap()] = v;
        }
        let k = m.param_index(param).unwrap();
        let columns: Vec<f64> = (0..COLUMNS)
            .flat_map(|c| {
                let mut v = base.clone();
                v[k] = range[0] + (range[1] - range[0]) * c as f64 / (COLUMNS - 1) as f64;
                v
            })
            .collect();
        let x0: Vec<f64> = m
            .evaluator(&base)
            .equilibrium_guess()
            .iter()
            .map(|&e| if e == 0.0 { 0.01 } else { 1.01 * e })
            .collect();
        let measure = OrbitMeasure {
            strobe: Strobe {
                steps_per_period: n,
                transient_periods: TRANSIENT,
                samples,
            },
            observable: 0,
            bins: 16,
            y_range: None,
            tail: samples,
        };
        for obs in 0..m.observables().len() {
            let want: Vec<Vec<f64>> = (0..COLUMNS)
                .map(|c| {
                    let v = &columns[c * m.n_params()..(c + 1) * m.n_params()];
                    cpu_samples(&m, v, &x0, (interval, n, samples), obs)
                        .unwrap_or_else(|| panic!("{name}: column {c} stops on the CPU"))
                })
                .collect();
            let scale = want
                .iter()
                .flatten()
                .fold(f64::MIN_POSITIVE, |a, b| a.max(b.abs()));
            let sweep = ModelSweep {
                model: &m,
                columns: &columns,
                x0: &x0,
                sample_interval: interval,
                observable: obs,
                points: false,
            };
            for (precision, tol) in [(Precision::F64, 1e-10), (Precision::F32, 1e-3)] {
                let r = run_model_orbits(
                    ctx,
                    precision,
                    &Tuning::default(),
                    &sweep,
                    &measure,
                    &Progress::hidden(),
                )
                .unwrap()
                .0;
                let mut worst = 0.0f64;
                for (c, w) in want.iter().enumerate() {
                    assert_eq!(r.tail[c].len(), w.len(), "{name} {precision:?} column {c}");
                    for (g, w) in r.tail[c].iter().zip(w) {
                        worst = worst.max((g - w).abs() / scale);
                    }
                }
                let what = &m.observables()[obs].name.name;
                eprintln!("{name} {what} {precision:?}: worst relative difference {worst:e}");
                assert!(
                    worst <= tol,
                    "{name} {what} {precision:?}: {worst:e} > {tol:e}"
                );
            }
        }
    }
}

//! The tangent method on SIMD lanes (`LaneGroup::run_tangent`, which the CPU chaos maps
//! run on) against the scalar tangent method (`largest_lyapunov_samples`: one instance at
//! a time through the tape evaluator, `analysis::tangent`).

use crate::common::{lyapunov_spec, PENDULUM};
use maglev_bif::analysis::lyapunov::{
    largest_lyapunov_samples, outcome, Class, Lyapunov, LyapunovSpec,
};
use maglev_bif::analysis::orbit::{sample_period, trig_table};
use maglev_bif::model::compile::G_RHS_JACOBIAN;
use maglev_bif::model::{bundled, from_toml, Model, Variant};
use maglev_bif::sweep::lanes::tangent::compiled;
use maglev_bif::sweep::lanes::{LaneGroup, LANES};

/// One instance: the model, its parameter values, its initial state and (autonomous
/// models) its sample interval.
struct Case<'m> {
    model: &'m Model,
    values: Vec<f64>,
    x0: Vec<f64>,
    sample_interval: f64,
}

/// The maglev model `variant` at its defaults with `set` applied, from `x0`.
fn maglev(variant: Variant, set: &[(&str, f64)], x0: [f64; 4]) -> Case<'static> {
    let model = variant.model();
    let mut values = model.defaults();
    for &(name, v) in set {
        values[model.param_index(name).unwrap()] = v;
    }
    Case {
        model,
        values,
        x0: x0.to_vec(),
        sample_interval: 0.0,
    }
}

/// Model `model` at its defaults from `x0`, sampled every 0.5 time units.
fn autonomous<'m>(model: &'m Model, x0: &[f64]) -> Case<'m> {
    Case {
        model,
        values: model.defaults(),
        x0: x0.to_vec(),
        sample_interval: 0.5,
    }
}

/// Cases `at[l]` of `cases` on the lanes of one group of `W` lanes (lanes past `at.len()`
/// frozen), each lane's exponent, period, class and window samples as
/// `largest_lyapunov_samples` reports them; every case of one model.
fn on_lanes<const W: usize>(
    cases: &[Case],
    at: &[usize],
    sp: &LyapunovSpec,
) -> Vec<(Lyapunov, Vec<f64>)> {
    let model = cases[at[0]].model;
    let steps = sp.strobe.steps_per_period;
    let table = trig_table(steps, model.is_forced());
    let lane = |l: usize| &cases[at[l.min(at.len() - 1)]];
    let period = |c: &Case| sample_period(&model.evaluator(&c.values), c.sample_interval).unwrap();
    let mut group = LaneGroup::<W>::new(
        model,
        std::array::from_fn(|l| lane(l).values.as_slice()),
        std::array::from_fn(|l| period(lane(l)) / steps as f64),
        std::array::from_fn(|l| lane(l).x0.as_slice()),
    );
    for l in at.len()..W {
        group.freeze(l);
    }
    let window = (sp.strobe.transient_periods as u64, sp.strobe.samples as u64);
    let runs = group.run_tangent(&table, window, steps as u64, true);
    assert!(runs[at.len()..].iter().all(Option::is_none), "frozen lanes");
    runs.into_iter()
        .take(at.len())
        .enumerate()
        .map(|(l, run)| {
            let c = lane(l);
            let time_scale = model.evaluator(&c.values).time_scale();
            outcome(run.unwrap(), sp, period(c), model.n_states(), time_scale)
        })
        .collect()
}

/// Checks every case on lanes against the scalar reference, bit for bit: one lane at a
/// time, all in one group of 8 lanes in order, and in one group of `LANES` lanes in reverse
/// order with the first case repeated; returns the classes.
fn assert_lanes_equal_scalar(cases: &[Case], sp: &LyapunovSpec) -> Vec<Class> {
    let scalar: Vec<(Lyapunov, Vec<f64>)> = cases
        .iter()
        .map(|c| largest_lyapunov_samples(c.model, &c.values, &c.x0, c.sample_interval, sp))
        .collect::<Result<_, _>>()
        .unwrap();
    let n = cases.len();
    assert!(n < 8);
    let in_order: Vec<usize> = (0..n).collect();
    let mut reversed: Vec<usize> = (0..n).rev().collect();
    reversed.push(0);
    for (k, want) in scalar.iter().enumerate() {
        let one = on_lanes::<1>(cases, &[k], sp);
        assert_eq!(one[0], *want, "case {k} alone");
    }
    assert_eq!(on_lanes::<8>(cases, &in_order, sp), scalar, "8 lanes");
    let wide = on_lanes::<LANES>(cases, &reversed, sp);
    for (l, &k) in reversed.iter().enumerate() {
        assert_eq!(wide[l], scalar[k], "case {k} on lane {l} of {LANES}");
    }
    scalar.iter().map(|(r, _)| r.class()).collect()
}

/// Oracle: `largest_lyapunov_samples` (the scalar tangent method on the tape evaluator),
/// bit for bit in the exponent, the period, the class, the stop time and every window
/// sample, whatever the lane, the lane count and the neighbours. The linearised maglev model
/// from rest along kd = -0.9 (MODEL.md §7.3: kp 3000 diverges, 4500 is chaotic, 9000 P1,
/// 10500 P3) on its compiled kernel; the full model at 30 kN (bounded) and 200 kN (rail
/// contact, §7.6).
#[test]
fn lanes_tangent_equals_the_scalar_tangent_bit_for_bit() {
    let rest = [0.0; 4];
    let lin = |kp: f64| maglev(Variant::Linearized, &[("kp", kp)], rest);
    let cases = [lin(4500.0), lin(9000.0), lin(3000.0), lin(10500.0)];
    let classes = assert_lanes_equal_scalar(&cases, &lyapunov_spec(100, 200, 200));
    assert_eq!(
        classes,
        [
            Class::Chaotic,
            Class::Period(1),
            Class::Diverged,
            Class::Period(3)
        ]
    );
    let full = |f0: f64| maglev(Variant::Full, &[("F0", f0)], rest);
    let classes = assert_lanes_equal_scalar(&[full(3e4), full(2e5)], &lyapunov_spec(200, 100, 100));
    assert!(matches!(classes[0], Class::Period(_)), "{classes:?}");
    assert_eq!(classes[1], Class::Contact);
}

/// Oracle: as above, for an autonomous model (Lorenz, sampled every 0.5 time units; chaotic
/// at the classical parameters, Rossler chaotic too) and for a user model that has no
/// compiled kernel and so runs on the tape (a forced damped pendulum: chaotic at c = 0.5,
/// F = 1.5, Omega = 2/3, Baker and Gollub's classic case; periodic at F = 0.01).
#[test]
fn lanes_tangent_equals_the_scalar_tangent_on_autonomous_and_user_models() {
    let (lorenz, rossler) = (bundled("lorenz").unwrap(), bundled("rossler").unwrap());
    let cases = [
        autonomous(&lorenz, &[1.0, 1.0, 1.0]),
        autonomous(&lorenz, &[-3.0, 2.0, 20.0]),
    ];
    let classes = assert_lanes_equal_scalar(&cases, &lyapunov_spec(50, 40, 100));
    assert_eq!(classes, [Class::Chaotic, Class::Chaotic]);
    let cases = [autonomous(&rossler, &[1.0, 1.0, 0.0])];
    let classes = assert_lanes_equal_scalar(&cases, &lyapunov_spec(100, 40, 100));
    assert_eq!(classes, [Class::Chaotic]);

    let pendulum = from_toml("pendulum.toml", PENDULUM).unwrap();
    let at = |f: f64| Case {
        model: &pendulum,
        values: vec![0.5, f, 2.0 / 3.0],
        x0: vec![0.2, 0.0],
        sample_interval: 0.0,
    };
    let classes = assert_lanes_equal_scalar(&[at(1.5), at(0.01)], &lyapunov_spec(100, 100, 200));
    assert_eq!(classes, [Class::Chaotic, Class::Period(1)]);
}

/// Oracle: the compiled kernels' own description (the model they were built from): the
/// bench map's cells (linearised maglev, kp and kd varied, defaults otherwise) find the
/// specialised tangent kernel of `maglev_linearized`, the user pendulum none.
#[test]
fn bundled_models_find_their_compiled_tangent_kernel() {
    let model = Variant::Linearized.model();
    let tape = model.tape();
    let mut regs = tape.register_file::<[f64; 4]>();
    for (l, (kp, kd)) in [
        (4000.0, -2.0),
        (7600.0, -0.9),
        (13000.0, 2.0),
        (9000.0, 0.0),
    ]
    .into_iter()
    .enumerate()
    {
        let mut v = model.defaults();
        v[model.param_index("kp").unwrap()] = kp;
        v[model.param_index("kd").unwrap()] = kd;
        for (k, x) in v.into_iter().enumerate() {
            regs[k][l] = x;
        }
    }
    tape.run_prelude(&mut regs);
    let body = tape.specialise(G_RHS_JACOBIAN, &mut regs);
    let k = compiled::find(&body, &tape.groups[G_RHS_JACOBIAN], 4, &regs).expect("a kernel");
    let kernel = &compiled::TANGENT_KERNELS[k];
    assert_eq!(
        (kernel.model, kernel.specialised),
        ("maglev_linearized", true)
    );

    let pendulum = from_toml("pendulum.toml", PENDULUM).unwrap();
    let tape = pendulum.tape();
    let mut regs = tape.register_file::<f64>();
    regs[..3].copy_from_slice(&pendulum.defaults());
    tape.run_prelude(&mut regs);
    let body = tape.specialise(G_RHS_JACOBIAN, &mut regs);
    assert_eq!(
        compiled::find(&body, &tape.groups[G_RHS_JACOBIAN], 2, &regs),
        None
    );
}

//! RK4 and Dormand-Prince 5(4) against closed forms, each other and a known blow-up time.

use crate::common::linear_system;
use crate::common::maglev_oracle::{Maglev, State};
use maglev_bif::integrate::{integrate_rk4_flow, Dopri5, Flow, Outcome, Tolerances};
use maglev_bif::model::{Evaluator, Params, Stop, Variant};
use maglev_bif::Error;
use nalgebra::{Complex, Matrix4, Vector4};

/// Parameters of the linear test problem: the default set with k3 = 0 (no cubic spring) and
/// a moderate sinusoidal force F0 = 2 MN (f = 100), so the linearised model is exactly linear.
fn linear_params() -> Params {
    let mut p = Params::default();
    p.set("k3", 0.0, "k3").unwrap();
    p.set("F0", 2.0e6, "F0").unwrap();
    p
}

/// Closed-form solution from `x0` at tau = 0: the particular solution Re(X e^{i Omega tau})
/// with (i Omega I - A) X = b, plus the homogeneous part e^{A tau} (x0 - Re X).
struct ClosedForm {
    a: Matrix4<f64>,
    x: Vector4<Complex<f64>>,
    omega: f64,
    h0: Vector4<f64>,
}

impl ClosedForm {
    fn new(p: &Params, x0: Vector4<f64>) -> ClosedForm {
        let (a, b, omega) = linear_system(p);
        let m = Matrix4::<Complex<f64>>::identity() * Complex::new(0.0, omega)
            - a.map(|v| Complex::new(v, 0.0));
        let x = m.lu().solve(&b.map(|v| Complex::new(v, 0.0))).unwrap();
        let h0 = x0 - x.map(|z| z.re);
        ClosedForm { a, x, omega, h0 }
    }

    fn at(&self, tau: f64) -> Vector4<f64> {
        let rot = Complex::new(0.0, self.omega * tau).exp();
        (self.a * tau).exp() * self.h0 + self.x.map(|z| (z * rot).re)
    }
}

fn x0() -> State {
    State::new(0.5, 0.0, -0.3, 0.0)
}

fn max_abs(v: &State) -> f64 {
    v.amax()
}

/// The bundled linearised maglev model at `p`, through its evaluator.
fn linearized(p: &Params) -> Evaluator<'static> {
    let m = Variant::Linearized.model();
    m.evaluator(&p.values_for(m))
}

/// `steps` RK4 steps of `h` of the flow `f` from `(0, s0)`: the final state and outcome.
fn rk4<F: Flow>(f: &mut F, s0: State, h: f64, steps: usize) -> (State, Outcome<F::Stop>) {
    let mut s = s0;
    let out = integrate_rk4_flow(f, 0.0, s.as_mut_slice(), h, steps, |_, _| {});
    (s, out)
}

/// Oracle: closed form (above). RK4's global error at tau = 20 falls by ~2^4 = 16 per halving
/// of h; 13..19 allows for the not-quite-asymptotic range (omega h = 0.17 .. 0.04 for the
/// frame mode at 4.2 rad per unit tau).
#[test]
fn rk4_error_shrinks_16x_when_step_halves() {
    let p = linear_params();
    let mut ev = linearized(&p);
    let exact = ClosedForm::new(&p, x0()).at(20.0);
    let errors: Vec<f64> = [500usize, 1000, 2000]
        .iter()
        .map(|&n| {
            let (s, out) = rk4(&mut ev, x0(), 20.0 / n as f64, n);
            assert_eq!(out, Outcome::Completed);
            max_abs(&(s - exact))
        })
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "ratio {ratio}, errors {errors:?}"
        );
    }
    // Rounding must not dominate: the finest error is far above 1e-16 * |x|.
    assert!(errors[2] > 1e-10 * max_abs(&exact), "errors {errors:?}");
}

/// Oracle: closed form. DOPRI5 meets its tolerance globally (error <= 10 rtol times the
/// solution's size over tau in [0, 20], about 11 frame periods), hits every requested output
/// time exactly, and its step count grows like rtol^(-1/5) (factor 10^(3/5) = 3.98 from 1e-6
/// to 1e-9; 2.5..6.5 allows for the controller and the start-up).
#[test]
fn dopri5_meets_tolerance_and_costs_fewer_steps_when_looser() {
    let p = linear_params();
    let mut ev = linearized(&p);
    let exact = ClosedForm::new(&p, x0());
    let times: Vec<f64> = (0..=40).map(|k| 0.5 * k as f64).collect();
    let scale = times
        .iter()
        .fold(0.0f64, |a, &t| a.max(max_abs(&exact.at(t))));
    let mut accepted = Vec::new();
    for rtol in [1e-6, 1e-9] {
        let d = Dopri5::new(Tolerances {
            rtol,
            atol: rtol * 1e-3,
        });
        let mut seen = Vec::new();
        let mut err = 0.0f64;
        let mut s = x0();
        let (out, stats) = d
            .integrate_flow(&mut ev, 0.0, s.as_mut_slice(), 20.0, &times, |t, s| {
                seen.push(t);
                err = err.max(max_abs(&(State::from_column_slice(s) - exact.at(t))));
            })
            .unwrap();
        assert_eq!(out, Outcome::Completed);
        assert_eq!(seen, times, "output times must be hit exactly");
        assert!(
            err <= 10.0 * rtol * scale,
            "rtol {rtol}: error {err}, {stats}"
        );
        assert!(stats.evaluations >= 6 * (stats.accepted + stats.rejected));
        accepted.push(stats.accepted as f64);
    }
    let ratio = accepted[1] / accepted[0];
    assert!((2.5..6.5).contains(&ratio), "steps {accepted:?}");
}

/// Oracle: the other integrator, plus MODEL.md §7.9. RK4 with h = T/400 and DOPRI5 at rtol
/// 1e-10 agree on the stroboscopic state of the cubic-spring model (kp = 9000, F0 = 11 MN)
/// after 300 periods from rest; both are on the published P1 fixed point (the transient has
/// decayed by e^-36 after 300 periods).
#[test]
fn rk4_and_dopri5_agree_on_nonlinear_periodic_orbit() {
    let mut p = Params::default();
    p.set("kp", 9000.0, "kp").unwrap();
    let mut ev = linearized(&p);
    let period = 2.0 * std::f64::consts::PI / ev.frequency();
    let periods = 300;
    let h = period / 400.0;
    let (rk, out) = rk4(&mut ev, State::zeros(), h, 400 * periods);
    assert_eq!(out, Outcome::Completed);
    let d = Dopri5::new(Tolerances {
        rtol: 1e-10,
        atol: 1e-12,
    });
    let t1 = periods as f64 * period;
    let mut dp = State::zeros();
    let (out, stats) = d
        .integrate_flow(&mut ev, 0.0, dp.as_mut_slice(), t1, &[], |_, _| {})
        .unwrap();
    assert_eq!(out, Outcome::Completed);
    let scale = max_abs(&dp);
    assert!(
        max_abs(&(rk - dp)) <= 1e-6 * scale,
        "rk4 {rk:?} dopri5 {dp:?} ({stats})"
    );
    let published = State::new(16.8263, 2.9437, -18.5548, -0.4555);
    assert!(max_abs(&(dp - published)) <= 1e-4 * scale, "dopri5 {dp:?}");
}

/// x' = x^2, x(0) = 1: x = 1/(1 - t) blows up at t = 1; |x| > 1e6 from t = 1 - 1e-6 on.
struct Blowup {
    bound: Option<f64>,
}

impl Flow for Blowup {
    type Stop = Stop;

    fn dim(&self) -> usize {
        1
    }

    fn deriv(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }

    fn stop(&mut self, _t: f64, x: &[f64]) -> Option<Stop> {
        let bound = self.bound?;
        (!x[0].is_finite() || x[0].abs() > bound).then_some(Stop::Diverged)
    }
}

/// Oracle: the analytic blow-up time t_hit = 1 - 1e-6 (|x| = 1e6). Both integrators stop with
/// `Diverged` at their resolution and return the last finite state: RK4 (h = 1e-5) within two
/// steps after t_hit (its iterate lags the exact solution near the pole, so the grid point
/// t = 1 may still read 8e5), DOPRI5 within 1e-7 after it (its steps there are ~1e-8, forced
/// by rtol against a solution that changes on the scale 1 - t = 1e-6). Without a stop
/// condition DOPRI5 fails with a step-size underflow located at the singularity.
#[test]
fn blow_up_is_reported_with_its_time() {
    let mut sys = Blowup { bound: Some(1e6) };
    let t_hit = 1.0 - 1e-6;
    let mut s = [1.0];
    let out = integrate_rk4_flow(&mut sys, 0.0, &mut s, 1e-5, 200_000, |_, _| {});
    match out {
        Outcome::Stopped { stop, t } => {
            assert_eq!(stop, Stop::Diverged);
            assert!(t > t_hit && t <= t_hit + 2e-5, "rk4 stopped at {t}");
        }
        Outcome::Completed => panic!("rk4 did not stop"),
    }
    assert!(s[0].is_finite() && s[0] <= 1e6);
    let d = Dopri5::new(Tolerances {
        rtol: 1e-8,
        atol: 1e-8,
    });
    let mut s = [1.0];
    let (out, stats) = d
        .integrate_flow(&mut sys, 0.0, &mut s, 2.0, &[], |_, _| {})
        .unwrap();
    match out {
        Outcome::Stopped { stop, t } => {
            assert_eq!(stop, Stop::Diverged);
            assert!(
                t >= t_hit && t < t_hit + 1e-7,
                "dopri5 stopped at {t} ({stats})"
            );
        }
        Outcome::Completed => panic!("dopri5 did not stop"),
    }
    assert!(s[0].is_finite() && s[0] <= 1e6);
    match d.integrate_flow(
        &mut Blowup { bound: None },
        0.0,
        &mut [1.0],
        2.0,
        &[],
        |_, _| {},
    ) {
        Err(Error::IntegrationFailed { t, .. }) => assert!((t - 1.0).abs() < 1e-6, "t = {t}"),
        other => panic!("expected a step-size underflow, got {other:?}"),
    }
}

/// Bad settings are errors naming the field, never panics; the step-size cap is honoured; a
/// spent step budget is an error with the time reached.
#[test]
fn dopri5_rejects_bad_settings() {
    let run = |d: Dopri5, t1: f64, times: &[f64]| {
        let mut sys = Blowup { bound: None };
        d.integrate_flow(&mut sys, 0.0, &mut [0.1], t1, times, |_, _| {})
    };
    let tol = Tolerances {
        rtol: 1e-6,
        atol: 1e-9,
    };
    let bad_rtol = Dopri5::new(Tolerances { rtol: -1.0, ..tol });
    assert!(
        matches!(run(bad_rtol, 1.0, &[]), Err(Error::OutOfRange { field, .. }) if field == "tolerances.rtol")
    );
    let bad_atol = Dopri5::new(Tolerances { atol: 0.0, ..tol });
    assert!(
        matches!(run(bad_atol, 1.0, &[]), Err(Error::OutOfRange { field, .. }) if field == "tolerances.atol")
    );
    let d = Dopri5::new(tol);
    assert!(
        matches!(run(d, 1.0, &[0.5, 0.2]), Err(Error::Invalid { field, .. }) if field == "output_times")
    );
    assert!(
        matches!(run(d, 1.0, &[1.5]), Err(Error::Invalid { field, .. }) if field == "output_times")
    );
    assert!(matches!(run(d, -1.0, &[]), Err(Error::Invalid { field, .. }) if field == "t1"));
    let zero_step = Dopri5 { max_step: 0.0, ..d };
    assert!(
        matches!(run(zero_step, 1.0, &[]), Err(Error::OutOfRange { field, .. }) if field == "dopri5.max_step")
    );
    let capped = Dopri5 {
        max_step: 0.01,
        ..d
    };
    let (_, stats) = run(capped, 1.0, &[]).unwrap();
    assert!(stats.accepted >= 100, "max_step ignored: {stats}");
    let short = Dopri5 { max_steps: 2, ..d };
    match run(short, 9.0, &[]) {
        Err(Error::IntegrationFailed { t, .. }) => assert!(t > 0.0 && t < 9.0, "t = {t}"),
        other => panic!("expected a spent budget, got {other:?}"),
    }
}

/// Six uncoupled oscillators q_k'' = -(k w)^2 q_k as one 12-state model file.
fn oscillators() -> maglev_bif::model::Model {
    let mut states = String::new();
    let mut rhs = String::new();
    for k in 1..=6 {
        states += &format!("q{k} = {{ unit = \"-\", doc = \"position {k}\" }}\n");
        states += &format!("p{k} = {{ unit = \"-\", doc = \"rate {k}\" }}\n");
        rhs += &format!("q{k} = \"p{k}\"\np{k} = \"-({k} * w)^2 * q{k}\"\n");
    }
    let text = format!(
        "[model]\nname = \"oscillators\"\ntitle = \"six oscillators\"\n\
         description = \"test\"\nsource = \"test\"\n\n[states]\n{states}\n[parameters]\n\
         w = {{ default = 0.5, min = 0.0, max = 10.0, unit = \"-\", source = \"A\", doc = \"base frequency\" }}\n\n\
         [rhs]\n{rhs}\n[observables]\nq1 = {{ value = \"q1\", unit = \"-\", label = \"q1\" }}\n"
    );
    maglev_bif::model::from_toml("oscillators.toml", &text).unwrap()
}

/// Oracle: the closed form q_k = cos(k w t), p_k = -k w sin(k w t) from q = 1, p = 0. RK4
/// (h = 1e-3, error ~ t (k w h)^4 / 120) and DOPRI5 (rtol 1e-11) run a compiled 12-state
/// model through its `Evaluator` as a `Flow` and reach t = 2 within 1e-9 and 1e-8.
#[test]
fn rk4_and_dopri5_integrate_a_twelve_state_model_to_its_closed_form() {
    let m = oscillators();
    let mut ev = m.evaluator(&m.defaults());
    let w = 0.5;
    let x0: Vec<f64> = (0..12)
        .map(|i| if i % 2 == 0 { 1.0 } else { 0.0 })
        .collect();
    let exact = |t: f64| -> Vec<f64> {
        (0..12)
            .map(|i| {
                let kw = (i / 2 + 1) as f64 * w;
                if i % 2 == 0 {
                    (kw * t).cos()
                } else {
                    -kw * (kw * t).sin()
                }
            })
            .collect()
    };
    let gap = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let mut x = x0.clone();
    let mut seen = 0;
    let out = integrate_rk4_flow(&mut ev, 0.0, &mut x, 1e-3, 2000, |_, _| seen += 1);
    assert_eq!((out, seen), (Outcome::Completed, 2001));
    assert!(gap(&x, &exact(2.0)) < 1e-9, "rk4 {x:?}");
    let d = Dopri5::new(Tolerances {
        rtol: 1e-11,
        atol: 1e-11,
    });
    let mut y = x0;
    let mut at = Vec::new();
    let (out, stats) = d
        .integrate_flow(&mut ev, 0.0, &mut y, 2.0, &[1.0, 2.0], |t, s| {
            at.push((t, s.to_vec()))
        })
        .unwrap();
    assert_eq!(out, Outcome::Completed);
    assert_eq!(at.iter().map(|a| a.0).collect::<Vec<_>>(), [1.0, 2.0]);
    assert!(
        gap(&at[0].1, &exact(1.0)) < 1e-8,
        "dopri5 at 1: {:?}",
        at[0].1
    );
    assert!(gap(&y, &exact(2.0)) < 1e-8, "dopri5 {y:?} ({stats})");
}

/// Oracle: the analytic blow-up time of x' = x^2, x(0) = 1 (|x| = 1e6 at t = 1 - 1e-6), as
/// a model file with divergence bound 1e6: both integrators stop with the model's status
/// code `STATUS_DIVERGED` at that time (RK4 within two steps of h = 1e-5) and keep the last
/// good state.
#[test]
fn a_model_flow_stops_with_its_status_code() {
    let text = "[model]\nname = \"blowup\"\ntitle = \"x' = x^2\"\ndescription = \"test\"\n\
                source = \"test\"\n\n[states]\nx = { unit = \"-\", doc = \"x\" }\n\n\
                [parameters]\na = { default = 1.0, min = 0.0, max = 2.0, unit = \"-\", source = \"A\", doc = \"unused\" }\n\n\
                [rhs]\nx = \"x * x\"\n\n[divergence]\nbound = 1e6\n";
    let m = maglev_bif::model::from_toml("blowup.toml", text).unwrap();
    let mut ev = m.evaluator(&m.defaults());
    let t_hit = 1.0 - 1e-6;
    let mut x = [1.0];
    match integrate_rk4_flow(&mut ev, 0.0, &mut x, 1e-5, 200_000, |_, _| {}) {
        Outcome::Stopped { stop, t } => {
            assert_eq!(stop, maglev_bif::model::STATUS_DIVERGED);
            assert!(t > t_hit && t <= t_hit + 2e-5, "rk4 stopped at {t}");
        }
        Outcome::Completed => panic!("rk4 did not stop"),
    }
    assert!(x[0].is_finite() && x[0] <= 1e6);
    let d = Dopri5::new(Tolerances {
        rtol: 1e-8,
        atol: 1e-8,
    });
    let mut x = [1.0];
    let (out, _) = d
        .integrate_flow(&mut ev, 0.0, &mut x, 2.0, &[], |_, _| {})
        .unwrap();
    assert!(
        matches!(out, Outcome::Stopped { stop: 1, t } if t >= t_hit && t < t_hit + 1e-7),
        "{out:?}"
    );
    let mut wrong = [1.0, 2.0];
    assert!(matches!(
        d.integrate_flow(&mut ev, 0.0, &mut wrong, 1.0, &[], |_, _| {}),
        Err(Error::Invalid { field, .. }) if field == "s0"
    ));
}

/// Oracle: the hand-written maglev model (tests/common/maglev_oracle.rs, an independent
/// formulation of the same equations with its own RK4). RK4 on the bundled model file
/// through its evaluator follows it over 1000 steps (tau = 10, forced with F0 = 30 kN so that the full model stays off the rail)
/// to 1e-12 of the orbit's size: the two differ only in rounding.
#[test]
fn rk4_on_the_maglev_model_file_follows_the_hand_written_model() {
    for variant in [Variant::Linearized, Variant::Full] {
        let mut p = Params::default();
        p.set("F0", 3.0e4, "F0").unwrap();
        let hand = Maglev::new(variant, &p);
        let model = variant.model();
        let mut ev = model.evaluator(&p.values_for(model));
        let s0 = State::new(0.05, 0.0, -0.02, 0.0);
        let (h, steps) = (0.01, 1000);
        let (want, stop) = hand.integrate(s0, h, steps, |_, _| {});
        assert_eq!(stop, None);
        let mut x = [s0[0], s0[1], s0[2], s0[3]];
        let out = integrate_rk4_flow(&mut ev, 0.0, &mut x, h, steps, |_, _| {});
        assert_eq!(out, Outcome::Completed);
        let scale = max_abs(&want).max(1.0);
        let got = State::from_column_slice(&x);
        assert!(
            max_abs(&(got - want)) <= 1e-12 * scale,
            "{variant:?}: {got:?} vs {want:?}"
        );
    }
}

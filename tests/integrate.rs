//! RK4 and Dormand-Prince 5(4) against closed forms, each other and a known blow-up time.

use crate::common::linear_system;
use maglev_bif::integrate::{integrate_rk4, Dopri5, Driven, Outcome, System, Tolerances};
use maglev_bif::model::{Maglev, Params, State, Stop, Variant};
use maglev_bif::Error;
use nalgebra::{Complex, Matrix4, SVector, Vector4};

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

/// Oracle: closed form (above). RK4's global error at tau = 20 falls by ~2^4 = 16 per halving
/// of h; 13..19 allows for the not-quite-asymptotic range (omega h = 0.17 .. 0.04 for the
/// frame mode at 4.2 rad per unit tau).
#[test]
fn rk4_error_shrinks_16x_when_step_halves() {
    let p = linear_params();
    let m = Maglev::new(Variant::Linearized, &p);
    let exact = ClosedForm::new(&p, x0()).at(20.0);
    let errors: Vec<f64> = [500usize, 1000, 2000]
        .iter()
        .map(|&n| {
            let (s, out) = integrate_rk4(&Driven(&m), 0.0, x0(), 20.0 / n as f64, n, |_, _| {});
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
    let m = Maglev::new(Variant::Linearized, &p);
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
        let (_, out, stats) = d
            .integrate(&Driven(&m), 0.0, x0(), 20.0, &times, |t, s| {
                seen.push(t);
                err = err.max(max_abs(&(s - exact.at(t))));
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
    let m = Maglev::new(Variant::Linearized, &p);
    let period = m.c.period();
    let periods = 300;
    let h = period / 400.0;
    let (rk, out) = integrate_rk4(
        &Driven(&m),
        0.0,
        State::zeros(),
        h,
        400 * periods,
        |_, _| {},
    );
    assert_eq!(out, Outcome::Completed);
    let d = Dopri5::new(Tolerances {
        rtol: 1e-10,
        atol: 1e-12,
    });
    let t1 = periods as f64 * period;
    let (dp, out, stats) = d
        .integrate(&Driven(&m), 0.0, State::zeros(), t1, &[], |_, _| {})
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

impl System<1> for Blowup {
    fn deriv(&self, _t: f64, s: &SVector<f64, 1>) -> SVector<f64, 1> {
        SVector::from([s[0] * s[0]])
    }

    fn stop(&self, _t: f64, s: &SVector<f64, 1>) -> Option<Stop> {
        let bound = self.bound?;
        (!s[0].is_finite() || s[0].abs() > bound).then_some(Stop::Diverged)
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
    let sys = Blowup { bound: Some(1e6) };
    let s0 = SVector::from([1.0]);
    let t_hit = 1.0 - 1e-6;
    let (s, out) = integrate_rk4(&sys, 0.0, s0, 1e-5, 200_000, |_, _| {});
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
    let (s, out, stats) = d.integrate(&sys, 0.0, s0, 2.0, &[], |_, _| {}).unwrap();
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
    match d.integrate(&Blowup { bound: None }, 0.0, s0, 2.0, &[], |_, _| {}) {
        Err(Error::IntegrationFailed { t, .. }) => assert!((t - 1.0).abs() < 1e-6, "t = {t}"),
        other => panic!("expected a step-size underflow, got {other:?}"),
    }
}

/// Bad settings are errors naming the field, never panics; the step-size cap is honoured; a
/// spent step budget is an error with the time reached.
#[test]
fn dopri5_rejects_bad_settings() {
    let sys = Blowup { bound: None };
    let s0 = SVector::from([0.1]);
    let run = |d: Dopri5, t1: f64, times: &[f64]| d.integrate(&sys, 0.0, s0, t1, times, |_, _| {});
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
    let (_, _, stats) = run(capped, 1.0, &[]).unwrap();
    assert!(stats.accepted >= 100, "max_step ignored: {stats}");
    let short = Dopri5 { max_steps: 2, ..d };
    match run(short, 9.0, &[]) {
        Err(Error::IntegrationFailed { t, .. }) => assert!(t > 0.0 && t < 9.0, "t = {t}"),
        other => panic!("expected a spent budget, got {other:?}"),
    }
}

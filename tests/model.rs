//! Time responses of the linearised and full models against the tables of MODEL.md §7.2,
//! §7.6 and §7.7 (an independent double-precision computation).
//!
//! Tolerance used throughout unless stated: half a unit of the table's last printed digit
//! (its rounding) plus 0.2 % of the value (the table's own integrator and the grid on which it
//! read the maxima, e.g. a 1 ms grid under-reads a 12 Hz peak by 0.07 %). Our side is RK4 with
//! h = 1e-3 in tau (55 us; relative error far below 1e-6 here, see tests/integrate.rs), and
//! every step is sampled.
//!
//! Sign convention: MODEL.md §7.6 states that the numbers of §7.6 and §7.7 were computed with
//! x positive away from the rail; in the z-up form of §2.6 that the model uses, its initial
//! displacement is x0 = -0.5 mm and its shock force points away from the rail (-1000 kN).
//! The tests follow that stated convention. The linearised model is odd-symmetric, so its
//! numbers hold for either sign.

use crate::common::{params, KD_CRIT};
use maglev_bif::integrate::{integrate_rk4_flow, Outcome};
use maglev_bif::model::{Params, Variant};

/// A normalised state (u, u', v, v').
type State = [f64; 4];

/// The full model's rail-contact status code (its one event, `[events.contact]`).
const CONTACT: u32 = 2;

/// One time response in SI units: times in s, lengths in mm.
struct Response {
    t: Vec<f64>,
    x: Vec<f64>,
    body: Vec<f64>,
    gap: Vec<f64>,
    outcome: Outcome<u32>,
}

impl Response {
    /// Simulates the bundled model file of `variant` at `p` from `s0` at tau = 0 for `t_end`
    /// seconds with RK4, h = 1e-3 in tau (tau = w0 t), reading its observables `frame`
    /// (x = c0 u), `body` (z2 = x + y) and `air_gap` (c0 + r - x), all in mm.
    fn simulate(variant: Variant, p: &Params, s0: State, t_end: f64) -> Response {
        let m = variant.model();
        let mut ev = m.evaluator(&p.values_for(m));
        let w0 = ev.time_scale();
        let [frame, body, gap] =
            ["frame", "body", "air_gap"].map(|n| m.observable_index(n).unwrap());
        let mut o = vec![0.0; m.observables().len()];
        let mut obs = ev.clone();
        let h = 1e-3;
        let steps = (t_end * w0 / h).ceil() as usize;
        let mut r = Response {
            t: Vec::with_capacity(steps + 1),
            x: Vec::with_capacity(steps + 1),
            body: Vec::with_capacity(steps + 1),
            gap: Vec::with_capacity(steps + 1),
            outcome: Outcome::Completed,
        };
        let mut x = s0;
        r.outcome = integrate_rk4_flow(&mut ev, 0.0, &mut x, h, steps, |tau, s| {
            obs.observe(tau, s, &mut o);
            r.t.push(tau / w0);
            r.x.push(o[frame]);
            r.body.push(o[body]);
            r.gap.push(o[gap]);
        });
        r
    }

    /// Smallest and largest of `v` over `t` in [a, b] s.
    fn range(&self, v: &[f64], a: f64, b: f64) -> (f64, f64) {
        let window = self.t.iter().zip(v).filter(|(t, _)| **t >= a && **t <= b);
        window.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, &x)| {
            (lo.min(x), hi.max(x))
        })
    }

    /// max |x| over [a, b] s, mm.
    fn max_abs_x(&self, a: f64, b: f64) -> f64 {
        let (lo, hi) = self.range(&self.x, a, b);
        lo.abs().max(hi.abs())
    }
}

/// Frame displaced by `x0_mm` with the spring unstretched (y = 0) and at rest.
fn displaced(p: &Params, x0_mm: f64) -> State {
    [x0_mm * 1e-3 / p.get("c0").unwrap(), 0.0, 0.0, 0.0]
}

/// Asserts |got - want| <= half a unit of the table's last digit (`unit`) + 0.2 % of `want`.
fn assert_table(what: &str, got: f64, want: f64, unit: f64) {
    let tol = 0.5 * unit + 2e-3 * want.abs();
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, table {want} (tolerance {tol})"
    );
}

/// Oracle: MODEL.md §7.6, free responses from 0.5 mm away from the rail (x0 = -0.5 mm in
/// the z-up form, as §7.6 states), |x| max over [9, 10] s (full / linear).
#[test]
fn free_responses_of_full_and_linear_models_match_table_7_6() {
    let cases = [
        // kd, full, linear, unit of the last digit of each
        (KD_CRIT - 0.5, 9.36, 10.75, 0.01),
        (KD_CRIT, 0.489, 0.490, 1e-3),
        (KD_CRIT + 0.5, 0.0298, 0.0299, 1e-4),
        (-0.9, 1.790e-6, 1.798e-6, 1e-9),
    ];
    for (kd, full, linear, unit) in cases {
        let p = params(&[("kd", kd), ("F0", 0.0)]);
        let s0 = displaced(&p, -0.5);
        let f = Response::simulate(Variant::Full, &p, s0, 10.0);
        let l = Response::simulate(Variant::Linearized, &p, s0, 10.0);
        assert_eq!(f.outcome, Outcome::Completed);
        assert_eq!(l.outcome, Outcome::Completed);
        assert_table(
            &format!("full, kd {kd}"),
            f.max_abs_x(9.0, 10.0),
            full,
            unit,
        );
        assert_table(
            &format!("linear, kd {kd}"),
            l.max_abs_x(9.0, 10.0),
            linear,
            unit,
        );
    }
}

/// Oracle: MODEL.md §7.6, forced response at Omega = 3.4 from rest (default gains), steady
/// max |x| read over [10, 12] s (the slowest mode decays as e^-1.2t: 6e-6 left at 10 s).
/// 3 kN: 0.096 / 0.096 mm and 30 kN: 0.97 / 0.96 mm, i.e. full and linear within 2 %; the
/// full model touches the rail at 200 kN but not at 100 kN (3.33 / 3.21 mm), while the linear
/// one oscillates at 6.4 mm.
#[test]
fn forced_responses_match_table_7_6_and_full_model_touches_rail_at_200_kn() {
    for (f0, full, linear, unit) in [
        (3e3, 0.096, 0.096, 1e-3),
        (3e4, 0.97, 0.96, 0.01),
        (1e5, 3.33, 3.21, 0.01),
    ] {
        let p = params(&[("F0", f0)]);
        let f = Response::simulate(Variant::Full, &p, [0.0; 4], 12.0);
        let l = Response::simulate(Variant::Linearized, &p, [0.0; 4], 12.0);
        assert_eq!(f.outcome, Outcome::Completed, "full model at {f0} N");
        let (af, al) = (f.max_abs_x(10.0, 12.0), l.max_abs_x(10.0, 12.0));
        assert_table(&format!("full, {f0} N"), af, full, unit);
        assert_table(&format!("linear, {f0} N"), al, linear, unit);
        if f0 <= 3e4 {
            assert!(
                (af - al).abs() <= 0.02 * al,
                "{f0} N: full {af}, linear {al}"
            );
        }
    }
    let p = params(&[("F0", 2e5)]);
    let f = Response::simulate(Variant::Full, &p, [0.0; 4], 12.0);
    assert!(
        matches!(f.outcome, Outcome::Stopped { stop: CONTACT, .. }),
        "full model at 200 kN: {:?}",
        f.outcome
    );
    assert!(f.x.iter().all(|x| x.is_finite() && *x < 10.0));
    let l = Response::simulate(Variant::Linearized, &p, [0.0; 4], 12.0);
    assert_eq!(l.outcome, Outcome::Completed);
    assert_table("linear, 200 kN", l.max_abs_x(10.0, 12.0), 6.4, 0.1);
}

/// Runs the linearised model from x(0) = 2 mm (F0 = 0) and returns max |x| over the
/// windows [0,1], [5,6], [10,11] and [19,20] s.
fn hopf_windows(kd: f64, c: f64) -> [f64; 4] {
    let p = params(&[("kd", kd), ("F0", 0.0), ("c", c)]);
    let r = Response::simulate(Variant::Linearized, &p, displaced(&p, 2.0), 20.0);
    assert_eq!(r.outcome, Outcome::Completed);
    [0.0, 5.0, 10.0, 19.0].map(|a| r.max_abs_x(a, a + 1.0))
}

/// Oracle: MODEL.md §7.2 (c = 6e4 N s/m): the oscillation grows below the published kd_crit,
/// is sustained at it and decays above it, with the table's window maxima.
#[test]
fn hopf_picture_around_kd_crit_matches_table_7_2() {
    let cases = [
        (
            KD_CRIT - 0.5,
            [2.65, 12.5, 57.3, 220.0],
            [0.01, 0.1, 0.1, 1.0],
        ),
        (KD_CRIT, [2.00, 1.96, 1.96, 1.96], [0.01; 4]),
        (
            KD_CRIT + 0.5,
            [2.00, 0.41, 0.088, 0.0054],
            [0.01, 0.01, 1e-3, 1e-4],
        ),
    ];
    for (kd, table, units) in cases {
        let got = hopf_windows(kd, 6e4);
        for k in 0..4 {
            assert_table(&format!("kd {kd}, window {k}"), got[k], table[k], units[k]);
        }
    }
}

/// Oracle: MODEL.md §7.2, the paper's setting c = 0 where the Hopf point is kd = 0 exactly:
/// kd = -0.5 grows to 569 mm, kd = 0 stays at 2.00 mm, kd = +0.5 decays to 0.05 mm
/// (max |x| over [19, 20] s).
#[test]
fn hopf_point_is_kd_zero_without_secondary_damping() {
    let grow = hopf_windows(-0.5, 0.0);
    assert_table("c = 0, kd = -0.5", grow[3], 569.0, 1.0);
    let hold = hopf_windows(0.0, 0.0);
    for (k, a) in hold.iter().enumerate() {
        assert_table(&format!("c = 0, kd = 0, window {k}"), *a, 2.00, 0.01);
    }
    let decay = hopf_windows(0.5, 0.0);
    assert_table("c = 0, kd = 0.5", decay[3], 0.05, 0.01);
}

/// Oracle: MODEL.md §7.7, peak |x| after a 1000 kN rectangular shock at 1 s (F0 = 0), linear /
/// full: kd = -0.9: 5 ms 4.0 / 3.3, 10 ms 7.9 / 6.9 mm; kd = 1: 3.9 / 3.2, 7.7 / 6.7;
/// kd = 20: 3.2 / 2.6, 6.2 / 5.3; no contact. The force points away from the rail
/// (shock_force = -1000 kN), as §7.6 states for these numbers. The peaks must round to the
/// printed 0.1 mm (within 0.05 mm): every step is sampled (55 us, against a rise time of
/// several ms), so the table's rounding is all the difference allowed. And as §7.6 says, the
/// same shock toward the rail (+1000 kN, 10 ms) makes the full model reach the rail.
#[test]
fn shock_peaks_match_table_7_7() {
    let cases = [
        (-0.9, 0.005, 4.0, 3.3),
        (-0.9, 0.010, 7.9, 6.9),
        (1.0, 0.005, 3.9, 3.2),
        (1.0, 0.010, 7.7, 6.7),
        (20.0, 0.005, 3.2, 2.6),
        (20.0, 0.010, 6.2, 5.3),
    ];
    let rounds_to = |what: String, got: f64, want: f64| {
        assert!(
            (got - want).abs() <= 0.05,
            "{what}: got {got} mm, table {want} mm"
        );
    };
    for (kd, duration, linear, full) in cases {
        let p = params(&[
            ("kd", kd),
            ("F0", 0.0),
            ("shock_force", -1e6),
            ("shock_duration", duration),
        ]);
        let l = Response::simulate(Variant::Linearized, &p, [0.0; 4], 3.0);
        let f = Response::simulate(Variant::Full, &p, [0.0; 4], 3.0);
        assert_eq!(f.outcome, Outcome::Completed, "kd {kd}, {duration} s");
        let what = format!("kd {kd}, {duration} s");
        rounds_to(format!("linear, {what}"), l.max_abs_x(0.0, 3.0), linear);
        rounds_to(format!("full, {what}"), f.max_abs_x(0.0, 3.0), full);
    }
    let p = params(&[("F0", 0.0), ("shock_force", 1e6), ("shock_duration", 0.010)]);
    let f = Response::simulate(Variant::Full, &p, [0.0; 4], 3.0);
    assert!(
        matches!(f.outcome, Outcome::Stopped { stop: CONTACT, .. }),
        "shock toward the rail: {:?}",
        f.outcome
    );
}

/// Oracle: MODEL.md §7.7, the 2 mm, 0.2 s track bump at 1 s (kd = 20, F0 = 0): the frame
/// follows the rail (x from -0.037 to 2.050 mm), the body moves -0.97 .. 1.47 mm, the gap stays
/// within 9.93 .. 10.10 mm, and linear and full models agree to 1 um (asserted to 2 um
/// pointwise, the table's statement being rounded).
#[test]
fn bump_response_matches_table_7_7() {
    let p = params(&[("kd", 20.0), ("F0", 0.0), ("bump_amplitude", 0.002)]);
    let l = Response::simulate(Variant::Linearized, &p, [0.0; 4], 6.0);
    let f = Response::simulate(Variant::Full, &p, [0.0; 4], 6.0);
    for r in [&l, &f] {
        assert_eq!(r.outcome, Outcome::Completed);
        let (x_lo, x_hi) = r.range(&r.x, 0.0, 6.0);
        assert_table("x min", x_lo, -0.037, 1e-3);
        assert_table("x max", x_hi, 2.050, 1e-3);
        let (b_lo, b_hi) = r.range(&r.body, 0.0, 6.0);
        assert_table("body min", b_lo, -0.97, 0.01);
        assert_table("body max", b_hi, 1.47, 0.01);
        let (g_lo, g_hi) = r.range(&r.gap, 0.0, 6.0);
        assert_table("gap min", g_lo, 9.93, 0.01);
        assert_table("gap max", g_hi, 10.10, 0.01);
    }
    let dx = l.x.iter().zip(&f.x).map(|(a, b)| (a - b).abs());
    let db = l.body.iter().zip(&f.body).map(|(a, b)| (a - b).abs());
    let worst = dx.chain(db).fold(0.0f64, f64::max);
    assert!(worst <= 2e-3, "linear and full differ by {worst} mm");
}

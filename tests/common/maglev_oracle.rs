//! The hand-written 2-DOF EMS maglev suspension: the independent check of the bundled model
//! files `models/maglev_linearized.toml` and `models/maglev_full.toml` (docs/maglev.md,
//! MODEL.md §2-§3). The library knows maglev only through those files; this module writes
//! the same physics out a second time, in another form (nalgebra vectors, a closed-form
//! Jacobian for the linearised magnet, central differences for the full one), so that the
//! tests can hold the compiled models to it.
//!
//! State `s = (u, u', v, v')`: frame displacement x/c0 (up = toward the rail), its rate in
//! normalised time tau = w0 t, relative spring displacement y/c0 = (z2 - z1)/c0 and its rate.
//! Inputs (MODEL.md §2.7): the sinusoidal force, the rectangular shock pulse and the one-bump
//! track irregularity. The integrator is a plain RK4 (below), not the library's.

use maglev_bif::model::{Params, Variant};
use nalgebra::Matrix4;
use std::f64::consts::PI;

/// State vector (u, u', v, v') of the normalised model.
pub type State = nalgebra::SVector<f64, 4>;

/// Permeability of vacuum, H/m (MODEL.md §1, standard value).
pub const MU0: f64 = 4.0 * PI * 1e-7;

/// Divergence bound on |u| and |v| (normalised, MODEL.md §7.9).
pub const DIVERGENCE_BOUND: f64 = 1e4;

/// Dimensional derived quantities of one parameter set (MODEL.md §2.2, §2.5, §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derived {
    /// Supported weight (m1 + m2) g, N.
    pub w: f64,
    /// Magnet constant mu0 N^2 S / 4, N m^2/A^2.
    pub km: f64,
    /// Equilibrium current, A (from the weight balance 2.2a unless overridden).
    pub i0: f64,
    /// Current gain dF/di at equilibrium, N/A.
    pub ki: f64,
    /// Gap stiffness -dF/dc at equilibrium, N/m.
    pub kc: f64,
    /// Apparent frame mass m1 + ki ka, kg.
    pub me: f64,
    /// Frame damping from velocity feedback ki kd, N s/m.
    pub de: f64,
    /// Net magnetic stiffness ki kp - kc, N/m.
    pub ke: f64,
    /// Time scale sqrt(k1/m1), 1/s.
    pub w0: f64,
    /// Forcing angular frequency Omega w0, rad/s.
    pub omega: f64,
}

fn get(p: &Params, name: &str) -> f64 {
    p.get(name).unwrap()
}

impl Derived {
    /// The derived quantities of `p`.
    pub fn new(p: &Params) -> Derived {
        let w = (get(p, "m1") + get(p, "m2")) * get(p, "g");
        let mu_n2_s = MU0 * get(p, "N") * get(p, "N") * get(p, "S");
        let km = mu_n2_s / 4.0;
        let c0 = get(p, "c0");
        let i0 = p.i0.unwrap_or_else(|| 2.0 * c0 * (w / mu_n2_s).sqrt());
        let ki = 2.0 * km * i0 / (c0 * c0);
        let kc = 2.0 * km * i0 * i0 / (c0 * c0 * c0);
        let w0 = (get(p, "k1") / get(p, "m1")).sqrt();
        Derived {
            w,
            km,
            i0,
            ki,
            kc,
            me: get(p, "m1") + ki * get(p, "ka"),
            de: ki * get(p, "kd"),
            ke: ki * get(p, "kp") - kc,
            w0,
            omega: get(p, "Omega") * w0,
        }
    }
}

/// Coefficients of the normalised model (MODEL.md §3): length c0, time 1/w0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coeffs {
    pub gam: f64,
    pub mu: f64,
    pub dl: f64,
    pub ze: f64,
    pub kap: f64,
    pub al: f64,
    pub f: f64,
    pub omega: f64,
    pub wn: f64,
    pub wm: f64,
    pub gp: f64,
    pub gd: f64,
    pub ga: f64,
    pub shock_f: f64,
    pub shock_t0: f64,
    pub shock_t1: f64,
    pub bump_a: f64,
    pub bump_t0: f64,
    pub bump_len: f64,
    pub margin: f64,
}

impl Coeffs {
    /// Normalised coefficients of `p`.
    pub fn new(p: &Params) -> Coeffs {
        let d = Derived::new(p);
        let (m1, k1, c0, w0) = (get(p, "m1"), get(p, "k1"), get(p, "c0"), d.w0);
        let k1c0 = k1 * c0;
        Coeffs {
            gam: d.me / m1,
            mu: get(p, "m2") / m1,
            dl: d.de / (m1 * w0),
            ze: get(p, "c") / (m1 * w0),
            kap: d.ke / k1,
            al: get(p, "k3") * c0 * c0 / k1,
            f: get(p, "F0") / k1c0,
            omega: get(p, "Omega"),
            wn: d.w / k1c0,
            wm: d.km * d.i0 * d.i0 / (c0 * c0) / k1c0,
            gp: get(p, "kp") * c0 / d.i0,
            gd: get(p, "kd") * c0 * w0 / d.i0,
            ga: get(p, "ka") * c0 * w0 * w0 / d.i0,
            shock_f: get(p, "shock_force") / k1c0,
            shock_t0: get(p, "shock_start") * w0,
            shock_t1: (get(p, "shock_start") + get(p, "shock_duration")) * w0,
            bump_a: get(p, "bump_amplitude") / c0,
            bump_t0: get(p, "bump_start") * w0,
            bump_len: get(p, "bump_duration") * w0,
            margin: get(p, "contact_margin") / c0,
        }
    }

    /// Forcing period in normalised time, 2 pi / Omega.
    pub fn period(&self) -> f64 {
        2.0 * PI / self.omega
    }
}

/// Normalised external inputs at one instant: force on the frame and track irregularity
/// rho = r/c0 with its first and second derivatives in tau.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Excitation {
    pub force: f64,
    pub rho: f64,
    pub drho: f64,
    pub ddrho: f64,
}

/// The excitation at normalised time `tau` from all inputs of `c`.
pub fn excitation(c: &Coeffs, tau: f64) -> Excitation {
    let mut force = c.f * (c.omega * tau).cos();
    if c.shock_f != 0.0 && tau >= c.shock_t0 && tau < c.shock_t1 {
        force += c.shock_f;
    }
    let (rho, drho, ddrho) = bump(c, tau);
    Excitation {
        force,
        rho,
        drho,
        ddrho,
    }
}

/// Track bump r/c0 = (A/2)(1 - cos(2 pi (tau - t0)/len)) on [t0, t0 + len], else 0, with its
/// first and second derivatives.
pub fn bump(c: &Coeffs, tau: f64) -> (f64, f64, f64) {
    if c.bump_a == 0.0 || tau < c.bump_t0 || tau > c.bump_t0 + c.bump_len {
        return (0.0, 0.0, 0.0);
    }
    let k = 2.0 * PI / c.bump_len;
    let ph = k * (tau - c.bump_t0);
    let h = 0.5 * c.bump_a;
    (h * (1.0 - ph.cos()), h * k * ph.sin(), h * k * k * ph.cos())
}

/// Why an integration stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stop {
    /// A state became non-finite or |u| or |v| exceeded [`DIVERGENCE_BOUND`].
    Diverged,
    /// Full model: the air gap closed (gap <= contact margin).
    Contact,
}

/// The maglev model of one parameter point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maglev {
    pub variant: Variant,
    pub c: Coeffs,
}

impl Maglev {
    /// The model of parameter set `p` with magnet model `variant`.
    pub fn new(variant: Variant, p: &Params) -> Maglev {
        Maglev {
            variant,
            c: Coeffs::new(p),
        }
    }

    /// u'' and the coil current over i0 for state `s` under excitation `e`.
    pub fn accel(&self, s: &State, e: &Excitation) -> (f64, f64) {
        let c = &self.c;
        let fs = c.ze * s[3] + s[2] + c.al * s[2] * s[2] * s[2];
        match self.variant {
            Variant::Linearized => {
                // gam u'' + dl u' + kap u - Fs = force + kap rho + dl rho' + (gam - 1) rho''
                let drive = e.force + c.kap * e.rho + c.dl * e.drho + (c.gam - 1.0) * e.ddrho;
                let ud = (drive - c.dl * s[1] - c.kap * s[0] + fs) / c.gam;
                // i/i0 = 1 + gp e + gd e' + ga e'', e = rho - u (gap error, MODEL.md 2.3)
                let j =
                    1.0 + c.gp * (e.rho - s[0]) + c.gd * (e.drho - s[1]) + c.ga * (e.ddrho - ud);
                (ud, j)
            }
            Variant::Full => {
                // MODEL.md §2.6: u'' is implicit through the acceleration feedback; the
                // quadratic for the current is solved exactly, with the clamp i >= 0.
                let gap = 1.0 + e.rho - s[0];
                let k = c.wm / (gap * gap);
                let q0 = c.wn - fs - e.force;
                let jb = 1.0 + c.gp * (e.rho - s[0]) + c.gd * (e.drho - s[1]) + c.ga * e.ddrho;
                let j = if c.ga > 0.0 {
                    let q = jb + c.ga * q0;
                    if q <= 0.0 {
                        0.0
                    } else {
                        2.0 * q / (1.0 + (1.0 + 4.0 * c.ga * k * q).sqrt())
                    }
                } else {
                    jb.max(0.0)
                };
                (k * j * j - q0, j)
            }
        }
    }

    /// Time derivative of the state: v'' = -u'' - Fs/mu.
    pub fn deriv(&self, s: &State, e: &Excitation) -> State {
        let c = &self.c;
        let fs = c.ze * s[3] + s[2] + c.al * s[2] * s[2] * s[2];
        let ud = self.accel(s, e).0;
        State::new(s[1], ud, s[3], -ud - fs / c.mu)
    }

    /// d(deriv)/d(state): analytic for the linearised magnet, central differences for the
    /// full one (its clamp has a kink at i = 0).
    pub fn jacobian(&self, s: &State, e: &Excitation) -> Matrix4<f64> {
        match self.variant {
            Variant::Linearized => {
                let c = &self.c;
                let fv = 1.0 + 3.0 * c.al * s[2] * s[2];
                let (g, mu) = (c.gam, c.mu);
                let a = [-c.kap / g, -c.dl / g, fv / g, c.ze / g];
                #[rustfmt::skip]
                let j = Matrix4::new(
                    0.0, 1.0, 0.0, 0.0,
                    a[0], a[1], a[2], a[3],
                    0.0, 0.0, 0.0, 1.0,
                    -a[0], -a[1], -a[2] - fv / mu, -a[3] - c.ze / mu,
                );
                j
            }
            Variant::Full => {
                let mut j = Matrix4::zeros();
                for k in 0..4 {
                    let h = 1e-6 * (1.0 + s[k].abs());
                    let (mut sp, mut sm) = (*s, *s);
                    sp[k] += h;
                    sm[k] -= h;
                    j.set_column(k, &((self.deriv(&sp, e) - self.deriv(&sm, e)) / (2.0 * h)));
                }
                j
            }
        }
    }

    /// Divergence (trace of the Jacobian) of the linearised field: the constant
    /// -(dl + ze)/gam - ze/mu.
    pub fn divergence_linearized(&self) -> f64 {
        let c = &self.c;
        -(c.dl + c.ze) / c.gam - c.ze / c.mu
    }

    /// Whether the state ends the integration; `rho` is the track irregularity then.
    pub fn stop(&self, s: &State, rho: f64) -> Option<Stop> {
        if !s.iter().all(|x| x.is_finite())
            || s[0].abs() > DIVERGENCE_BOUND
            || s[2].abs() > DIVERGENCE_BOUND
        {
            return Some(Stop::Diverged);
        }
        if self.variant == Variant::Full && 1.0 + rho - s[0] <= self.c.margin {
            return Some(Stop::Contact);
        }
        None
    }

    /// One classical RK4 step of size `h` from `(tau, s)` under all inputs.
    pub fn rk4_step(&self, tau: f64, s: &State, h: f64) -> State {
        let f = |t: f64, y: &State| self.deriv(y, &excitation(&self.c, t));
        let k1 = f(tau, s);
        let k2 = f(tau + 0.5 * h, &(s + k1 * (0.5 * h)));
        let k3 = f(tau + 0.5 * h, &(s + k2 * (0.5 * h)));
        let k4 = f(tau + h, &(s + k3 * h));
        s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }

    /// `steps` RK4 steps of `h` from `(0, s0)`, calling `observe(tau, s)` at the start and
    /// after every step; stops (returning the last good state) at the first state that meets
    /// the stop condition.
    pub fn integrate(
        &self,
        s0: State,
        h: f64,
        steps: usize,
        mut observe: impl FnMut(f64, &State),
    ) -> (State, Option<(Stop, f64)>) {
        let mut s = s0;
        observe(0.0, &s);
        for k in 0..steps {
            let t = (k + 1) as f64 * h;
            let next = self.rk4_step(k as f64 * h, &s, h);
            if let Some(stop) = self.stop(&next, bump(&self.c, t).0) {
                return (s, Some((stop, t)));
            }
            s = next;
            observe(t, &s);
        }
        (s, None)
    }

    /// The state one forcing period after `s` at forcing phase 0 (sinusoidal force alone,
    /// `n` RK4 steps), or the stop and its time from the start of the period.
    pub fn advance_period(&self, s: &State, n: u32) -> Result<State, (Stop, f64)> {
        let h = self.c.period() / n as f64;
        // cos of the forcing phase 2 pi m / (2 n) at half step m (m = 2 n reads m = 0).
        let n2 = 2 * n as usize;
        let force = |m: usize| Excitation {
            force: self.c.f * (2.0 * PI * (m % n2) as f64 / n2 as f64).cos(),
            ..Excitation::default()
        };
        let mut x = *s;
        for k in 0..n as usize {
            let (e0, e1, e2) = (force(2 * k), force(2 * k + 1), force(2 * k + 2));
            let k1 = self.deriv(&x, &e0);
            let k2 = self.deriv(&(x + k1 * (0.5 * h)), &e1);
            let k3 = self.deriv(&(x + k2 * (0.5 * h)), &e1);
            let k4 = self.deriv(&(x + k3 * h), &e2);
            let next = x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            if let Some(stop) = self.stop(&next, 0.0) {
                return Err((stop, (k + 1) as f64 * h));
            }
            x = next;
        }
        Ok(x)
    }
}

/// Oracle: central finite differences of the oracle's own bump (its derivatives are what
/// the linearised and full right-hand sides see).
#[test]
fn oracle_bump_derivatives_match_finite_differences() {
    let mut p = Params::default();
    p.set("bump_amplitude", 0.002, "bump_amplitude").unwrap();
    let c = Coeffs::new(&p);
    let tau = c.bump_t0 + 0.3 * c.bump_len;
    let h = 1e-5;
    let (r0, d0, dd0) = bump(&c, tau);
    let (rp, dp, _) = bump(&c, tau + h);
    let (rm, dm, _) = bump(&c, tau - h);
    assert!(((rp - rm) / (2.0 * h) - d0).abs() < 1e-7 * d0.abs().max(1.0));
    assert!(((dp - dm) / (2.0 * h) - dd0).abs() < 1e-6 * dd0.abs().max(1.0));
    assert!(r0 > 0.0 && r0 < c.bump_a);
    assert_eq!(bump(&c, c.bump_t0 - 1.0), (0.0, 0.0, 0.0));
}

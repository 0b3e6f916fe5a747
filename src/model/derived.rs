//! Derived quantities (MODEL.md §2.2, §2.5) and the normalised coefficients (§3).
//!
//! Nothing here is typed in: W, Km, i0, ki, kc, Me, De, Ke and w0 are computed from the SI
//! parameters, and the integrators advance the normalised form with the coefficients of
//! [`Coeffs`]. The sweeps and kernels take the same quantities from the model files'
//! `[derived]` sections instead (`models/maglev_*.toml`; tests/model_def.rs holds the two equal).

use super::params::{Params, NP};

/// Permeability of vacuum, H/m (MODEL.md §1, standard value).
pub const MU0: f64 = 4.0 * std::f64::consts::PI * 1e-7;

/// Dimensional derived quantities of one parameter set (MODEL.md §2.2, §2.5, §6).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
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
    /// Apparent frame mass m1 + ki ka, kg (seed eq. 7).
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

/// Named accessors into a parameter array (order of `PARAMS`).
pub(crate) mod ix {
    pub const M1: usize = 0;
    pub const M2: usize = 1;
    pub const K1: usize = 2;
    pub const K3: usize = 3;
    pub const C: usize = 4;
    pub const N: usize = 5;
    pub const S: usize = 6;
    pub const C0: usize = 7;
    pub const G: usize = 8;
    pub const KP: usize = 9;
    pub const KD: usize = 10;
    pub const KA: usize = 11;
    pub const F0: usize = 12;
    pub const OMEGA: usize = 13;
    pub const SHOCK_FORCE: usize = 14;
    pub const SHOCK_START: usize = 15;
    pub const SHOCK_DURATION: usize = 16;
    pub const BUMP_AMPLITUDE: usize = 17;
    pub const BUMP_START: usize = 18;
    pub const BUMP_DURATION: usize = 19;
    pub const CONTACT_MARGIN: usize = 20;
}

impl Derived {
    /// Computes the derived quantities of `p`.
    pub fn new(p: &Params) -> Derived {
        let v = &p.values;
        let w = (v[ix::M1] + v[ix::M2]) * v[ix::G];
        let mu_n2_s = MU0 * v[ix::N] * v[ix::N] * v[ix::S];
        let km = mu_n2_s / 4.0;
        let c0 = v[ix::C0];
        let i0 = p.i0.unwrap_or_else(|| 2.0 * c0 * (w / mu_n2_s).sqrt());
        let ki = 2.0 * km * i0 / (c0 * c0);
        let kc = 2.0 * km * i0 * i0 / (c0 * c0 * c0);
        let me = v[ix::M1] + ki * v[ix::KA];
        let de = ki * v[ix::KD];
        let ke = ki * v[ix::KP] - kc;
        let w0 = (v[ix::K1] / v[ix::M1]).sqrt();
        Derived {
            w,
            km,
            i0,
            ki,
            kc,
            me,
            de,
            ke,
            w0,
            omega: v[ix::OMEGA] * w0,
        }
    }

    /// Magnet force at the equilibrium current and gap divided by the weight (1 unless
    /// `i0` was overridden).
    pub fn force_balance(&self, c0: f64) -> f64 {
        self.km * self.i0 * self.i0 / (c0 * c0) / self.w
    }
}

/// Coefficients of the normalised model (MODEL.md §3): length c0, time 1/w0.
///
/// The linearised model uses `gam, mu, dl, ze, kap, al, f`; the full model (§2.6) also uses
/// `wn, wm, gp, gd, ga` (weight, magnet force at i0, and the gains in units of i0 per gap and
/// per time scale). The inputs are in normalised time and force as well.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Coeffs {
    /// Me/m1.
    pub gam: f64,
    /// m2/m1.
    pub mu: f64,
    /// De/(m1 w0).
    pub dl: f64,
    /// c/(m1 w0).
    pub ze: f64,
    /// Ke/k1.
    pub kap: f64,
    /// k3 c0^2/k1.
    pub al: f64,
    /// F0/(k1 c0).
    pub f: f64,
    /// Normalised forcing frequency.
    pub omega: f64,
    /// Weight W/(k1 c0).
    pub wn: f64,
    /// Magnet force at (i0, c0) over k1 c0 (equals `wn` unless i0 is overridden).
    pub wm: f64,
    /// kp c0/i0.
    pub gp: f64,
    /// kd c0 w0/i0.
    pub gd: f64,
    /// ka c0 w0^2/i0.
    pub ga: f64,
    /// Shock force over k1 c0.
    pub shock_f: f64,
    /// Shock start, normalised time.
    pub shock_t0: f64,
    /// Shock end, normalised time.
    pub shock_t1: f64,
    /// Bump height over c0.
    pub bump_a: f64,
    /// Bump start, normalised time.
    pub bump_t0: f64,
    /// Bump length, normalised time.
    pub bump_len: f64,
    /// Contact margin over c0 (full model).
    pub margin: f64,
}

impl Coeffs {
    /// Normalised coefficients of `p`.
    pub fn new(p: &Params) -> Coeffs {
        let d = Derived::new(p);
        Coeffs::from_derived(&p.values, &d)
    }

    /// Normalised coefficients from the SI values and their derived quantities.
    pub fn from_derived(v: &[f64; NP], d: &Derived) -> Coeffs {
        let m1 = v[ix::M1];
        let k1 = v[ix::K1];
        let c0 = v[ix::C0];
        let w0 = d.w0;
        let k1c0 = k1 * c0;
        Coeffs {
            gam: d.me / m1,
            mu: v[ix::M2] / m1,
            dl: d.de / (m1 * w0),
            ze: v[ix::C] / (m1 * w0),
            kap: d.ke / k1,
            al: v[ix::K3] * c0 * c0 / k1,
            f: v[ix::F0] / k1c0,
            omega: v[ix::OMEGA],
            wn: d.w / k1c0,
            wm: d.km * d.i0 * d.i0 / (c0 * c0) / k1c0,
            gp: v[ix::KP] * c0 / d.i0,
            gd: v[ix::KD] * c0 * w0 / d.i0,
            ga: v[ix::KA] * c0 * w0 * w0 / d.i0,
            shock_f: v[ix::SHOCK_FORCE] / k1c0,
            shock_t0: v[ix::SHOCK_START] * w0,
            shock_t1: (v[ix::SHOCK_START] + v[ix::SHOCK_DURATION]) * w0,
            bump_a: v[ix::BUMP_AMPLITUDE] / c0,
            bump_t0: v[ix::BUMP_START] * w0,
            bump_len: v[ix::BUMP_DURATION] * w0,
            margin: v[ix::CONTACT_MARGIN] / c0,
        }
    }

    /// Forcing period in normalised time, 2 pi / Omega.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the names in the `PARAMS` table (the hand-written indices must follow it).
    #[test]
    fn named_indices_follow_the_parameter_table() {
        use crate::model::PARAMS;
        let pairs = [
            (ix::M1, "m1"),
            (ix::M2, "m2"),
            (ix::K1, "k1"),
            (ix::K3, "k3"),
            (ix::C, "c"),
            (ix::N, "N"),
            (ix::S, "S"),
            (ix::C0, "c0"),
            (ix::G, "g"),
            (ix::KP, "kp"),
            (ix::KD, "kd"),
            (ix::KA, "ka"),
            (ix::F0, "F0"),
            (ix::OMEGA, "Omega"),
            (ix::SHOCK_FORCE, "shock_force"),
            (ix::SHOCK_START, "shock_start"),
            (ix::SHOCK_DURATION, "shock_duration"),
            (ix::BUMP_AMPLITUDE, "bump_amplitude"),
            (ix::BUMP_START, "bump_start"),
            (ix::BUMP_DURATION, "bump_duration"),
            (ix::CONTACT_MARGIN, "contact_margin"),
        ];
        assert_eq!(pairs.len(), PARAMS.len());
        for (i, name) in pairs {
            assert_eq!(PARAMS[i].name, name);
        }
    }

    /// Oracle: the derived values printed in MODEL.md §6 (independent computation).
    #[test]
    fn default_derived_values_match_model_md() {
        let p = Params::default();
        let d = Derived::new(&p);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(d.w, 294300.0) < 1e-9);
        assert!(rel(d.km, 0.0325720) < 1e-5);
        assert!(rel(d.i0, 30.0589) < 1e-5);
        assert!(rel(d.ki, 19581.6) < 1e-5);
        assert!(rel(d.kc, 5.88600e7) < 1e-5);
        assert!(rel(d.me, 15790.8) < 1e-5);
        assert!(rel(d.de, -17623.4) < 1e-5);
        assert!(rel(d.ke, 8.99599e7) < 1e-5);
        assert!(rel(d.w0, 18.25742) < 1e-6);
        assert!(rel(d.omega, 62.0752) < 1e-5);
        assert!((d.force_balance(0.01) - 1.0).abs() < 1e-12);
        let c = Coeffs::new(&p);
        assert!(rel(c.gam, 2.63180) < 1e-5);
        assert!(rel(c.mu, 4.0) < 1e-12);
        assert!(rel(c.dl, -0.160879) < 1e-5);
        assert!(rel(c.ze, 0.547723) < 1e-5);
        assert!(rel(c.kap, 44.9800) < 1e-5);
        assert!(rel(c.al, 0.0125) < 1e-12);
        assert!(rel(c.f, 550.0) < 1e-12);
        assert!(rel(c.wm, c.wn) < 1e-12);
    }
}

//! Right-hand side of the normalised 2-DOF maglev suspension (MODEL.md §2.5, §2.6, §3).
//!
//! State `s = (u, u', v, v')`: frame displacement x/c0 (up = toward the rail), its rate in
//! normalised time tau = w0 t, relative spring displacement y/c0 = (z2 - z1)/c0 and its rate.
//! The model files `models/maglev_*.toml` state the same equations; tests/model_def.rs holds
//! them equal.
//!
//! Open doubts carried from MODEL.md §9: the sign of the control law (gap-error feedback,
//! so Me = m1 + ki ka), the normalisation basis (w0 = sqrt(k1/m1)), the deviation form of the
//! cubic spring, and the use of the inverse-square magnet (the full variant is our addition,
//! the seed paper integrates the linearised one).

use super::derived::Coeffs;
use super::State;

/// Which magnet model the right-hand side uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// The seed paper's eq. 7: magnet force linearised at (i0, c0), cubic spring only.
    #[default]
    Linearized,
    /// Inverse-square magnet, unipolar current clamp at 0, rail-contact event (MODEL.md §2.6).
    Full,
}

impl Variant {
    /// Name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Linearized => "linearized",
            Variant::Full => "full",
        }
    }
}

/// Normalised external inputs at one instant: force on the frame and track irregularity.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Excitation {
    /// External force on the frame over k1 c0 (sinusoid plus shock).
    pub force: f64,
    /// Track irregularity r/c0 (up = away from the magnet).
    pub rho: f64,
    /// d rho / d tau.
    pub drho: f64,
    /// d^2 rho / d tau^2.
    pub ddrho: f64,
}

impl Excitation {
    /// The sinusoidal or shock force `x` alone (no track irregularity).
    #[inline]
    pub fn force(x: f64) -> Excitation {
        Excitation {
            force: x,
            ..Excitation::default()
        }
    }
}

/// Why an integration stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// A state became non-finite or |u| or |v| exceeded [`DIVERGENCE_BOUND`].
    Diverged,
    /// Full model: the air gap closed (gap <= contact margin).
    Contact,
}

impl std::fmt::Display for Stop {
    /// "diverged" or "touched the rail", for sentences like "the trajectory diverged at ...".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stop::Diverged => "diverged",
            Stop::Contact => "touched the rail",
        })
    }
}

/// Divergence bound on |u| and |v| (normalised, MODEL.md §7.9: bounded chaos stays below
/// ~145, divergent runs reach 1e8).
pub const DIVERGENCE_BOUND: f64 = 1e4;

/// Accelerations and coil current at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accel {
    /// u''.
    pub u: f64,
    /// v''.
    pub v: f64,
    /// Coil current over i0.
    pub current: f64,
}

/// The maglev model of one parameter point, ready to evaluate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maglev {
    /// Magnet model.
    pub variant: Variant,
    /// Normalised coefficients.
    pub c: Coeffs,
}

impl Maglev {
    /// Spring-plus-damper force ze v' + v + al v^3 (normalised).
    #[inline]
    pub fn spring(&self, s: &State) -> f64 {
        let c = &self.c;
        c.ze * s[3] + s[2] + c.al * s[2] * s[2] * s[2]
    }

    /// Accelerations and coil current for state `s` under excitation `e`.
    #[inline]
    pub fn accel(&self, s: &State, e: &Excitation) -> Accel {
        let c = &self.c;
        let fs = self.spring(s);
        let (ud, current) = match self.variant {
            Variant::Linearized => {
                // gam u'' + dl u' + kap u - Fs = force + kap rho + dl rho' + (gam - 1) rho''
                let drive = e.force + c.kap * e.rho + c.dl * e.drho + (c.gam - 1.0) * e.ddrho;
                let ud = (drive - c.dl * s[1] - c.kap * s[0] + fs) / c.gam;
                // i/i0 = 1 + gp e + gd e' + ga e'', e = rho - u (gap error, MODEL.md 2.3)
                let j =
                    1.0 + c.gp * (e.rho - s[0]) + c.gd * (e.drho - s[1]) + c.ga * (e.ddrho - ud);
                (ud, j)
            }
            Variant::Full => self.full_accel(s, e, fs),
        };
        Accel {
            u: ud,
            v: -ud - fs / c.mu,
            current,
        }
    }

    /// Full model (MODEL.md §2.6): the acceleration feedback makes u'' implicit; the quadratic
    /// for the current is solved exactly, with the unipolar clamp i >= 0.
    #[inline]
    fn full_accel(&self, s: &State, e: &Excitation, fs: f64) -> (f64, f64) {
        let c = &self.c;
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

    /// Time derivative of the state.
    #[inline]
    pub fn deriv(&self, s: &State, e: &Excitation) -> State {
        let a = self.accel(s, e);
        State::new(s[1], a.u, s[3], a.v)
    }

    /// Whether the state ends the integration: divergence (both variants) or rail contact
    /// (full variant). `rho` is the track irregularity at that instant.
    #[inline]
    pub fn stop(&self, s: &State, rho: f64) -> Option<Stop> {
        let finite = s.iter().all(|x| x.is_finite());
        if !finite || s[0].abs() > DIVERGENCE_BOUND || s[2].abs() > DIVERGENCE_BOUND {
            return Some(Stop::Diverged);
        }
        if self.variant == Variant::Full && 1.0 + rho - s[0] <= self.c.margin {
            return Some(Stop::Contact);
        }
        None
    }
}

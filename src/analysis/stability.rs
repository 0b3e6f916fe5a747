//! Linear stability of the equilibrium (MODEL.md §5): characteristic polynomial, Hurwitz test,
//! eigenvalues of the dimensional Jacobian and the Hopf boundary kd_crit in the velocity gain.
//!
//! Everything is dimensional (SI, eigenvalues in 1/s). The full magnet model has the same
//! Jacobian at rest (MODEL.md §2.6), so the results hold for both variants. Open doubts
//! (MODEL.md §9): the sign of the control law fixes Me = m1 + ki ka and Ke = ki kp - kc; the
//! seed paper's kd_crit = 0 holds only for c = 0, where it is degenerate (both pairs imaginary).
//!
//! Against MODEL.md §5: a0 > 0 (ka > -m1/ki) is not necessary. For a0 < 0 the Hurwitz
//! criterion applies to -p (all a_i < 0, D2 > 0, D3 < 0), and that "inverted" regime
//! (ka < -m1/ki, kp < i0/c0, kd strongly negative) has all eigenvalues in the left half-plane.

mod cubic;
mod display;

use nalgebra::{Complex, Matrix4, Schur};

use crate::error::{Error, Result};
use crate::model::{check_range, ix, Derived, Params, PARAMS};
use cubic::largest_real_root;
use display::sig;

/// QR iterations allowed per Schur decomposition (a 4x4 converges in about ten).
const MAX_QR_ITER: usize = 500;

/// Linear stability of one parameter set (MODEL.md §5, seed eqs. 20-27).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StabilityReport {
    /// Coefficients a0..a4 of Me m2 det(sI - A); a_i in kg^2 s^-i (seed eq. 23).
    pub a: [f64; 5],
    /// Hurwitz determinants D1..D4 (seed eqs. 25-26).
    pub hurwitz: [f64; 4],
    /// Eigenvalues (re, im) of the Jacobian at rest, 1/s, real part descending.
    pub eigenvalues: Vec<[f64; 2]>,
    /// Largest real part of the eigenvalues, 1/s.
    pub max_real: f64,
    /// Hurwitz verdict: all a_i > 0, D2 > 0 and D3 > 0 (for a0 < 0: the same for -p).
    pub stable: bool,
    /// a0 < 0 (ka < -m1/ki): negative apparent mass; stability then needs all a_i < 0.
    pub inverted: bool,
    /// The first condition that fails, as a sentence naming the gain to change.
    pub failing: Option<String>,
    /// i0/c0, A/m: a4 > 0 iff kp > kp_min.
    pub kp_min: f64,
    /// -m1/ki, A s^2/m: a0 > 0 iff ka > ka_min.
    pub ka_min: f64,
    /// Stability boundary in kd (A s/m): stable iff kd > kd_crit (kd < kd_crit if `inverted`);
    /// `None` if a0 and a4 differ in sign or a4 = 0 (no kd stabilises).
    pub kd_crit: Option<f64>,
    /// Frequency sqrt(a3/a1) of the imaginary pair at kd_crit, rad/s; `None` for c = 0
    /// (both pairs are imaginary there: a degenerate double Hopf).
    pub hopf_omega: Option<f64>,
    /// d(Re lambda)/d(kd) of the critical pair at kd_crit, m/(A s^2) (central difference).
    pub transversality: Option<f64>,
}

/// The dimensional quantities the linear analysis needs.
#[derive(Debug, Clone, Copy)]
struct Lin {
    m1: f64,
    m2: f64,
    k1: f64,
    c: f64,
    ki: f64,
    me: f64,
    de: f64,
    ke: f64,
    /// i0/c0, A/m.
    kp_min: f64,
}

impl Lin {
    fn new(p: &Params) -> Lin {
        let d = Derived::new(p);
        let v = &p.values;
        Lin {
            m1: v[ix::M1],
            m2: v[ix::M2],
            k1: v[ix::K1],
            c: v[ix::C],
            ki: d.ki,
            me: d.me,
            de: d.de,
            ke: d.ke,
            kp_min: d.i0 / v[ix::C0],
        }
    }

    /// The same set with frame damping De.
    fn with_de(self, de: f64) -> Lin {
        Lin { de, ..self }
    }

    /// a0..a4 (seed eq. 23).
    fn coefficients(&self) -> [f64; 5] {
        let Lin {
            m2,
            k1,
            c,
            me,
            de,
            ke,
            ..
        } = *self;
        [
            me * m2,
            c * (me + m2) + m2 * de,
            k1 * (me + m2) + m2 * ke + c * de,
            c * ke + k1 * de,
            k1 * ke,
        ]
    }

    /// Jacobian of (x, x', y, y') at rest (MODEL.md §5, seed eqs. 21-22).
    fn jacobian(&self) -> Matrix4<f64> {
        let Lin {
            m2,
            k1,
            c,
            me,
            de,
            ke,
            ..
        } = *self;
        let r = (me + m2) / (me * m2);
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0,      1.0,      0.0,     0.0,
            -ke / me, -de / me, k1 / me, c / me,
            0.0,      0.0,      0.0,     1.0,
            ke / me,  de / me,  -k1 * r, -c * r,
        );
        a
    }

    /// Coefficients [c3, c2, c1, c0] of D3 as a cubic in De (MODEL.md §5).
    fn d3_cubic(&self) -> [f64; 4] {
        let Lin {
            m2, k1, c, me, ke, ..
        } = *self;
        let s = me + m2;
        let b = k1 * s - m2 * ke;
        [
            c * k1 * m2,
            c * c * (k1 * s + m2 * ke) + k1 * k1 * m2 * m2,
            c * (c * c * ke * s + b * b + 2.0 * k1 * m2 * m2 * ke),
            c * c * m2 * m2 * ke * ke,
        ]
    }

    /// Critical frame damping De (N s/m), the stability boundary of the damping.
    ///
    /// Normal case a0, a4 > 0: stable iff De exceeds the largest real root of D3(De) (at
    /// a1 = 0 or a3 = 0 D3 <= 0, so above that root a1, a3 > 0 too and D2, a2 > 0 follow).
    /// Inverted case a0, a4 < 0: -p has the normal structure with De -> -De, so stable iff
    /// De is below the smallest real root. The root is exactly 0 for c = 0
    /// (D3 = k1^2 m2^2 De^2). `None` if a0 and a4 differ in sign or a4 = 0: then a real
    /// eigenvalue is >= 0 for every kd.
    fn de_crit(&self) -> Option<f64> {
        if self.me * self.ke <= 0.0 {
            return None;
        }
        if self.c == 0.0 {
            return Some(0.0);
        }
        let q = self.d3_cubic();
        Some(if self.me > 0.0 {
            largest_real_root(q)
        } else {
            -largest_real_root([q[0], -q[1], q[2], -q[3]])
        })
    }
}

/// Hurwitz determinants D1..D4 of a0 s^4 + a1 s^3 + a2 s^2 + a3 s + a4 (seed eqs. 25-26).
pub fn hurwitz(a: &[f64; 5]) -> [f64; 4] {
    let d2 = a[1] * a[2] - a[0] * a[3];
    let d3 = a[1] * a[2] * a[3] - a[0] * a[3] * a[3] - a[1] * a[1] * a[4];
    [a[1], d2, d3, a[4] * d3]
}

/// Characteristic coefficients a0..a4 (seed eq. 23) of `p`, a_i in kg^2 s^-i.
pub fn coefficients(p: &Params) -> [f64; 5] {
    Lin::new(p).coefficients()
}

/// Jacobian of the dimensional state (x, x', y, y') at rest (MODEL.md §5), time in s.
pub fn jacobian(p: &Params) -> Matrix4<f64> {
    Lin::new(p).jacobian()
}

/// Eigenvalues of `a`, or `None` if an entry is not finite or the QR iteration does not
/// converge (on `a` nor on its transpose, which takes a different path).
fn eigen(a: &Matrix4<f64>) -> Option<[Complex<f64>; 4]> {
    if !a.iter().all(|x| x.is_finite()) {
        return None;
    }
    let s = Schur::try_new(*a, f64::EPSILON, MAX_QR_ITER)
        .or_else(|| Schur::try_new(a.transpose(), f64::EPSILON, MAX_QR_ITER))?;
    let e = s.complex_eigenvalues();
    Some([e[0], e[1], e[2], e[3]])
}

/// Largest real part of the Jacobian's eigenvalues, 1/s (one 4x4 Schur decomposition, about
/// a microsecond, for stability maps). NaN if Me = 0 or the QR iteration fails.
pub fn max_real_eigenvalue(p: &Params) -> f64 {
    eigen(&Lin::new(p).jacobian()).map_or(f64::NAN, |e| {
        e.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
    })
}

/// Stability boundary in kd, A s/m (c >= 0): kd = De/ki at the root of the cubic D3(De)
/// of MODEL.md §5, exactly 0 for c = 0. Normal case (a0, a4 > 0): stable iff kd > kd_crit,
/// the largest real root. Inverted case (a0, a4 < 0): stable iff kd < kd_crit, the smallest
/// real root. `None` if a0 and a4 differ in sign or a4 = 0 (no kd stabilises).
pub fn kd_crit(p: &Params) -> Option<f64> {
    let l = Lin::new(p);
    l.de_crit().map(|de| de / l.ki)
}

/// Checks the parameters the linear analysis uses; errors name the field and its range.
fn validate(p: &Params) -> Result<()> {
    let used = [
        ix::M1,
        ix::M2,
        ix::K1,
        ix::C,
        ix::N,
        ix::S,
        ix::C0,
        ix::G,
        ix::KP,
        ix::KD,
        ix::KA,
    ];
    for i in used {
        let s = &PARAMS[i];
        check_range(&format!("params.{}", s.name), p.values[i], s.min, s.max)?;
    }
    if let Some(i0) = p.i0 {
        if !(i0.is_finite() && i0 > 0.0) {
            return Err(Error::OutOfRange {
                field: "params.i0".into(),
                value: i0.to_string(),
                allowed: "finite and > 0 A".into(),
            });
        }
    }
    let l = Lin::new(p);
    if l.me.abs() <= 1e-12 * l.m1 {
        return Err(Error::invalid(
            "params.ka",
            format!(
                "the apparent frame mass Me = m1 + ki ka vanishes at ka = -m1/ki = {} A s^2/m, \
                 where the model is singular; change ka",
                sig(-l.m1 / l.ki, 7)
            ),
        ));
    }
    Ok(())
}

/// Full linear stability report of `p` (MODEL.md §5); errors name an out-of-range field.
pub fn analyze(p: &Params) -> Result<StabilityReport> {
    validate(p)?;
    let l = Lin::new(p);
    let a = l.coefficients();
    let d = hurwitz(&a);
    let e = eigen(&l.jacobian()).ok_or_else(|| {
        Error::invalid(
            "params",
            "the eigenvalue iteration did not converge for this parameter set",
        )
    })?;
    let mut eig: Vec<[f64; 2]> = e.iter().map(|z| [z.re, z.im]).collect();
    eig.sort_by(|x, y| y[0].total_cmp(&x[0]).then(y[1].total_cmp(&x[1])));
    let de_crit = l.de_crit();
    let kd_crit = de_crit.map(|de| de / l.ki);
    let (stable, failing) = verdict(&l, &a, &d, kd_crit);
    let (hopf_omega, transversality) = match de_crit {
        Some(de) if l.c > 0.0 => hopf(&l, de),
        _ => (None, None),
    };
    Ok(StabilityReport {
        a,
        hurwitz: d,
        max_real: eig[0][0],
        eigenvalues: eig,
        stable,
        inverted: a[0] < 0.0,
        failing,
        kp_min: l.kp_min,
        ka_min: -l.m1 / l.ki,
        kd_crit,
        hopf_omega,
        transversality,
    })
}

/// Hurwitz verdict and the first failing condition as a sentence naming the gain. For
/// a0 > 0: a_i > 0, D2 > 0, D3 > 0 (seed eq. 24); for a0 < 0 the same for -p (see the module
/// doc). Order: a4 against a0 (kp, ka), then a1, a3, a2, D2, D3 (kd).
fn verdict(l: &Lin, a: &[f64; 5], d: &[f64; 4], kd_crit: Option<f64>) -> (bool, Option<String>) {
    let inv = a[0] < 0.0;
    let s = if inv { -1.0 } else { 1.0 };
    let (rel, dir, cmp) = if inv {
        (">= 0", "be below", "<")
    } else {
        ("<= 0", "exceed", ">")
    };
    let crit = || match kd_crit {
        Some(k) => format!("kd_crit = {} A s/m", sig(k, 7)),
        None => "kd_crit (none)".into(),
    };
    let kd_bound = |name: &str, formula: &str, de: f64| {
        format!(
            "{name} {rel}: kd must {dir} {formula} = {} A s/m (stable for kd {cmp} {})",
            sig(de / l.ki, 7),
            crit()
        )
    };
    let failing = if s * a[4] <= 0.0 {
        Some(if inv {
            format!(
                "a0 < 0 but a4 >= 0: ka must exceed -m1/ki = {} A s^2/m",
                sig(-l.m1 / l.ki, 7)
            )
        } else {
            format!("a4 <= 0: kp must exceed i0/c0 = {} A/m", sig(l.kp_min, 7))
        })
    } else if s * a[1] <= 0.0 {
        let de = -l.c * (l.me + l.m2) / l.m2;
        Some(kd_bound("a1", "-c (Me + m2)/(m2 ki)", de))
    } else if s * a[3] <= 0.0 {
        Some(kd_bound("a3", "-c Ke/(k1 ki)", -l.c * l.ke / l.k1))
    } else if s * a[2] <= 0.0 {
        Some(if l.c > 0.0 {
            let de = -(l.k1 * (l.me + l.m2) + l.m2 * l.ke) / l.c;
            kd_bound("a2", "-(k1 (Me + m2) + m2 Ke)/(c ki)", de)
        } else {
            format!("a2 {rel}: k1 (Me + m2) + m2 Ke has the wrong sign; change kp or ka")
        })
    } else if d[1] <= 0.0 {
        Some(format!("D2 <= 0: kd must {dir} {}", crit()))
    } else if s * d[2] <= 0.0 {
        Some(format!("D3 {rel}: kd must {dir} {}", crit()))
    } else {
        None
    };
    (failing.is_none(), failing)
}

/// Hopf frequency sqrt(a3/a1) at De = `de`, and d(Re lambda)/d(kd) of the eigenvalue nearest
/// i wH by central differences.
fn hopf(l: &Lin, de: f64) -> (Option<f64>, Option<f64>) {
    let a = l.with_de(de).coefficients();
    let wh2 = a[3] / a[1];
    if !(wh2.is_finite() && wh2 > 0.0) {
        return (None, None);
    }
    let wh = wh2.sqrt();
    // A damping step that moves Re lambda by about 1e-6 wH.
    let h = 1e-6 * l.me.abs() * wh;
    let target = Complex::new(0.0, wh);
    let re_near = |de: f64| {
        eigen(&l.with_de(de).jacobian()).map(|e| {
            e.iter()
                .min_by(|x, y| (**x - target).norm().total_cmp(&(**y - target).norm()))
                .map_or(f64::NAN, |z| z.re)
        })
    };
    let slope = match (re_near(de + h), re_near(de - h)) {
        (Some(up), Some(down)) => Some((up - down) / (2.0 * h) * l.ki),
        _ => None,
    };
    (Some(wh), slope)
}

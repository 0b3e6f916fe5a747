//! External inputs in normalised time (MODEL.md §2.7): the sinusoidal force, the rectangular
//! shock pulse and the one-bump track irregularity. Shapes of the shock and the bump are
//! assumptions [A]; all inputs are optional and add up.

use super::derived::Coeffs;
use super::maglev::Excitation;
use std::f64::consts::PI;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Coeffs, Params};

    /// Oracle: the bump's derivatives against central finite differences.
    #[test]
    fn bump_derivatives_match_finite_differences() {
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
}

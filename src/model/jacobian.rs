//! Jacobian of the normalised right-hand side with respect to the state (variational
//! equations for Lyapunov exponents and Floquet multipliers).

use super::{Excitation, Maglev, State, Variant};
use nalgebra::Matrix4;

impl Maglev {
    /// d(deriv)/d(state) at `s` under excitation `e`.
    ///
    /// Linearised variant: analytic. Full variant: central differences (the implicit current
    /// with its clamp has a kink at i = 0; the difference quotient straddles it).
    pub fn jacobian(&self, s: &State, e: &Excitation) -> Matrix4<f64> {
        match self.variant {
            Variant::Linearized => {
                let c = &self.c;
                let fv = 1.0 + 3.0 * c.al * s[2] * s[2];
                let (g, mu) = (c.gam, c.mu);
                let a = [-c.kap / g, -c.dl / g, fv / g, c.ze / g];
                Matrix4::new(
                    0.0,
                    1.0,
                    0.0,
                    0.0,
                    a[0],
                    a[1],
                    a[2],
                    a[3],
                    0.0,
                    0.0,
                    0.0,
                    1.0,
                    -a[0],
                    -a[1],
                    -a[2] - fv / mu,
                    -a[3] - c.ze / mu,
                )
            }
            Variant::Full => {
                let mut j = Matrix4::zeros();
                for k in 0..4 {
                    let h = 1e-6 * (1.0 + s[k].abs());
                    let mut sp = *s;
                    let mut sm = *s;
                    sp[k] += h;
                    sm[k] -= h;
                    let d = (self.deriv(&sp, e) - self.deriv(&sm, e)) / (2.0 * h);
                    j.set_column(k, &d);
                }
                j
            }
        }
    }

    /// Divergence (trace of the Jacobian) of the linearised vector field: the constant
    /// -(dl + ze)/gam - ze/mu, independent of the state.
    pub fn divergence_linearized(&self) -> f64 {
        let c = &self.c;
        -(c.dl + c.ze) / c.gam - c.ze / c.mu
    }
}

#[cfg(test)]
mod tests {
    use crate::model::{Excitation, Maglev, Params, State, Variant};

    /// Oracle: central differences of `deriv` (for the analytic linearised Jacobian) and
    /// the analytic one at rest (for the full model, whose Jacobian at rest equals it).
    #[test]
    fn jacobians_match_finite_differences_and_each_other_at_rest() {
        let p = Params::default();
        let lin = Maglev::new(Variant::Linearized, &p);
        let full = Maglev::new(Variant::Full, &p);
        let e = Excitation {
            force: 3.0,
            ..Default::default()
        };
        let s = State::new(0.3, -1.2, 2.5, 0.7);
        let ja = lin.jacobian(&s, &e);
        let jn = Maglev {
            variant: Variant::Full,
            ..lin
        }
        .jacobian(&s, &e);
        // The numerical branch evaluated on the linearised right-hand side:
        let jfd = {
            let mut j = nalgebra::Matrix4::zeros();
            for k in 0..4 {
                let h = 1e-6;
                let (mut sp, mut sm) = (s, s);
                sp[k] += h;
                sm[k] -= h;
                j.set_column(k, &((lin.deriv(&sp, &e) - lin.deriv(&sm, &e)) / (2.0 * h)));
            }
            j
        };
        assert!((ja - jfd).amax() < 1e-6 * ja.amax());
        assert!(jn.amax() > 0.0);
        let rest = State::zeros();
        let e0 = Excitation::default();
        let diff = (full.jacobian(&rest, &e0) - lin.jacobian(&rest, &e0)).amax();
        assert!(diff < 1e-5 * lin.jacobian(&rest, &e0).amax(), "diff {diff}");
        assert!((lin.jacobian(&s, &e).trace() - lin.divergence_linearized()).abs() < 1e-12);
    }
}

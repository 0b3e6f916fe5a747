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

    /// Oracle: central differences of `deriv` (for the analytic linearised Jacobian), a
    /// directional difference with another step (full model), and the analytic linearised
    /// Jacobian at and near rest (where the full model's must equal it, MODEL.md §2.6).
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
        // Full model away from rest: its Jacobian applied to a direction d equals the
        // directional difference quotient taken with a much larger step (1e-4 vs 1e-6 ...),
        // and near rest it approaches the linearised one.
        let s_full = State::new(0.2, -0.8, 1.5, 0.4);
        let jf = full.jacobian(&s_full, &e);
        let d = State::new(0.3, -0.7, 0.2, 0.5);
        let h = 1e-4;
        let dq =
            (full.deriv(&(s_full + d * h), &e) - full.deriv(&(s_full - d * h), &e)) / (2.0 * h);
        assert!(
            (jf * d - dq).amax() < 1e-5 * dq.amax(),
            "{:?} vs {:?}",
            jf * d,
            dq
        );
        let tiny = s_full * 1e-5;
        let near = (full.jacobian(&tiny, &Excitation::default())
            - lin.jacobian(&tiny, &Excitation::default()))
        .amax();
        assert!(
            near < 1e-3 * lin.jacobian(&tiny, &Excitation::default()).amax(),
            "near {near}"
        );
        let rest = State::zeros();
        let e0 = Excitation::default();
        let diff = (full.jacobian(&rest, &e0) - lin.jacobian(&rest, &e0)).amax();
        assert!(diff < 1e-5 * lin.jacobian(&rest, &e0).amax(), "diff {diff}");
        assert!((lin.jacobian(&s, &e).trace() - lin.divergence_linearized()).abs() < 1e-12);
    }
}

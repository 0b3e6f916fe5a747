//! The tangent method, once for every model and every analysis that uses it (the largest
//! exponent of a chaos map cell, the full spectrum, the spectrum over model time).
//!
//! The state x and c tangent vectors y_1..y_c advance together as one vector
//! z = (x, y_1, .., y_c) of the extended system x' = f(t, x), y_k' = J(t, x) y_k, by
//! [`rk4_stages`] with the model's exact Jacobian taken at the same stage states as f: the
//! tangent map is the exact derivative of the discrete RK4 step, and the state part is the
//! orbit step of `analysis::orbit::model_periods` bit for bit. The forcing comes from a table
//! (`analysis::orbit::trig_table`) as in the orbit and Lyapunov kernels. Row i of J y sums
//! J_ij y_j over j in order, as the generated `model_rhs_tangent` does. The tangents are
//! re-orthonormalised by modified Gram-Schmidt (QR) on a schedule and the logarithms of the
//! norms summed (Benettin et al.).

use super::orbit::{step_trig, STAGE_TRIG};
use crate::error::Error;
use crate::integrate::rk4_stages;
use crate::model::{Evaluator, Model};

/// An orbit with c tangent vectors and the buffers of its steps (allocated once).
#[derive(Debug, Clone)]
pub struct Tangent {
    n: usize,
    z: Vec<f64>,
    next: Vec<f64>,
    work: Vec<f64>,
    jac: Vec<f64>,
}

impl Tangent {
    /// The orbit from `x0` with `c` tangents, started as the first `c` unit vectors.
    pub fn new(x0: &[f64], c: usize) -> Tangent {
        let n = x0.len();
        let len = n * (c + 1);
        let mut z = vec![0.0; len];
        z[..n].copy_from_slice(x0);
        for k in 0..c.min(n) {
            z[n + k * n + k] = 1.0;
        }
        Tangent {
            n,
            z,
            next: vec![0.0; len],
            work: vec![0.0; 5 * len],
            jac: vec![0.0; n * n],
        }
    }

    /// The state.
    pub fn state(&self) -> &[f64] {
        &self.z[..self.n]
    }

    /// Tangent vector `k`.
    pub fn tangent(&self, k: usize) -> &[f64] {
        &self.z[self.n * (k + 1)..self.n * (k + 2)]
    }

    /// One RK4 step of size `h` from time `t` through `ev`, stage s seeing the forcing
    /// `trig[STAGE_TRIG[s]]` (start, middle, end of the step); then `ev`'s stop condition at
    /// `t + h` with `trig[2]`. A stop leaves the orbit at its last good state and returns
    /// the status code.
    #[inline]
    pub fn step(&mut self, ev: &mut Evaluator, t: f64, h: f64, trig: [[f64; 2]; 3]) -> Option<u32> {
        let n = self.n;
        let jac = &mut self.jac;
        rk4_stages(
            t,
            &self.z,
            h,
            &mut self.next,
            &mut self.work,
            |s, ts, z, dz| {
                let (dx, dy) = dz.split_at_mut(n);
                ev.deriv_jacobian_table(ts, &z[..n], trig[STAGE_TRIG[s]], dx, jac);
                for (y, out) in z[n..].chunks_exact(n).zip(dy.chunks_exact_mut(n)) {
                    for (o, row) in out.iter_mut().zip(jac.chunks_exact(n)) {
                        *o = row.iter().zip(y).fold(0.0, |acc, (a, b)| acc + a * b);
                    }
                }
            },
        );
        let code = ev.stop_table(t + h, &self.next[..n], trig[2]);
        if code.is_none() {
            std::mem::swap(&mut self.z, &mut self.next);
        }
        code
    }

    /// Modified Gram-Schmidt on the tangents in place; the log of each tangent's norm
    /// before its normalisation (log |R_kk|) into `logs` (one per tangent).
    pub fn orthonormalise(&mut self, logs: &mut [f64]) {
        let n = self.n;
        let (_, ys) = self.z.split_at_mut(n);
        for (j, log) in logs.iter_mut().enumerate() {
            let (done, rest) = ys.split_at_mut(j * n);
            let yj = &mut rest[..n];
            for qi in done.chunks_exact(n) {
                let r: f64 = qi.iter().zip(yj.iter()).map(|(a, b)| a * b).sum();
                yj.iter_mut().zip(qi).for_each(|(y, q)| *y -= r * q);
            }
            let norm = yj.iter().map(|y| y * y).sum::<f64>().sqrt();
            yj.iter_mut().for_each(|y| *y /= norm);
            *log = norm.ln();
        }
    }
}

/// How a tangent run is cut: steps of size `h`, `table.len() / 2` of them per sample (a
/// forcing period, or a sample interval of an autonomous model), `transient` samples
/// discarded, then `samples` averaged; the tangents re-orthonormalised every `renorm`
/// steps and at the ends of the transient and of the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule<'a> {
    /// The RK4 step, model time.
    pub h: f64,
    /// The forcing (cos, sin) at every half step of one sample (`orbit::trig_table`).
    pub table: &'a [[f64; 2]],
    /// Samples integrated and discarded first.
    pub transient: u64,
    /// Samples averaged.
    pub samples: u64,
    /// Steps between re-orthonormalisations.
    pub renorm: u64,
}

/// Why a tangent run has no result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Lost {
    /// The orbit met the model's stop condition `code` at the end of the step ending at
    /// model time `t`.
    Stopped {
        /// The status code (`STATUS_DIVERGED`, or 2 + event).
        code: u32,
        /// Model time.
        t: f64,
    },
    /// A tangent norm was zero or not finite at the re-orthonormalisation at model time `t`
    /// (the tangent over- or underflowed while the state stayed in bounds).
    Tangent {
        /// Model time.
        t: f64,
    },
}

impl Lost {
    /// The error of an analysis that needs a bounded orbit, naming what happened, its time
    /// in seconds (`time_scale` model time units per second) and `hint`.
    pub fn error(self, model: &Model, time_scale: f64, hint: &str) -> Error {
        let (what, t) = match self {
            Lost::Stopped { code, t } => (model.status_says(code).to_string(), t),
            Lost::Tangent { t } => ("has a tangent that over- or underflowed".to_string(), t),
        };
        Error::Trajectory {
            what,
            t: t / time_scale,
            hint: hint.to_string(),
        }
    }
}

/// What a completed tangent run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Growth {
    /// Sum over the window of each tangent's log-growth (log |R_kk|), in tangent order.
    pub logs: Vec<f64>,
    /// The state at the end of every sample of the window, n values each (empty unless
    /// asked for).
    pub samples: Vec<f64>,
}

/// Runs the orbit from `x0` at time 0 with `c` tangents through `ev` on `schedule`, keeping
/// the window's samples when `keep_samples`.
pub fn run(
    ev: &mut Evaluator,
    x0: &[f64],
    c: usize,
    schedule: &Schedule,
    keep_samples: bool,
) -> Result<Growth, Lost> {
    let Schedule {
        h,
        table,
        transient,
        samples,
        renorm,
    } = *schedule;
    let per = (table.len() / 2) as u64;
    let (first, total) = (transient * per, (transient + samples) * per);
    let mut orbit = Tangent::new(x0, c);
    let (mut sums, mut logs) = (vec![0.0; c], vec![0.0; c]);
    let mut kept = Vec::with_capacity(if keep_samples {
        x0.len() * samples as usize
    } else {
        0
    });
    for g in 0..total {
        let trig = step_trig(table, (g % per) as usize);
        let end = g + 1;
        if let Some(code) = orbit.step(ev, g as f64 * h, h, trig) {
            let t = end as f64 * h;
            return Err(Lost::Stopped { code, t });
        }
        if end % renorm == 0 || end == first || end == total {
            orbit.orthonormalise(&mut logs);
            if logs.iter().any(|l| !l.is_finite()) {
                return Err(Lost::Tangent { t: end as f64 * h });
            }
            if end > first {
                sums.iter_mut().zip(&logs).for_each(|(s, l)| *s += l);
            }
        }
        if keep_samples && end > first && end % per == 0 {
            kept.extend_from_slice(orbit.state());
        }
    }
    Ok(Growth {
        logs: sums,
        samples: kept,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the orbit step of `model_periods` (`rk4_stages` on `deriv_table`; state part,
    /// bit for bit) and central differences of it (tangent part, the derivative of the
    /// discrete step), for both maglev models under a strong force with a track bump.
    #[test]
    fn tangent_step_is_the_derivative_of_the_orbit_step() {
        use crate::model::{Params, Variant};
        for variant in [Variant::Linearized, Variant::Full] {
            let mut p = Params::default();
            p.set("F0", 1e5, "F0").unwrap();
            let model = variant.model();
            let mut ev = model.evaluator(&p.values_for(model));
            let x = [0.3, -1.2, 2.5, 0.7];
            let trig = [[0.9, 0.1], [0.7, 0.2], [0.4, 0.3]];
            let (t, h) = (0.2, 0.01);
            let mut orbit_step = |x: &[f64]| {
                let (mut out, mut work) = ([0.0; 4], [0.0; 20]);
                rk4_stages(t, x, h, &mut out, &mut work, |s, ts, y, dy| {
                    ev.deriv_table(ts, y, trig[STAGE_TRIG[s]], dy)
                });
                out
            };
            let want = orbit_step(&x);
            let mut fd = [[0.0; 4]; 4];
            for (k, col) in fd.iter_mut().enumerate() {
                let d = 1e-5;
                let (mut xp, mut xm) = (x, x);
                xp[k] += d;
                xm[k] -= d;
                let (a, b) = (orbit_step(&xp), orbit_step(&xm));
                *col = std::array::from_fn(|i| (a[i] - b[i]) / (2.0 * d));
            }
            let mut ev = model.evaluator(&p.values_for(model));
            let mut tangent = Tangent::new(&x, 4);
            assert_eq!(tangent.step(&mut ev, t, h, trig), None);
            assert_eq!(tangent.state(), want, "{variant:?}");
            for (k, col) in fd.iter().enumerate() {
                let err = col
                    .iter()
                    .zip(tangent.tangent(k))
                    .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()));
                assert!(err < 1e-6, "{variant:?} column {k}: {err}");
            }
        }
    }

    /// Oracle: orthonormality of the result and |det| preserved (the product of the R
    /// diagonal), for a 4 x 4 matrix by nalgebra.
    #[test]
    fn gram_schmidt_gives_orthonormal_columns_and_the_volume() {
        let m = nalgebra::Matrix4::<f64>::new(
            2.0, 1.0, 0.0, 0.3, 0.5, 3.0, 1.0, 0.0, 0.0, 0.2, 1.5, 1.0, 1.0, 0.0, 0.1, 0.7,
        );
        let mut t = Tangent::new(&[0.0; 4], 4);
        t.z[4..].copy_from_slice(m.as_slice());
        let mut logs = [0.0; 4];
        t.orthonormalise(&mut logs);
        let q = nalgebra::Matrix4::from_column_slice(&t.z[4..]);
        assert!((q.transpose() * q - nalgebra::Matrix4::identity()).amax() < 1e-14);
        assert!((logs.iter().sum::<f64>() - m.determinant().abs().ln()).abs() < 1e-13);
    }
}

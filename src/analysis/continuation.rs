//! Pseudo-arc-length continuation of harmonic-balance solutions of any forced model in its
//! forcing frequency: tangent predictor, bordered Newton corrector, adaptive step, fold
//! detection.
//!
//! The arc length is the Euclidean length in (coefficients, Omega), unscaled; a fold
//! is where dOmega/ds changes sign, located by cubic Hermite interpolation of Omega(s)
//! between the two bracketing points.

use crate::analysis::harmonic_balance::{Balance, HbOptions, HbSolution};
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{DMatrix, DVector};

/// Step control of the continuation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuationOptions {
    /// First arc-length step.
    pub ds: f64,
    /// Smallest step; below it the continuation fails.
    pub ds_min: f64,
    /// Largest step.
    pub ds_max: f64,
    /// Largest angle (radians) between consecutive tangents; larger turns halve the step.
    pub max_turn: f64,
    /// Most points on one branch.
    pub max_points: usize,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        ContinuationOptions {
            ds: 0.1,
            ds_min: 1e-6,
            ds_max: 0.5,
            max_turn: 0.3,
            max_points: 5000,
        }
    }
}

impl ContinuationOptions {
    /// Checks every field; errors name `continuation.<field>`.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, value: f64, allowed: &str| {
            Err(Error::OutOfRange {
                field: format!("continuation.{field}"),
                value: value.to_string(),
                allowed: allowed.into(),
            })
        };
        if !(self.ds_min > 0.0 && self.ds_min.is_finite()) {
            return bad("ds_min", self.ds_min, "> 0");
        }
        if !(self.ds_max >= self.ds_min && self.ds_max.is_finite()) {
            return bad("ds_max", self.ds_max, ">= ds_min");
        }
        if !(self.ds >= self.ds_min && self.ds <= self.ds_max) {
            return bad("ds", self.ds, "[ds_min, ds_max]");
        }
        if !(self.max_turn > 0.0 && self.max_turn < 1.5) {
            return bad("max_turn", self.max_turn, "(0, 1.5) rad");
        }
        if !(2..=1_000_000).contains(&self.max_points) {
            return bad("max_points", self.max_points as f64, "2..=1000000");
        }
        Ok(())
    }
}

/// A fold (saddle-node) of a branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fold {
    /// The fold lies between points `index` and `index + 1`.
    pub index: usize,
    /// Interpolated fold frequency (model time).
    pub omega: f64,
}

/// A continued branch of periodic solutions in order of arc length.
#[derive(Debug, Clone, PartialEq)]
pub struct Branch {
    /// Solutions from the start of the frequency range to its end.
    pub points: Vec<HbSolution>,
    /// Folds in order of arc length.
    pub folds: Vec<Fold>,
}

/// A point (coefficients, Omega) of the extended space.
type Point = DVector<f64>;

fn join(a: &DVector<f64>, omega: f64) -> Point {
    let mut y = a.clone().resize_vertically(a.len() + 1, 0.0);
    y[a.len()] = omega;
    y
}

fn split(y: &Point) -> (DVector<f64>, f64) {
    let n = y.len() - 1;
    (y.rows(0, n).into_owned(), y[n])
}

/// The bordered matrix [dR/dA dR/dOmega; t^T] at `y`.
fn bordered(bal: &Balance, y: &Point, t: &Point) -> DMatrix<f64> {
    let n = bal.size();
    let (a, om) = split(y);
    let (j, dom) = bal.jacobian(&a, om);
    let mut b = DMatrix::zeros(n + 1, n + 1);
    b.view_mut((0, 0), (n, n)).copy_from(&j);
    b.view_mut((0, n), (n, 1)).copy_from(&dom);
    b.row_mut(n).copy_from(&t.transpose());
    b
}

/// Unit tangent at `y` oriented along `prev` (t . prev > 0).
fn tangent(bal: &Balance, y: &Point, prev: &Point) -> Option<Point> {
    let n = bal.size();
    let mut rhs = DVector::zeros(n + 1);
    rhs[n] = 1.0;
    let t = bordered(bal, y, prev).lu().solve(&rhs)?;
    let norm = t.norm();
    (norm.is_finite() && norm > 0.0).then(|| t / norm)
}

/// Bordered Newton from the predictor `yp` on R(y) = 0, t . (y - yp) = 0. Returns the
/// point and the iterations used, or `None` without convergence.
fn correct(bal: &Balance, yp: &Point, t: &Point) -> Option<(Point, usize)> {
    let n = bal.size();
    let mut y = yp.clone();
    for it in 0..=bal.max_iter() {
        let (a, om) = split(&y);
        let r = bal.residual(&a, om);
        let rn = r.amax();
        if !rn.is_finite() {
            return None;
        }
        if rn <= bal.tolerance() {
            return Some((y, it));
        }
        let mut g = r.resize_vertically(n + 1, 0.0);
        g[n] = t.dot(&(&y - yp));
        y -= bordered(bal, &y, t).lu().solve(&g)?;
    }
    None
}

/// Omega of the fold between `y0` and `y1` with unit tangents `t0`, `t1` whose Omega
/// components have opposite signs: the extremum of the cubic Hermite interpolant.
fn fold_omega(y0: &Point, t0: &Point, y1: &Point, t1: &Point) -> f64 {
    let n = y0.len() - 1;
    let h = (y1 - y0).norm();
    let (w0, w1, d0, d1) = (y0[n], y1[n], h * t0[n], h * t1[n]);
    let p = |s: f64| {
        let (s2, s3) = (s * s, s * s * s);
        (2.0 * s3 - 3.0 * s2 + 1.0) * w0
            + (s3 - 2.0 * s2 + s) * d0
            + (-2.0 * s3 + 3.0 * s2) * w1
            + (s3 - s2) * d1
    };
    let dp = |s: f64| {
        (6.0 * s * s - 6.0 * s) * (w0 - w1)
            + (3.0 * s * s - 4.0 * s + 1.0) * d0
            + (3.0 * s * s - 2.0 * s) * d1
    };
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if (dp(mid) > 0.0) == (dp(lo) > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    p(0.5 * (lo + hi))
}

/// Continues the periodic response of `model` at parameter point `values` from
/// `omega_range.0` to `omega_range.1` (forcing frequencies in model time, increasing)
/// through folds; the frequency replaces the forcing-frequency parameter of `values`. Each point carries amplitudes and Floquet
/// stability ([`HbSolution`]); the first and last points lie exactly on the range ends.
///
/// # Errors
/// [`Error::NoConvergence`] when the step falls below `ds_min`, when `max_points` are used
/// up, and when the branch folds back and leaves through `omega_range.0` (it would never
/// reach the end of the range; the message names the range and the folds passed).
pub fn continue_branch(
    model: &Model,
    values: &[f64],
    omega_range: (f64, f64),
    hb: &HbOptions,
    co: &ContinuationOptions,
) -> Result<Branch> {
    co.validate()?;
    let (lo, hi) = omega_range;
    if !(lo > 0.0 && hi > lo && hi.is_finite()) {
        return Err(Error::invalid(
            "omega_range",
            format!("({lo}, {hi}) must satisfy 0 < start < end"),
        ));
    }
    let bal = Balance::new(model, values, hb)?;
    bal.check_omega(lo)?;
    bal.check_omega(hi)?;
    let n = bal.size();
    let fail = |omega: f64, hint: String| Error::NoConvergence {
        what: format!(
            "arc-length continuation (model {}, H = {})",
            model.name(),
            hb.harmonics
        ),
        omega,
        hint,
    };
    let a0 = bal.newton(bal.start(), lo)?;
    let mut y = join(&a0, lo);
    let mut e_om = DVector::zeros(n + 1);
    e_om[n] = 1.0;
    let mut t = tangent(&bal, &y, &e_om).ok_or_else(|| fail(lo, "singular start".into()))?;
    let mut points = vec![bal.finish(a0, lo)?];
    let mut folds = vec![];
    let mut ds = co.ds;
    let cos_turn = co.max_turn.cos();
    while points.len() < co.max_points {
        let yp = &y + &t * ds;
        let step = correct(&bal, &yp, &t).and_then(|(yn, it)| {
            let tn = tangent(&bal, &yn, &t)?;
            (tn.dot(&t) >= cos_turn || ds <= co.ds_min).then_some((yn, tn, it))
        });
        let Some((yn, tn, it)) = step else {
            ds *= 0.5;
            if ds < co.ds_min {
                let hint = "lower ds_min or raise the number of harmonics".into();
                return Err(fail(y[n], hint));
            }
            continue;
        };
        let (om0, om1) = (y[n], yn[n]);
        if om1 >= hi {
            // Leave the range at its end: solve exactly at hi from the interpolated guess.
            // A fold within this last step lies beyond hi (out of range) and is not kept.
            let w = (hi - om0) / (om1 - om0);
            let guess = split(&(&y * (1.0 - w) + &yn * w)).0;
            points.push(bal.finish(bal.newton(guess, hi)?, hi)?);
            return Ok(Branch { points, folds });
        }
        if (tn[n] > 0.0) != (t[n] > 0.0) {
            folds.push(Fold {
                index: points.len() - 1,
                omega: fold_omega(&y, &t, &yn, &tn),
            });
        }
        if om1 <= lo {
            // The branch folded back and leaves through the start: it never reaches hi, and
            // returning it would silently truncate the curve. (Scanning again from hi
            // downward would give a second, disconnected branch; we report instead.)
            let folds: Vec<String> = folds.iter().map(|f| format!("{:.4}", f.omega)).collect();
            return Err(fail(
                lo,
                format!(
                    "the branch from Omega = {lo} folded back (folds at Omega = [{}]) and left \
                     the range [{lo}, {hi}] through its start after {} points, so it never \
                     reached Omega = {hi}; lower the start of the range below the branch's \
                     lowest Omega",
                    folds.join(", "),
                    points.len()
                ),
            ));
        }
        points.push(bal.finish(split(&yn).0, om1)?);
        ds = match it {
            0..=3 => (ds * 1.5).min(co.ds_max),
            4..=6 => ds,
            _ => (ds * 0.7).max(co.ds_min),
        };
        (y, t) = (yn, tn);
    }
    Err(fail(
        y[n],
        format!(
            "the branch did not reach Omega = {hi} within {} points; raise max_points or \
             ds_max",
            co.max_points
        ),
    ))
}

//! The critical value of any named parameter where a complex pair of the equilibrium's
//! eigenvalues crosses the imaginary axis (a Hopf bifurcation), with its frequency, for any
//! model (the equilibrium as in [`equilibrium`](super::equilibrium), unforced).
//!
//! Method: the largest real part g(p) of the eigenvalues at the equilibrium is evaluated at
//! points stepping outward from the current value on both sides (offsets 1 %, 1.25 %, ...
//! of it, growing by 1.25 per step, up to the parameter's allowed range), the nearest sign
//! change is bisected to rounding, and the eigenvalue on the axis there must be complex
//! (a real one is a fold or pitchfork, not a Hopf; the scan goes on past it). A stable
//! window narrower than the local step can be stepped over.

use super::stability::spectrum_at;
use crate::error::Result;
use crate::model::Model;
use nalgebra::Complex;

/// First scan offset relative to the current value (or absolute when it is 0).
const FIRST_STEP: f64 = 1e-2;
/// Growth of the scan offset per step.
const GROWTH: f64 = 1.25;
/// Eigenvalues with |Re| below this fraction of the largest modulus are on the axis.
const ON_AXIS: f64 = 1e-8;

/// A Hopf point of one parameter.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Hopf {
    /// The parameter's name.
    pub param: String,
    /// Its critical value.
    pub value: f64,
    /// Angular frequency of the imaginary pair there, rad/s (rad per model time unit
    /// without a time scale); `None` where several pairs are on the axis at once (a
    /// degenerate point, e.g. an undamped system).
    pub omega: Option<f64>,
    /// d(Re lambda)/d(param) of the crossing pair, 1/s per unit of the parameter (central
    /// differences); `None` with `omega`.
    pub transversality: Option<f64>,
    /// Whether the equilibrium is stable just above the critical value (else just below).
    pub stable_above: bool,
}

/// The Hopf point of parameter `param` of `model` nearest its value in `values`, or `None`
/// when no complex pair crosses the imaginary axis inside the parameter's allowed range.
///
/// # Errors
/// As [`Model::check`] for `values`.
pub fn hopf(model: &Model, values: &[f64], param: usize) -> Result<Option<Hopf>> {
    model.check(values)?;
    let def = &model.params()[param];
    let (lo, hi, p0) = (def.min, def.max, values[param]);
    let unit = if p0 != 0.0 { p0.abs() } else { 1.0 };
    let at = |p: f64| {
        let mut v = values.to_vec();
        v[param] = p;
        v
    };
    let g = |p: f64| spectrum_at(model, &at(p)).ok().map(|(_, e, _)| e[0].re);
    let g0 = g(p0);
    // Per side: the last point and its g.
    let mut sides = [(p0, g0, -1.0, true), (p0, g0, 1.0, true)];
    if g0 == Some(0.0) {
        if let Some(h) = classify(model, values, param, p0, unit) {
            return Ok(Some(h));
        }
    }
    let mut offset = FIRST_STEP * unit;
    while sides.iter().any(|s| s.3) {
        let mut found: Option<Hopf> = None;
        for side in sides.iter_mut().filter(|s| s.3) {
            let (prev, g_prev, dir, _) = *side;
            let p = (p0 + dir * offset).clamp(lo, hi);
            if p == prev {
                side.3 = false;
                continue;
            }
            let gp = g(p);
            if let (Some(a), Some(b)) = (g_prev, gp) {
                if a.signum() != b.signum() || b == 0.0 {
                    let root = if b == 0.0 {
                        Some(p)
                    } else {
                        bisect(&g, prev, p, a, unit)
                    };
                    if let Some(h) = root.and_then(|r| classify(model, values, param, r, unit)) {
                        let nearer = found
                            .as_ref()
                            .is_none_or(|f| (h.value - p0).abs() < (f.value - p0).abs());
                        if nearer {
                            found = Some(h);
                        }
                    }
                }
            }
            *side = (p, gp, dir, true);
        }
        if found.is_some() {
            return Ok(found);
        }
        offset *= GROWTH;
    }
    Ok(None)
}

/// Bisection of g between `a` (where g = `ga`) and `b` (g of the other sign or 0) to
/// rounding; `None` if g is undefined on the way.
fn bisect(g: &impl Fn(f64) -> Option<f64>, a: f64, b: f64, ga: f64, unit: f64) -> Option<f64> {
    let (mut a, mut b) = (a, b);
    let floor = 1e-15 * unit;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m == a || m == b || (b - a).abs() <= floor {
            break;
        }
        let gm = g(m)?;
        if gm == 0.0 {
            return Some(m);
        }
        if gm.signum() == ga.signum() {
            a = m;
        } else {
            b = m;
        }
    }
    Some(0.5 * (a + b))
}

/// The Hopf point at the root `p` of g, or `None` when the eigenvalue on the axis is real.
fn classify(model: &Model, values: &[f64], param: usize, p: f64, unit: f64) -> Option<Hopf> {
    let at = |q: f64| {
        let mut v = values.to_vec();
        v[param] = q;
        spectrum_at(model, &v).ok()
    };
    let (_, e, ts) = at(p)?;
    let size = e.iter().map(|z| z.norm()).fold(0.0, f64::max);
    let tol = ON_AXIS * size.max(f64::MIN_POSITIVE);
    let top = e[0];
    if top.im.abs() <= tol {
        return None;
    }
    let on_axis = e.iter().filter(|z| z.re.abs() <= tol).count();
    let h = 1e-5 * p.abs().max(FIRST_STEP * unit);
    let def = &model.params()[param];
    let (up, down) = ((p + h).min(def.max), (p - h).max(def.min));
    let stable_above = at(up).is_some_and(|(_, e, _)| e[0].re < 0.0);
    let (omega, transversality) = if on_axis > 2 {
        (None, None)
    } else {
        let target = Complex::new(0.0, top.im.abs());
        let re_near = |q: f64| {
            at(q).map(|(_, e, _)| {
                e.iter()
                    .min_by(|x, y| (**x - target).norm().total_cmp(&(**y - target).norm()))
                    .map_or(f64::NAN, |z| z.re)
            })
        };
        let slope = match (re_near(up), re_near(down)) {
            (Some(u), Some(d)) if up > down => Some((u - d) / (up - down) * ts),
            _ => None,
        };
        (Some(top.im.abs() * ts), slope)
    };
    Some(Hopf {
        param: def.name.name.clone(),
        value: p,
        omega,
        transversality,
        stable_above,
    })
}

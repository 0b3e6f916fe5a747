//! Incremental harmonic balance (Lau-Cheung, MODEL.md §4) for the periodic response of the
//! linearised model (3) to the sinusoidal force f cos(Omega tau).
//!
//! With theta = Omega tau, u and v are truncated Fourier series with H harmonics and the DC
//! term, coefficients ordered `[a0, a1..aH, b1..bH]` (u first, then v) like MODEL.md's
//! Cs = [1, cos th, ..., cos H th, sin th, ..., sin H th]. The Galerkin equations of §4.4 are
//! imposed as balances of Fourier coefficients (the same equations with rows divided by pi,
//! or 2 pi for DC). The linear part is exact in the frequency domain; the cubic spring and
//! its Jacobian are evaluated by alternating frequency/time (AFT) on `time_samples` points,
//! exact for more than 4H samples. Only the sinusoid drives the balance: shock and bump
//! inputs are ignored, as in the sweep kernel `rk4_step_table`.

mod balance;

pub(crate) use balance::Balance;

use crate::analysis::floquet;
use crate::analysis::trig::trig_eval;
use crate::error::{Error, Result};
use crate::model::{Maglev, State};
use nalgebra::{Complex, DVector};

/// Most RK4 steps per period for one monodromy matrix. With the default step 0.01 this
/// admits Omega >= 2 pi / 200 ~ 0.031 (the Jacobian's fastest eigenvalues have |lambda| ~ 5
/// for the paper's parameter sets, so h = 0.01 resolves them with |lambda h| ~ 0.05).
pub const MAX_FLOQUET_STEPS: u32 = 20_000;

/// Settings of the balance and of the stability check of each solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HbOptions {
    /// Harmonics H besides the DC term (MODEL.md §9.10: the paper's H is unknown).
    pub harmonics: usize,
    /// AFT time samples per period; must exceed 4H.
    pub time_samples: usize,
    /// Theta points on which the amplitude (max - min)/2 is read before polishing.
    pub amplitude_grid: usize,
    /// Newton stops when max |residual| <= tol (1 + f).
    pub tol: f64,
    /// Newton iterations allowed per solve.
    pub max_iter: usize,
    /// Smallest number of RK4 steps per period for the monodromy matrix.
    pub floquet_steps: u32,
    /// Largest RK4 step (normalised time) for the monodromy matrix. The step count
    /// max(floquet_steps, T / floquet_max_step) grows as 1/Omega; beyond
    /// [`MAX_FLOQUET_STEPS`] the solution is refused (an error naming the smallest Omega).
    pub floquet_max_step: f64,
    /// A solution is stable when every Floquet multiplier has |mu| < 1 + stability_tol.
    pub stability_tol: f64,
}

impl Default for HbOptions {
    fn default() -> Self {
        HbOptions {
            harmonics: 5,
            time_samples: 64,
            amplitude_grid: 512,
            tol: 1e-10,
            max_iter: 20,
            floquet_steps: 400,
            floquet_max_step: 0.01,
            stability_tol: 1e-6,
        }
    }
}

impl HbOptions {
    /// Checks every field; errors name `hb.<field>`.
    pub fn validate(&self) -> Result<()> {
        let range = |field: &str, value: String, allowed: String| Error::OutOfRange {
            field: format!("hb.{field}"),
            value,
            allowed,
        };
        let h = self.harmonics;
        if !(1..=64).contains(&h) {
            return Err(range("harmonics", h.to_string(), "1..=64".into()));
        }
        if self.time_samples <= 4 * h || self.time_samples > 8192 {
            let allowed = format!("{}..=8192 (more than 4 * harmonics)", 4 * h + 1);
            return Err(range(
                "time_samples",
                self.time_samples.to_string(),
                allowed,
            ));
        }
        if !(16..=65536).contains(&self.amplitude_grid) {
            let v = self.amplitude_grid.to_string();
            return Err(range("amplitude_grid", v, "16..=65536".into()));
        }
        if !(self.tol > 0.0 && self.tol < 1e-2) {
            return Err(range("tol", self.tol.to_string(), "(0, 1e-2)".into()));
        }
        if !(1..=200).contains(&self.max_iter) {
            return Err(range(
                "max_iter",
                self.max_iter.to_string(),
                "1..=200".into(),
            ));
        }
        if self.floquet_steps < floquet::MIN_STEPS {
            let allowed = format!(">= {}", floquet::MIN_STEPS);
            return Err(range(
                "floquet_steps",
                self.floquet_steps.to_string(),
                allowed,
            ));
        }
        if !(self.floquet_max_step > 0.0 && self.floquet_max_step <= 1.0) {
            let v = self.floquet_max_step.to_string();
            return Err(range("floquet_max_step", v, "(0, 1]".into()));
        }
        if !(self.stability_tol >= 0.0 && self.stability_tol < 0.1) {
            let v = self.stability_tol.to_string();
            return Err(range("stability_tol", v, "[0, 0.1)".into()));
        }
        Ok(())
    }
}

/// One periodic solution of the balance.
#[derive(Debug, Clone, PartialEq)]
pub struct HbSolution {
    /// Normalised forcing frequency.
    pub omega: f64,
    /// Fourier coefficients, u then v, each `[a0, a1..aH, b1..bH]`.
    pub coeffs: DVector<f64>,
    /// (max - min)/2 of u(theta) (frame), read on the fine grid and polished by Newton.
    pub amplitude_u: f64,
    /// (max - min)/2 of v(theta) (relative spring displacement).
    pub amplitude_v: f64,
    /// Floquet multipliers from the reconstructed state at theta = 0, largest first.
    pub multipliers: Vec<Complex<f64>>,
    /// Largest multiplier modulus.
    pub multiplier_max: f64,
    /// Whether every multiplier lies inside the unit circle (up to `stability_tol`).
    pub stable: bool,
}

impl HbSolution {
    /// Coefficients of u (`dof` 0) or v (`dof` 1).
    pub fn dof_coeffs(&self, dof: usize) -> &[f64] {
        let nb = self.coeffs.len() / 2;
        &self.coeffs.as_slice()[dof * nb..(dof + 1) * nb]
    }

    /// The state (u, u', v, v') at theta = 0 (tau = 0, forcing phase 0).
    pub fn initial_state(&self) -> State {
        let (u, v) = (self.dof_coeffs(0), self.dof_coeffs(1));
        let (u0, du) = trig_eval(u, 0.0);
        let (v0, dv) = trig_eval(v, 0.0);
        State::new(u0.0, self.omega * du, v0.0, self.omega * dv)
    }
}

/// The periodic solution at normalised frequency `omega` by Newton from `guess` (the
/// coefficients of a nearby solution, e.g. [`HbSolution::coeffs`]; `None` starts from zero,
/// whose first step is the linear response). `m.c.omega` is ignored.
pub fn solve_at(
    m: &Maglev,
    omega: f64,
    guess: Option<&DVector<f64>>,
    opts: &HbOptions,
) -> Result<HbSolution> {
    if !(omega.is_finite() && omega > 0.0) {
        return Err(Error::OutOfRange {
            field: "omega".into(),
            value: omega.to_string(),
            allowed: "> 0".into(),
        });
    }
    let bal = Balance::new(m, opts)?;
    let a = match guess {
        Some(g) if g.len() != bal.size() => {
            return Err(Error::invalid(
                "guess",
                format!(
                    "{} coefficients given, {} needed for {} harmonics",
                    g.len(),
                    bal.size(),
                    opts.harmonics
                ),
            ))
        }
        Some(g) => g.clone(),
        None => DVector::zeros(bal.size()),
    };
    let a = bal.newton(a, omega)?;
    bal.finish(a, omega)
}

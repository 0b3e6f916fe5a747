//! Harmonic balance (Galerkin in the Fourier basis, Newton on the coefficients: the
//! incremental harmonic balance of Lau and Cheung, MODEL.md §4) for the periodic response of
//! any model with a periodic forcing, x' = f(t, x) with the forcing phase theta = w t.
//!
//! Every state is a truncated Fourier series in theta with H harmonics and the DC term,
//! coefficients `[a0, a1..aH, b1..bH]` (state after state, in the model's order) like
//! MODEL.md's Cs = [1, cos th, ..., cos H th, sin th, ..., sin H th]. The balance of the
//! first-order system, w dX/dtheta - f(X(theta), theta) = 0 projected on that basis, is
//! evaluated by alternating frequency/time (AFT): the series are sampled at `time_samples`
//! phases, the model's right-hand side is evaluated there with its forcing (cos, sin) given,
//! and a DFT projects back; the Newton Jacobian is assembled the same way from the model's
//! exact symbolic Jacobian. The projection of a polynomial nonlinearity of degree d is exact
//! for more than (d + 1) H samples (more than 4H for the cubic spring of the maglev model;
//! other nonlinearities are approximated). For a model whose equations are linear in the
//! velocities (maglev, Duffing) this is the same balance as the second-order formulation of
//! MODEL.md §4.4. Time-dependent inputs other than the forcing (the maglev shock and track
//! bump) must be off: the balance assumes a 2 pi / w periodic right-hand side.

mod balance;

pub(crate) use balance::{frequency_parameter, Balance};

use crate::analysis::trig::trig_eval;
use crate::error::{Error, Result};
use crate::model::Model;
use nalgebra::{Complex, DVector};

/// Most RK4 steps per period for one monodromy matrix. With the default step 0.01 this
/// admits w >= 2 pi / 200 ~ 0.031 (for maglev the Jacobian's fastest eigenvalues have
/// |lambda| ~ 5 for the paper's parameter sets, so h = 0.01 resolves them with |lambda h| ~
/// 0.05).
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
    /// Newton stops when max |residual| <= tol (1 + max |f(0, theta)|), f the model's
    /// right-hand side at the origin (the size of the forcing).
    pub tol: f64,
    /// Newton iterations allowed per solve.
    pub max_iter: usize,
    /// Smallest number of RK4 steps per period for the monodromy matrix.
    pub floquet_steps: u32,
    /// Largest RK4 step (model time) for the monodromy matrix. The step count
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
        if self.floquet_steps < crate::analysis::floquet::MIN_STEPS {
            let allowed = format!(">= {}", crate::analysis::floquet::MIN_STEPS);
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
    /// Forcing frequency w (model time).
    pub omega: f64,
    /// Fourier coefficients, state after state, each `[a0, a1..aH, b1..bH]`.
    pub coeffs: DVector<f64>,
    /// (max - min)/2 of every state over a period, read on the fine grid and polished by
    /// Newton.
    pub amplitudes: Vec<f64>,
    /// Floquet multipliers from the reconstructed state at theta = 0, largest first.
    pub multipliers: Vec<Complex<f64>>,
    /// Largest multiplier modulus.
    pub multiplier_max: f64,
    /// Whether every multiplier lies inside the unit circle (up to `stability_tol`).
    pub stable: bool,
}

impl HbSolution {
    /// Number of states.
    fn n_states(&self) -> usize {
        self.amplitudes.len()
    }

    /// Coefficients of state `i`.
    pub fn state_coeffs(&self, i: usize) -> &[f64] {
        let nb = self.coeffs.len() / self.n_states();
        &self.coeffs.as_slice()[i * nb..(i + 1) * nb]
    }

    /// The state at theta = 0 (t = 0, forcing phase 0).
    pub fn initial_state(&self) -> Vec<f64> {
        (0..self.n_states())
            .map(|i| trig_eval(self.state_coeffs(i), 0.0).0 .0)
            .collect()
    }
}

/// The periodic solution of `model` at parameter point `values` with the forcing frequency
/// replaced by `omega`, by Newton from `guess` (the coefficients of a nearby solution, e.g.
/// [`HbSolution::coeffs`]; `None` starts from the model's equilibrium guess as the DC term,
/// whose first step is the response linearised there).
///
/// # Errors
/// [`Error::Invalid`] for a model without periodic forcing (or whose forcing frequency is
/// not a parameter) and for a guess of the wrong length; [`Error::OutOfRange`] for bad
/// options, parameter values or `omega`; [`Error::NoConvergence`] when Newton fails.
pub fn solve_at(
    model: &Model,
    values: &[f64],
    omega: f64,
    guess: Option<&DVector<f64>>,
    opts: &HbOptions,
) -> Result<HbSolution> {
    let bal = Balance::new(model, values, opts)?;
    bal.check_omega(omega)?;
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
        None => bal.start(),
    };
    let a = bal.newton(a, omega)?;
    bal.finish(a, omega)
}

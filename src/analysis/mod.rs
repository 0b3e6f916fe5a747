//! Analyses of the model: stroboscopic orbits and periods, equilibria and their stability
//! (eigenvalues, Routh-Hurwitz, Hopf points) for any model, Lyapunov exponents, Floquet
//! multipliers, harmonic balance with continuation, and brute-force frequency sweeps.

pub mod continuation;
pub mod equilibrium;
pub mod floquet;
pub mod frequency_sweep;
pub mod harmonic_balance;
pub mod hopf;
pub mod lyapunov;
pub mod model_spectrum;
pub mod orbit;
pub mod period;
pub mod spectrum;
pub mod stability;
pub mod tangent;
pub mod trig;

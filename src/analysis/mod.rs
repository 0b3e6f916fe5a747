//! Analyses of the model: stroboscopic orbits and periods, equilibrium stability (Hurwitz,
//! Hopf), Lyapunov exponents, Floquet multipliers, harmonic balance with continuation, and
//! brute-force frequency sweeps.

pub mod continuation;
pub mod floquet;
pub mod frequency_sweep;
pub mod harmonic_balance;
pub mod lyapunov;
pub mod orbit;
pub mod period;
pub mod spectrum;
pub mod stability;
pub mod trig;

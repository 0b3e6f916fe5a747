//! Analyses of the model: stroboscopic orbits, period detection (and, in later modules,
//! stability, Lyapunov exponents, harmonic balance).

pub mod continuation;
pub mod floquet;
pub mod frequency_sweep;
pub mod harmonic_balance;
pub mod lyapunov;
pub mod orbit;
pub mod period;
pub mod spectrum;
pub mod stability;

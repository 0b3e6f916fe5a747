//! The integration-test binary (one binary, so wgpu links once).

mod amplitude_frequency;
mod chaos_map;
mod cli;
mod harmonic_balance;
mod integrate;
mod lyapunov;
mod model;
mod reference;
mod render;
mod scenes;
mod stability;

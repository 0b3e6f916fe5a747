//! The integration-test binary (one binary, so wgpu links once).

mod cli;
mod integrate;
mod lyapunov;
mod model;
mod reference;
mod scenes;
mod stability;

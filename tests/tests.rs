//! The integration-test binary (one binary, so wgpu links once).

mod chaos_map;
mod integrate;
mod lyapunov;
mod model;
mod reference;
mod stability;

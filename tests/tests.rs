//! The integration-test binary (one binary, so wgpu links once).

mod lyapunov;
mod reference;

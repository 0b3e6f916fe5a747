//! The integration-test binary (one binary, so wgpu links once).

mod common;
mod gpu_parity;
mod reference;
mod shaders;
mod sweep;

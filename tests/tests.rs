//! The integration-test binary (one binary, so wgpu links once).

mod reference;
mod render;

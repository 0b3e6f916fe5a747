//! The integration-test binary (one binary, so wgpu links once).

mod harmonic_balance;
mod reference;

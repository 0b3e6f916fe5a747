//! The integration-test binary (one binary, so wgpu links once).

mod amplitude_frequency;
mod bifurcation;
mod chaos_map;
mod cli;
mod common;
mod data_files;
mod expr;
mod formats;
mod fuzz;
mod gpu_lyapunov;
mod gpu_models;
mod gpu_parity;
mod harmonic_balance;
mod histogram;
mod integrate;
mod lyapunov;
mod model;
mod model_def;
mod model_wgsl;
mod reference;
mod reliability;
mod render;
mod scenes;
mod shaders;
mod stability;
mod sweep;

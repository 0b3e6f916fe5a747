//! GPU compute through wgpu: the context (adapter, device, queue), the shared record layouts,
//! shader assembly, the host machinery shared by the kernels, the orbit-sweep kernel and the
//! Lyapunov kernel. Every wgpu call of the crate lives here.

mod context;
mod kernel;
pub mod layout;
pub mod lyapunov;
pub mod orbit;
pub mod probe;
pub mod shader;

pub use context::{list_adapters, AdapterSummary, Context, ADAPTER_ENV};
pub use kernel::{Shape, Tuning, LANES, TUNING_ENV, WORKGROUPS};
pub use lyapunov::{run_model_lyapunov, ModelCells, ModelTangent};
pub use orbit::{
    run_model_orbits, run_orbits, run_orbits_with_points, ModelSweep, MAX_STEPS_PER_DISPATCH,
};

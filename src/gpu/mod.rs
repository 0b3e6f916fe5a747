//! GPU compute through wgpu: the context (adapter, device, queue), the shared record layouts,
//! shader assembly and the orbit-sweep kernel. Every wgpu call of the crate lives here.

mod context;
pub mod layout;
pub mod orbit;
pub mod shader;

pub use context::{list_adapters, AdapterSummary, Context, ADAPTER_ENV};
pub use orbit::{run_orbits, Tuning, MAX_STEPS_PER_DISPATCH};

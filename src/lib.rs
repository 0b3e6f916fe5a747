//! maglev-bif: nonlinear dynamics of a 2-DOF EMS maglev suspension, on the GPU and the CPU.
//!
//! # Data flow
//! ```text
//! scene file (TOML) --scene::load--> Scene (validated once: params, plot spec, image)
//!   --plots::build--> analysis on the CPU (integrate, analysis) or a parameter sweep on
//!                     the GPU (gpu) / CPU (sweep)
//!   --> (Figure, Table) --render--> SVG -> PNG/PDF --output--> <name>.png|svg|pdf, .csv, .scene.toml
//!                                                         (each written atomically)
//! ```
//! - [`model`]: SI parameters with provenance, derived quantities, the normalised
//!   right-hand side (linearised and full magnet) and the inputs.
//! - [`integrate`]: RK4 and Dormand-Prince 5(4) on nalgebra vectors, typed stop outcomes.
//! - [`analysis`]: stroboscopic orbits, periods, stability, Lyapunov, harmonic balance.
//! - [`backend`]: the backend and precision a user chooses.
//! - [`sweep`]: parameter sweeps (axis x initial states), orbit measures and results, the
//!   CPU backend; [`gpu`]: the wgpu context and the WGSL orbit and Lyapunov kernels
//!   (`shaders/`); [`engine`]: the opened backend that runs a sweep or a map's cells;
//!   [`bench`](mod@bench): GPU vs CPU throughput.
//! - [`scene`]: scene files, `--set` overrides, validation, resolved scenes; [`plots`]: one
//!   builder per scene kind; [`cli`]: the commands.
//! - [`render`]: a `Figure` (panels, axes, layers) written as one SVG, rasterised to PNG
//!   (resvg) and converted to PDF (svg2pdf) with the embedded fonts.
//! - [`output`]: NumPy encoding, CSV tables, atomic writes of a run's files;
//!   [`number`]: numbers as people read them.

pub mod analysis;
pub mod backend;
pub mod bench;
pub mod budget;
pub mod cancel;
pub mod cli;
pub mod engine;
pub mod error;
pub mod expr;
pub mod gpu;
pub mod integrate;
pub mod model;
pub mod number;
pub mod output;
pub mod plots;
pub mod render;
pub mod scene;
pub mod shard;
pub mod sweep;

pub use error::{Error, Result};

//! One builder per scene kind. Each kind's `build` reads its spec (the scene's `[plot]`
//! table, [`crate::scene::plot`]) and returns a [`Rendered`]: the figure, the raw-data table
//! and any extra files.

pub mod amplitude_frequency;
pub mod bifurcation;
pub mod chaos_map;
pub mod phase_portrait;
pub mod stability_map;
pub mod time_response;

use crate::engine::{Backend, Precision};
use crate::error::Result;
use crate::output::{Dataset, Table};
use crate::render::Figure;
use crate::scene::{Plot, Scene};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A built figure with its raw data.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// What to draw.
    pub figure: Figure,
    /// Raw data written as `<stem>.csv`.
    pub table: Table,
    /// The data file's content (`<stem>.zarr`); `None`: the table as one dimension
    /// ([`Dataset::from_table`]). The scene is added as attributes when it is written.
    pub data: Option<Dataset>,
    /// Further tables written as CSV: (suffix appended to the stem, e.g. ".points.csv",
    /// table); their notes go into the data file's attributes.
    pub tables: Vec<(String, Table)>,
    /// Extra files beside the PNG: (suffix appended to the stem, e.g. ".npy", bytes).
    pub extra: Vec<(String, Vec<u8>)>,
    /// Lines printed after rendering (divergence counts, detected periods ...).
    pub summary: Vec<String>,
    /// Provenance recorded in the resolved scene and the PNG (adapter, precision ...).
    pub provenance: Vec<(String, String)>,
}

impl Rendered {
    /// A rendered figure with no extra files, summary or provenance yet.
    pub fn new(figure: Figure, table: Table) -> Rendered {
        Rendered {
            figure,
            table,
            data: None,
            tables: vec![],
            extra: vec![],
            summary: vec![],
            provenance: vec![],
        }
    }
}

/// How to run: choices from the command line that are not part of the scene.
#[derive(Debug, Clone, Default)]
pub struct RunContext {
    /// Backend override (`--backend`); `None` uses the scene's.
    pub backend: Option<Backend>,
    /// Precision override (`--precision`); `None` uses the scene's.
    pub precision: Option<Precision>,
    /// Adapter name filter (`--adapter`).
    pub adapter: Option<String>,
    /// Show progress bars.
    pub progress: bool,
    /// Also write per-point data where the kind supports it (`--points`).
    pub points: bool,
    /// Set by Ctrl-C; long runs stop between chunks with `Error::Interrupted`.
    pub cancel: Arc<AtomicBool>,
    /// Keep the completed chunks of long sweeps under this output folder and reuse them when
    /// the same command runs again (see `shard`); `None`: chunks stay in memory.
    pub resume: Option<std::path::PathBuf>,
    /// Instance-steps per chunk of a long sweep (`None`: `shard::DEFAULT_CHUNK_STEPS`).
    pub chunk_steps: Option<f64>,
}

/// Builds the figure and data of a validated scene.
pub fn build(scene: &Scene, ctx: &RunContext) -> Result<Rendered> {
    match &scene.plot {
        Plot::TimeResponse(spec) => time_response::build(scene, spec),
        Plot::PhasePortrait(spec) => phase_portrait::build(scene, spec),
        Plot::StabilityMap(spec) => stability_map::build(scene, spec),
        Plot::AmplitudeFrequency(spec) => amplitude_frequency::build(scene, spec),
        Plot::ChaosMap(spec) => chaos_map::build(scene, spec, ctx),
        Plot::Bifurcation(spec) => bifurcation::build(scene, spec, ctx),
    }
}

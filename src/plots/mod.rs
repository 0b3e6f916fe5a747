//! One builder per scene kind. Each kind's `build` reads its spec (the scene's `[plot]`
//! table, [`crate::scene::plot`]) and returns a [`Rendered`]: the figure, the raw-data table
//! and any extra files.

pub mod amplitude_frequency;
pub mod bifurcation;
pub mod chaos_map;
pub mod phase_portrait;
pub mod stability_map;
pub mod time_response;

pub use crate::engine::RunContext;

use crate::error::Result;
use crate::output::{Dataset, Table};
use crate::render::Figure;
use crate::scene::{Plot, Scene};
use crate::shard::merge::Merged;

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

/// The figure and data of merged shards ([`crate::shard::merge::merge`]), as a single run of
/// `scene` builds them.
///
/// # Errors
/// The kind's errors; [`crate::Error::Invalid`] on field `merge` for data of another kind
/// than the scene's.
pub fn present_merged(scene: &Scene, merged: Merged) -> Result<Rendered> {
    match (&scene.plot, merged) {
        (Plot::Bifurcation(spec), Merged::Orbits(r, ran)) => {
            bifurcation::present(scene, spec, &r, &ran)
        }
        (Plot::ChaosMap(spec), Merged::Cells(run)) => chaos_map::present(scene, spec, run),
        _ => Err(crate::Error::invalid(
            "merge",
            "the shards' data is not of their scene's kind",
        )),
    }
}

//! Sweeps in parts: shards of a distributed run, checkpoints of a long run, tiles of a map.
//!
//! A diagram is cut into ranges of columns, a map into ranges of cells (row by row), each run
//! through the ordinary engine entry points and joined into exactly the result of one run:
//! a column of a part has bit for bit its value in the whole axis (`Axis::part`), every
//! instance is integrated on its own, and a diagram's y range is decided before any part
//! runs, by every process alike ([`pilot_range`]). Uses:
//! - `render --shard I/N` computes part I into `<out>/<stem>.shards/`; `merge` checks that
//!   every part of one resolved scene is there and intact, joins and renders them;
//! - a long run keeps its completed chunks in `<out>/.<stem>.resume/` (keyed by a hash of the
//!   resolved scene, model and engine, and `--points`); the same command after an
//!   interruption, even SIGKILL, reuses them and recomputes only the chunks that were in
//!   flight (a continuation diagram is not checkpointed: each column starts from the state
//!   the previous one ended in, which no chunk keeps);
//! - a map larger than one GPU binding runs a tile of cells at a time.

mod cells;
pub mod merge;
mod orbit;
pub mod part;
mod run;
mod store;

pub use orbit::Columns;
pub use part::Part;
pub use run::{open_engine, pilot_range, run_cells, run_orbits, run_part, sweep_steps, Plan};

/// Instance-steps per chunk of a long run unless `--chunk-steps` says otherwise: about 20 s
/// on the software adapter, a few minutes on two CPU cores, seconds on a large GPU.
pub const DEFAULT_CHUNK_STEPS: f64 = 1e10;

/// What a long continuation diagram says instead of checkpointing.
pub const CONTINUATION_NOT_RESUMED: &str = "note: resume is not available for continuation \
    diagrams because each column starts from the state the previous column ended in, which \
    the checkpoint does not keep; an interrupted run starts again from the first column";

pub use crate::engine::TILE_BYTES;

/// Most columns of a diagram that the automatic y range's pilot integrates.
pub const PILOT_COLUMNS: u32 = 64;

/// Version of the chunk format and of the rules that decide a run's parts; part of the key.
const FORMAT: &str = "maglev-bif chunks 2";

/// The folder of the shards of output stem `stem`.
pub fn shard_dir(out: &std::path::Path, stem: &str) -> std::path::PathBuf {
    out.join(format!("{stem}.shards"))
}

/// The folder of the resume checkpoint of output stem `stem`.
pub fn resume_dir(out: &std::path::Path, stem: &str) -> std::path::PathBuf {
    out.join(format!(".{stem}.resume"))
}

/// The key of a run: FNV-1a (64 bit, hex) of the chunk format, the resolved scene (every
/// parameter, the model, the plot, backend and precision) and the engine's description
/// (adapter and precision).
pub fn key(resolved_scene: &str, engine: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in [FORMAT, "\n", resolved_scene, "\n", engine]
        .iter()
        .flat_map(|s| s.bytes())
    {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

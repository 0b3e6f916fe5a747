//! Tiles of a chaos map: how many cells run at once, so that a map of any size runs in
//! bounded memory. On the GPU a tile's per-instance buffers (state, tangent, period ring,
//! deviations) and its parameter records each fit one storage binding and together the tile
//! budget; on the CPU a tile's parameter sets and results fit the budget. Tiles run one
//! after another through `shard::run_cells`; every cell is integrated on its own, so the
//! tiling changes no result.

use super::cells::{CellResult, Instance, ModelJob};
use super::Engine;
use crate::error::Result;

/// Working memory of one chunk of a sweep: a map's tile ([`tile_cells`]), a diagram's
/// columns on the GPU (their buffers).
pub const TILE_BYTES: u64 = 256 << 20;

/// Most cells of one tile of a map of `total` cells of `job` on `engine` (at least 1).
///
/// # Errors
/// When not even one cell's parameter record fits the GPU's storage binding.
pub fn tile_cells(engine: &Engine, job: &ModelJob, total: u64) -> Result<u64> {
    let model = job.model;
    let ics = (job.x0.len() / model.n_states()).max(1) as u64;
    let tile = match engine {
        Engine::Cpu => {
            // Parameter values, result, and per instance its record and sample box.
            let per_cell = 8 * model.n_params()
                + std::mem::size_of::<CellResult>()
                + ics as usize * (std::mem::size_of::<Instance>() + 16 * model.n_states());
            TILE_BYTES / per_cell as u64
        }
        Engine::Gpu { ctx, precision, .. } => {
            crate::gpu::lyapunov::check_cells_fit(ctx, *precision, model, 1)?;
            let (binding, all) = crate::gpu::lyapunov::cell_bytes(*precision, model, job.spec, ics);
            (ctx.summary.max_storage_binding / binding).min(TILE_BYTES / all)
        }
    };
    Ok(tile.clamp(1, total.max(1)))
}

/// The line saying how a map of `total` cells was tiled (`None` for one tile).
pub fn tiles_line(engine: &Engine, tile: u64, total: u64) -> Option<String> {
    let limit = match engine {
        Engine::Gpu { ctx, .. } => format!(
            "each tile's buffers within the GPU's storage binding of {} bytes and {} MiB",
            ctx.summary.max_storage_binding,
            TILE_BYTES >> 20
        ),
        Engine::Cpu => format!("{} MiB of working memory per tile", TILE_BYTES >> 20),
    };
    (tile < total).then(|| {
        format!(
            "ran in {} tiles of at most {tile} cells ({limit})",
            total.div_ceil(tile)
        )
    })
}

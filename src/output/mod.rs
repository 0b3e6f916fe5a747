//! Output files: NumPy encodings in memory, CSV tables, the self-describing data
//! file (a [`Dataset`] as a Zarr v3 store), and output sets written as transactions (a run's
//! files replace the previous set of their stem whole or not at all).

mod atomic;
mod dataset;
mod npy;
mod table;
mod zarr;

pub use atomic::{
    abandon_pending, sweep_stale, write_set, write_set_streamed, Content, MAX_FILE_NAME,
};
pub use dataset::{scene_attrs, Dataset, Values, Variable};
pub use npy::{npy_bytes_f64, npy_bytes_u32};
pub use table::{identifier, Column, Table};
pub use zarr::zarr_store;

//! Output files: PNG and NumPy encodings in memory, CSV tables, the self-describing data
//! file (a [`Dataset`] as a Zarr v3 store), and the atomic writing of all files of a run
//! (temp files in the same directory, renamed only when all are written).

mod atomic;
mod dataset;
mod image;
mod npy;
mod table;
mod zarr;

pub use atomic::write_atomic;
pub use dataset::{scene_attrs, Dataset, Values, Variable};
pub use image::png_bytes;
pub use npy::{npy_bytes_f64, npy_bytes_u32};
pub use table::{identifier, Column, Table};
pub use zarr::zarr_store;

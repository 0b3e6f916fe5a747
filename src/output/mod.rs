//! Output files: PNG and NumPy encodings in memory, CSV tables, and output sets written as
//! transactions (a run's files replace the previous set of their stem whole or not at all).

mod atomic;
mod image;
mod npy;
mod table;

pub use atomic::{abandon_pending, sweep_stale, write_set, MAX_FILE_NAME};
pub use image::{png_bytes, png_rgba};
pub use npy::{npy_bytes_f64, npy_bytes_u32};
pub use table::{Column, Table};

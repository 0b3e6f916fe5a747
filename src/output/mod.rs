//! Output files: PNG and NumPy encodings in memory, CSV tables, and the atomic writing of
//! all files of a run (temp files in the same directory, renamed only when all are written).

mod atomic;
mod image;
mod npy;
mod table;

pub use atomic::write_atomic;
pub use image::{png_bytes, png_rgba};
pub use npy::{npy_bytes_f64, npy_bytes_u32};
pub use table::{Column, Table};

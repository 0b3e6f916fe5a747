//! Raw-data tables and atomic writes. PLACEHOLDER until the render branch lands.

mod table;
pub use table::{Column, Table};

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// PNG bytes of a canvas with text chunks.
pub fn png_bytes(c: &crate::render::Canvas, text: &[(&str, &str)]) -> Vec<u8> {
    let mut out = vec![];
    {
        let mut enc = png::Encoder::new(&mut out, c.width, c.height);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        for (k, v) in text {
            enc.add_itxt_chunk(k.to_string(), v.to_string())
                .expect("text");
        }
        let mut w = enc.write_header().expect("header");
        w.write_image_data(&c.pixels).expect("data");
    }
    out
}

/// Writes files into `dir` (placeholder: not atomic).
pub fn write_atomic(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.into(),
        source,
    })?;
    files
        .iter()
        .map(|(n, b)| {
            let p = dir.join(n);
            std::fs::write(&p, b).map_err(|source| Error::Io {
                path: p.clone(),
                source,
            })?;
            Ok(p)
        })
        .collect()
}

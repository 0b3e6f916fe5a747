//! Chunk files: one completed part of a run, written atomically (temp file, fsync, rename),
//! read back with its integrity checked.
//!
//! A file is the line `maglev-bif chunk 1`, a one-line JSON [`Header`] and the payload (little
//! endian binary, see `shard::orbit` and `shard::cells`) whose length and CRC-32 the header
//! holds.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &str = "maglev-bif chunk 1";

/// What a chunk is a part of and where it lies in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Hash of the resolved scene, the model and the engine (see `shard::key`).
    pub key: String,
    /// This chunk's index, 0..parts.
    pub part: u32,
    /// Chunks of the whole run.
    pub parts: u32,
    /// First item (column of a diagram, cell of a map) of this chunk.
    pub first: u64,
    /// Items of this chunk.
    pub count: u64,
    /// Items of the whole run.
    pub total: u64,
    /// `Engine::describe` of the engine that ran it.
    pub engine: String,
    /// Precision of the run ("f32" or "f64").
    pub precision: String,
    /// The diagram's y range (every chunk has the same), or `None` for a map.
    pub y_range: Option<(f64, f64)>,
    /// The resolved scene, from which `merge` renders.
    pub scene: String,
    /// Bytes of the payload.
    pub payload_bytes: u64,
    /// CRC-32 of the payload.
    pub crc32: u32,
}

/// Writes `header` (completed with the payload's length and CRC) and `payload` to `path`
/// atomically: a reader sees the whole file or none.
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn write(path: &Path, mut header: Header, payload: &[u8]) -> Result<()> {
    header.payload_bytes = payload.len() as u64;
    header.crc32 = crc32fast::hash(payload);
    let json = serde_json::to_string(&header).expect("header serialises");
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("chunk");
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut f = std::fs::File::create(&tmp).map_err(io)?;
    let written = (|| {
        f.write_all(format!("{MAGIC}\n{json}\n").as_bytes())?;
        f.write_all(payload)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written.map_err(io)
}

/// Reads the chunk at `path`: its header and payload, or why it cannot be used (not a chunk,
/// truncated, or a payload whose CRC does not match).
pub fn read(path: &Path) -> std::result::Result<(Header, Vec<u8>), String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let mut lines = bytes.splitn(3, |&b| b == b'\n');
    if lines.next() != Some(MAGIC.as_bytes()) {
        return Err("not a maglev-bif chunk".into());
    }
    let json = lines.next().ok_or("no header")?;
    let header: Header =
        serde_json::from_slice(json).map_err(|e| format!("unreadable header: {e}"))?;
    let payload = lines.next().unwrap_or_default().to_vec();
    if payload.len() as u64 != header.payload_bytes {
        return Err(format!(
            "truncated: {} of {} payload bytes",
            payload.len(),
            header.payload_bytes
        ));
    }
    if crc32fast::hash(&payload) != header.crc32 {
        return Err("payload does not match its checksum".into());
    }
    Ok((header, payload))
}

/// File name of chunk `part` of `parts`: `part-0003-of-0008.chunk`.
pub fn file_name(part: u32, parts: u32) -> String {
    format!("part-{part:04}-of-{parts:04}.chunk")
}

/// The chunk files in `dir`, sorted by name.
pub fn list(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "chunk"))
        .collect();
    files.sort();
    files
}

/// Little-endian encoding of the payloads.
#[derive(Debug, Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    /// Appends a u32.
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// Appends a u64.
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// Appends an f64 (its bits, so NaN payloads survive).
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
}

/// Reads what [`Writer`] wrote; a short payload is an error.
#[derive(Debug)]
pub struct Reader<'a>(pub &'a [u8]);

impl Reader<'_> {
    fn take(&mut self, n: usize) -> std::result::Result<&[u8], String> {
        if self.0.len() < n {
            return Err("payload shorter than its header says".into());
        }
        let (head, rest) = self.0.split_at(n);
        self.0 = rest;
        Ok(head)
    }
    /// Reads a u32.
    pub fn u32(&mut self) -> std::result::Result<u32, String> {
        Ok(u32::from_le_bytes(
            self.take(4)?.try_into().expect("4 bytes"),
        ))
    }
    /// Reads a u64.
    pub fn u64(&mut self) -> std::result::Result<u64, String> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// Reads an f64.
    pub fn f64(&mut self) -> std::result::Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// Whether everything was read.
    pub fn done(&self) -> bool {
        self.0.is_empty()
    }
}

//! A [`Dataset`] as a Zarr v3 store: a root group whose attributes are the dataset's, one
//! array per variable with `dimension_names` and its attributes, uncompressed chunks of at
//! most 2^20 values split along the outermost dimension, and consolidated metadata in the
//! root `zarr.json` so that `xarray.open_dataset(path)` reads the whole layout from one file.
//! The metadata come from the `zarrs` crate (in memory); the chunks (the `bytes` codec:
//! the values little-endian, the last chunk padded with the fill value) are streamed from
//! the variables when the files are written, so a large map is never copied.

use super::atomic::Content;
use super::dataset::{Dataset, Values};
use super::table::Table;
use crate::error::{Error, Result};
use std::io::Write;
use std::sync::Arc;
use zarrs::array::{data_type, ArrayBuilder, ArrayMetadataOptions};
use zarrs::group::GroupBuilder;
use zarrs::metadata_ext::group::consolidated_metadata::{
    ConsolidatedMetadata, ConsolidatedMetadataKind,
};
use zarrs::node::Node;
use zarrs::storage::store::MemoryStore;
use zarrs::storage::{ListableStorageTraits, ReadableStorageTraits};

/// Most values in one chunk.
const CHUNK_VALUES: usize = 1 << 20;

/// The values of a variable, borrowed from the dataset or from the table.
#[derive(Clone, Copy)]
enum Slice<'a> {
    F64(&'a [f64]),
    U32(&'a [u32]),
}

impl Slice<'_> {
    fn len(&self) -> usize {
        match self {
            Slice::F64(d) => d.len(),
            Slice::U32(d) => d.len(),
        }
    }

    /// Chunk `k` of `per_chunk` values as the `bytes` codec stores it: little-endian, the
    /// last chunk padded with the fill value (NaN, 0).
    fn write_chunk(&self, w: &mut dyn Write, k: usize, per_chunk: usize) -> std::io::Result<()> {
        let (start, end) = (k * per_chunk, ((k + 1) * per_chunk).min(self.len()));
        let start = start.min(end);
        let pad = per_chunk - (end - start);
        match self {
            Slice::F64(d) => {
                let padding = std::iter::repeat_n(&f64::NAN, pad);
                for v in d[start..end].iter().chain(padding) {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
            Slice::U32(d) => {
                for v in d[start..end].iter().chain(std::iter::repeat_n(&0, pad)) {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
        }
        Ok(())
    }
}

/// The store's files as (path relative to the store's folder, content), sorted by path:
/// `zarr.json`, `<variable>/zarr.json`, `<variable>/c/<i>/<j>...`; a [`Values::Column`]
/// variable reads column k of `table`.
///
/// # Errors
/// [`Error::Invalid`] naming the variable whose shape does not match its values or that
/// zarrs refuses (a builder's bug, reported rather than panicking).
pub fn zarr_store<'a>(ds: &'a Dataset, table: &'a Table) -> Result<Vec<(String, Content<'a>)>> {
    let store = Arc::new(MemoryStore::new());
    let fail = |what: &str, e: &dyn std::fmt::Display| {
        Error::invalid("data file", format!("cannot encode {what} as Zarr: {e}"))
    };
    let mut root = GroupBuilder::new()
        .attributes(ds.attrs.clone())
        .build(store.clone(), "/")
        .map_err(|e| fail("the root group", &e))?;
    root.store_metadata()
        .map_err(|e| fail("the root group", &e))?;
    let mut chunks: Vec<(String, Content<'a>)> = Vec::new();
    for v in &ds.variables {
        let data = match &v.values {
            Values::F64(d) => Slice::F64(d),
            Values::U32(d) => Slice::U32(d),
            Values::Column(k) => match table.columns.get(*k) {
                Some(c) => Slice::F64(&c.values),
                None => return Err(fail(&v.name, &format!("no table column {k}"))),
            },
        };
        let n: usize = v.shape.iter().product();
        if n != data.len() || v.shape.len() != v.dims.len() {
            return Err(fail(
                &v.name,
                &format!(
                    "{} values for shape {:?} over {:?}",
                    data.len(),
                    v.shape,
                    v.dims
                ),
            ));
        }
        let inner: usize = v.shape.iter().skip(1).product::<usize>().max(1);
        let outer = v.shape.first().copied().unwrap_or(1);
        let rows = (CHUNK_VALUES / inner).clamp(1, outer.max(1));
        let shape: Vec<u64> = v.shape.iter().map(|&s| s as u64).collect();
        let mut chunk = shape.iter().map(|&s| s.max(1)).collect::<Vec<u64>>();
        if let Some(c) = chunk.first_mut() {
            *c = rows as u64;
        }
        let mut builder = match data {
            Slice::F64(_) => ArrayBuilder::new(shape, chunk, data_type::float64(), f64::NAN),
            Slice::U32(_) => ArrayBuilder::new(shape, chunk, data_type::uint32(), 0u32),
        };
        builder
            .dimension_names(Some(v.dims.clone()))
            .attributes(v.attrs.clone());
        let array = builder
            .build(store.clone(), &format!("/{}", v.name))
            .map_err(|e| fail(&v.name, &e))?;
        let plain = ArrayMetadataOptions::default().with_include_zarrs_metadata(false);
        array
            .store_metadata_opt(&plain)
            .map_err(|e| fail(&v.name, &e))?;
        let per_chunk = rows * inner;
        for k in 0..outer.div_ceil(rows) {
            // The default chunk key encoding: c/<outer index>/0/... (one index per dimension).
            let mut key = format!("{}/c", v.name);
            for d in 0..v.shape.len() {
                key.push_str(&format!("/{}", if d == 0 { k } else { 0 }));
            }
            let write = move |w: &mut dyn Write| data.write_chunk(w, k, per_chunk);
            chunks.push((key, Content::Stream(Box::new(write))));
        }
    }
    let node = Node::open(&store, "/").map_err(|e| fail("the hierarchy", &e))?;
    let consolidated = ConsolidatedMetadata {
        metadata: node.consolidate_metadata().unwrap_or_default(),
        kind: ConsolidatedMetadataKind::Inline,
    };
    root.set_consolidated_metadata(Some(consolidated));
    root.store_metadata()
        .map_err(|e| fail("the root group", &e))?;
    let mut files = Vec::new();
    for key in store.list().map_err(|e| fail("the store", &e))? {
        let bytes = store
            .get(&key)
            .map_err(|e| fail("the store", &e))?
            .ok_or_else(|| fail("the store", &format!("{key} vanished")))?;
        let bytes = match key.as_str() {
            "zarr.json" => sorted_consolidated(&bytes).map_err(|e| fail("the root group", &e))?,
            _ => bytes.to_vec(),
        };
        files.push((key.as_str().to_string(), Content::Bytes(bytes.into())));
    }
    files.extend(chunks);
    files.sort_by(|a, b| a.0.cmp(&b.0));
    Ok(files)
}

/// The root `zarr.json` with its consolidated metadata ordered by node name (zarrs keeps them
/// in a hash map, whose order changes from run to run), so that equal data give equal bytes.
fn sorted_consolidated(bytes: &[u8]) -> std::result::Result<Vec<u8>, serde_json::Error> {
    let mut root: serde_json::Value = serde_json::from_slice(bytes)?;
    if let Some(m) = root
        .pointer_mut("/consolidated_metadata/metadata")
        .and_then(|m| m.as_object_mut())
    {
        m.sort_keys();
    }
    serde_json::to_vec_pretty(&root)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::dataset::Variable;

    /// The files of `zarr_store(ds, table)` with their bytes.
    fn written(ds: &Dataset, table: &Table) -> Result<Vec<(String, Vec<u8>)>> {
        let files = zarr_store(ds, table)?;
        Ok(files
            .iter()
            .map(|(n, c)| {
                let mut b = Vec::new();
                c.write_to(&mut b).unwrap();
                (n.clone(), b)
            })
            .collect())
    }

    /// Oracle: the Zarr v3 specification (root and array `zarr.json` fields, chunk keys
    /// `c/<i>/<j>`, little-endian raw bytes of the `bytes` codec), checked by hand.
    #[test]
    fn store_holds_spec_metadata_and_little_endian_chunks() {
        let mut ds = Dataset::default();
        ds.attrs.insert("title".into(), "t".into());
        ds.variables.push(Variable::new(
            "x",
            &["x"],
            &[3],
            Values::F64(vec![1.0, 2.0, 3.0]),
            "A/m",
            "kp",
        ));
        ds.variables.push(Variable::new(
            "count",
            &["y", "x"],
            &[2, 3],
            Values::U32(vec![1, 2, 3, 4, 5, 6]),
            "-",
            "samples per bin",
        ));
        let files = written(&ds, &Table::default()).unwrap();
        let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "count/c/0/0",
                "count/zarr.json",
                "x/c/0",
                "x/zarr.json",
                "zarr.json"
            ]
        );
        let get = |n: &str| &files.iter().find(|(k, _)| k == n).unwrap().1;
        let root: serde_json::Value = serde_json::from_slice(get("zarr.json")).unwrap();
        assert_eq!(root["zarr_format"], 3);
        assert_eq!(root["node_type"], "group");
        assert_eq!(root["attributes"]["title"], "t");
        let cm = &root["consolidated_metadata"]["metadata"];
        assert_eq!(
            cm["count"]["dimension_names"],
            serde_json::json!(["y", "x"])
        );
        let count: serde_json::Value = serde_json::from_slice(get("count/zarr.json")).unwrap();
        assert_eq!(count["data_type"], "uint32");
        assert_eq!(count["shape"], serde_json::json!([2, 3]));
        assert_eq!(count["attributes"]["units"], "1");
        assert_eq!(get("count/c/0/0")[..8], [1, 0, 0, 0, 2, 0, 0, 0]);
        assert_eq!(get("x/c/0")[..8], 1.0f64.to_le_bytes());
    }

    /// Oracle: the table's values, little-endian, written out by hand.
    #[test]
    fn a_column_variable_is_written_from_the_table() {
        let t = Table::default().with("lle", "1/s", vec![0.5, -1.0]);
        let mut ds = Dataset::default();
        let v = Variable::new("lle", &["x"], &[2], Values::Column(0), "1/s", "lle");
        ds.variables.push(v);
        let files = written(&ds, &t).unwrap();
        let c = &files.iter().find(|(n, _)| n == "lle/c/0").unwrap().1;
        assert_eq!(c[..8], 0.5f64.to_le_bytes());
        assert_eq!(c[8..], (-1.0f64).to_le_bytes());
        ds.variables[0].values = Values::Column(1);
        assert!(zarr_store(&ds, &t).is_err());
    }

    /// Oracle: the chunk arithmetic by hand: 2^20 values per chunk, so a 3 x 2^19 array
    /// takes two chunks of 2 rows, the second padded.
    #[test]
    fn large_arrays_are_chunked_along_the_outer_dimension() {
        let n = 1 << 19;
        let mut ds = Dataset::default();
        ds.variables.push(Variable::new(
            "h",
            &["y", "x"],
            &[3, n],
            Values::U32(vec![7; 3 * n]),
            "-",
            "h",
        ));
        let files = written(&ds, &Table::default()).unwrap();
        let chunk = |k: &str| files.iter().find(|(n, _)| n == k).map(|(_, b)| b.len());
        assert_eq!(chunk("h/c/0/0"), Some(2 * n * 4));
        assert_eq!(chunk("h/c/1/0"), Some(2 * n * 4));
        assert_eq!(chunk("h/c/2/0"), None);
        let bad = Variable::new("b", &["x"], &[4], Values::F64(vec![1.0]), "-", "b");
        let bad = Dataset {
            variables: vec![bad],
            ..Dataset::default()
        };
        let e = zarr_store(&bad, &Table::default()).err().unwrap();
        assert!(e.to_string().contains("cannot encode b"), "{e}");
    }
}

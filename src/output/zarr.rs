//! A [`Dataset`] as a Zarr v3 store (the `zarrs` crate, in memory): a root group whose
//! attributes are the dataset's, one array per variable with `dimension_names` and its
//! attributes, uncompressed chunks of at most 2^20 values split along the outermost
//! dimension, and consolidated metadata in the root `zarr.json` so that
//! `xarray.open_dataset(path)` reads the whole layout from one file.

use super::dataset::{Dataset, Values};
use crate::error::{Error, Result};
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

/// The store's files as (path relative to the store's folder, bytes), sorted by path:
/// `zarr.json`, `<variable>/zarr.json`, `<variable>/c/<i>/<j>...`.
///
/// # Errors
/// [`Error::Invalid`] naming the variable whose shape does not match its values or that
/// zarrs refuses (a builder's bug, reported rather than panicking).
pub fn zarr_store(ds: &Dataset) -> Result<Vec<(String, Vec<u8>)>> {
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
    for v in &ds.variables {
        let n: usize = v.shape.iter().product();
        if n != v.values.len() || v.shape.len() != v.dims.len() {
            return Err(fail(
                &v.name,
                &format!(
                    "{} values for shape {:?} over {:?}",
                    v.values.len(),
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
        let mut builder = match &v.values {
            Values::F64(_) => ArrayBuilder::new(shape, chunk, data_type::float64(), f64::NAN),
            Values::U32(_) => ArrayBuilder::new(shape, chunk, data_type::uint32(), 0u32),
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
        let chunks = outer.div_ceil(rows);
        let mut index = vec![0u64; v.shape.len()];
        for k in 0..chunks {
            if let Some(i) = index.first_mut() {
                *i = k as u64;
            }
            let stored = match &v.values {
                Values::F64(d) => array.store_chunk(&index, padded(d, k, per_chunk, f64::NAN)),
                Values::U32(d) => array.store_chunk(&index, padded(d, k, per_chunk, 0)),
            };
            stored.map_err(|e| fail(&v.name, &e))?;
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
        files.push((key.as_str().to_string(), bytes));
    }
    files.sort();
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

/// Chunk `k` of `per_chunk` values of `data`, the last one padded with `fill`.
fn padded<T: Copy>(data: &[T], k: usize, per_chunk: usize, fill: T) -> Vec<T> {
    let start = (k * per_chunk).min(data.len());
    let end = ((k + 1) * per_chunk).min(data.len());
    let mut out = data[start..end].to_vec();
    out.resize(per_chunk, fill);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::dataset::Variable;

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
        let files = zarr_store(&ds).unwrap();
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
        let files = zarr_store(&ds).unwrap();
        let chunk = |k: &str| files.iter().find(|(n, _)| n == k).map(|(_, b)| b.len());
        assert_eq!(chunk("h/c/0/0"), Some(2 * n * 4));
        assert_eq!(chunk("h/c/1/0"), Some(2 * n * 4));
        assert_eq!(chunk("h/c/2/0"), None);
        let bad = Variable::new("b", &["x"], &[4], Values::F64(vec![1.0]), "-", "b");
        let e = zarr_store(&Dataset {
            variables: vec![bad],
            ..Dataset::default()
        })
        .unwrap_err();
        assert!(e.to_string().contains("cannot encode b"), "{e}");
    }
}

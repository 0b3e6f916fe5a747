//! `merge`: the shards of one resolved scene, checked complete and intact, joined into the
//! data of a single run (`plots::present_merged` draws it).

use super::store::{self, Header};
use super::{cells, orbit, Part};
use crate::engine::{CellRun, Ran};
use crate::error::{Error, Result};
use crate::scene::Plot;
use crate::scene::Scene;
use crate::sweep::OrbitResult;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The shard folders under `dir`: `dir` itself when it holds chunk files, else its
/// `*.shards` folders.
pub fn shard_dirs(dir: &Path) -> Vec<PathBuf> {
    if !store::list(dir).is_empty() {
        return vec![dir.to_path_buf()];
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_dir() && p.extension().is_some_and(|e| e == "shards"))
        .collect();
    dirs.sort();
    dirs
}

/// Name of `p` for messages.
fn name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The joined data of every shard of a run: what the sweep of a single run returns.
#[derive(Debug)]
pub enum Merged {
    /// The columns of a bifurcation diagram and what ran them.
    Orbits(Box<OrbitResult>, Ran),
    /// The cells of a chaos map.
    Cells(CellRun),
}

/// Reads every chunk of the shard folder `dir`, checks that they are all the parts of one
/// run (none missing, corrupt or of another scene) and joins them.
///
/// # Errors
/// [`Error::Invalid`] on field `merge` naming every missing, corrupt or foreign part (exit
/// 2); the scene's errors.
pub fn merge(dir: &Path) -> Result<(Scene, Merged)> {
    let files = store::list(dir);
    let mut problems = Vec::new();
    let mut good: Vec<(PathBuf, Header, Vec<u8>)> = Vec::new();
    for f in files {
        match store::read(&f) {
            Ok((h, payload)) => good.push((f, h, payload)),
            Err(why) => problems.push(format!("{} is corrupt ({why})", name(&f))),
        }
    }
    // The run is the key most chunks have; chunks of any other key are foreign.
    let mut counts: BTreeMap<&str, usize> = BTreeMap::new();
    for (_, h, _) in &good {
        *counts.entry(h.key.as_str()).or_default() += 1;
    }
    let Some((key, _)) = counts
        .iter()
        .max_by_key(|(_, n)| **n)
        .map(|(k, n)| (k.to_string(), *n))
    else {
        problems.push(format!("no intact shard in {}", dir.display()));
        return Err(merge_error(dir, &problems));
    };
    let (mine, foreign): (Vec<_>, Vec<_>) = good.into_iter().partition(|(_, h, _)| h.key == key);
    for (f, h, _) in &foreign {
        problems.push(format!(
            "{} belongs to another scene or engine (key {}, not {key})",
            name(f),
            h.key
        ));
    }
    let first = &mine[0].1;
    let (parts, total) = (first.parts, first.total);
    let mut by_part: BTreeMap<u32, (PathBuf, Header, Vec<u8>)> = BTreeMap::new();
    for (f, h, payload) in mine {
        let expected = Part::new(h.part, parts).map(|p| p.range(total));
        let range = h.first..h.first + h.count;
        if h.parts != parts || h.total != total || expected != Some(range) {
            problems.push(format!(
                "{} does not fit the {parts} parts of {total} items of the others",
                name(&f)
            ));
        } else if let Some((other, ..)) = by_part.get(&h.part) {
            problems.push(format!(
                "{} repeats part {} of {}",
                name(&f),
                h.part,
                name(other)
            ));
        } else {
            by_part.insert(h.part, (f, h, payload));
        }
    }
    let missing: Vec<String> = (0..parts)
        .filter(|i| !by_part.contains_key(i))
        .map(|i| store::file_name(i, parts))
        .collect();
    if !missing.is_empty() {
        problems.push(format!(
            "{} of {parts} parts missing: {}",
            missing.len(),
            missing.join(", ")
        ));
    }
    if !problems.is_empty() {
        return Err(merge_error(dir, &problems));
    }
    let head = by_part[&0].1.clone();
    let scene = Scene::from_text(
        &format!("{} (merged scene)", dir.display()),
        &head.scene,
        &[],
    )?;
    let ran = Ran {
        engine: head.engine.clone(),
        precision: head.precision.clone(),
    };
    let corrupt =
        |f: &Path, why: String| merge_error(dir, &[format!("{} is corrupt ({why})", name(f))]);
    let merged = match &scene.plot {
        Plot::Bifurcation(_) => {
            let y = head.y_range.unwrap_or((-1.0, 1.0));
            let mut results = Vec::new();
            for (f, _, payload) in by_part.values() {
                let (r, _) = orbit::decode(payload, y).map_err(|w| corrupt(f, w))?;
                results.push(r);
            }
            Merged::Orbits(Box::new(orbit::join(results)), ran)
        }
        Plot::ChaosMap(_) => {
            let mut results = Vec::new();
            for (f, _, payload) in by_part.values() {
                results.extend(cells::decode(payload).map_err(|w| corrupt(f, w))?);
            }
            Merged::Cells(CellRun {
                results,
                backend_used: ran.engine.clone(),
                precision_used: if ran.precision == "f32" { "f32" } else { "f64" },
            })
        }
        _ => return Err(merge_error(dir, &["the shards' scene has no sweep".into()])),
    };
    Ok((scene, merged))
}

fn merge_error(dir: &Path, problems: &[String]) -> Error {
    Error::invalid(
        "merge",
        format!(
            "{} cannot be merged: {}",
            dir.display(),
            problems.join("; ")
        ),
    )
}

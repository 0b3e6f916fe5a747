//! Writing a run's files all or nothing: each goes to a temp file (or, for a directory store
//! such as Zarr, a temp folder) in the target directory, is synced, and only when all are
//! written are they renamed into place.

use std::collections::{BTreeMap, HashSet};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{Error, Result};

/// Distinguishes temp files of concurrent calls within one process.
static CALLS: AtomicU64 = AtomicU64::new(0);

/// One entry of the target directory: a file, or a folder with its files by relative path.
enum Entry<'a> {
    File(&'a [u8]),
    Folder(Vec<(&'a str, &'a [u8])>),
}

/// Writes `files` (path, bytes) into `dir` (created if needed) and returns the paths of its
/// entries (each file, and each folder once).
///
/// A path is a plain file name, or `folder/relative/path` for the files of a directory
/// store: those of one folder are written into a temp folder that replaces the folder as a
/// whole. Every file is first written to `.<name>.tmp-<pid>-<n>` in `dir` (a folder's files
/// inside such a temp folder) and synced; then all entries are renamed to their names
/// (replacing existing files; an existing folder is moved aside first and removed once all
/// are in place) and the directory is synced. If any step fails, the temp entries and the
/// entries already renamed by this call are removed and moved-aside folders are restored, so
/// a failed call leaves none of its files behind (an existing file it had replaced is gone).
///
/// # Errors
/// [`Error::Invalid`] for a path with an empty, `.` or `..` component or a backslash, or
/// a path that appears twice or is both a file and a folder; [`Error::Io`] with the path
/// involved for any file-system failure.
pub fn write_atomic(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    let entries = entries(files)?;
    fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let pid = std::process::id();
    let mut temps: Vec<PathBuf> = Vec::with_capacity(entries.len());
    let mut finals: Vec<PathBuf> = Vec::with_capacity(entries.len());
    let mut aside: Vec<(PathBuf, PathBuf)> = Vec::new();
    let undo = |temps: &[PathBuf], done: &[PathBuf], aside: &[(PathBuf, PathBuf)]| {
        for p in temps.iter().chain(done) {
            let _ = fs::remove_file(p).or_else(|_| fs::remove_dir_all(p));
        }
        for (old, target) in aside {
            let _ = fs::rename(old, target);
        }
    };
    for (name, entry) in &entries {
        let tmp = dir.join(format!(".{name}.tmp-{pid}-{call}"));
        temps.push(tmp.clone());
        let written = match entry {
            Entry::File(bytes) => write_synced(&tmp, bytes).map_err(|e| (tmp.clone(), e)),
            Entry::Folder(files) => write_folder(&tmp, files),
        };
        if let Err((path, source)) = written {
            undo(&temps, &[], &[]);
            return Err(Error::Io { path, source });
        }
    }
    for (i, (name, entry)) in entries.iter().enumerate() {
        let target = dir.join(name);
        let mut step = Ok(());
        if matches!(entry, Entry::Folder(_)) && target.is_dir() {
            let old = dir.join(format!(".{name}.old-{pid}-{call}"));
            step = fs::rename(&target, &old);
            if step.is_ok() {
                aside.push((old, target.clone()));
            }
        }
        if let Err(source) = step.and_then(|()| fs::rename(&temps[i], &target)) {
            undo(&temps[i..], &finals, &aside);
            return Err(Error::Io {
                path: target,
                source,
            });
        }
        finals.push(target);
    }
    if let Err(source) = sync_dir(dir) {
        undo(&[], &finals, &aside);
        return Err(Error::Io {
            path: dir.to_path_buf(),
            source,
        });
    }
    for (old, _) in &aside {
        let _ = fs::remove_dir_all(old);
    }
    Ok(finals)
}

/// `files` grouped into the target directory's entries, in order of first appearance.
fn entries(files: &[(String, Vec<u8>)]) -> Result<Vec<(&str, Entry<'_>)>> {
    let bad = |name: &str, why: &str| Error::invalid("output file name", format!("'{name}' {why}"));
    let mut seen = HashSet::new();
    let mut order: Vec<&str> = Vec::new();
    let mut map: BTreeMap<&str, Entry> = BTreeMap::new();
    for (name, bytes) in files {
        let parts: Vec<&str> = name.split('/').collect();
        let plain =
            |p: &&str| !p.is_empty() && *p != "." && *p != ".." && !p.contains(['\\', '\0']);
        if !parts.iter().all(plain) {
            return Err(bad(
                name,
                "must be a file name or folder/relative/path without empty, '.' or '..' parts",
            ));
        }
        if !seen.insert(name.as_str()) {
            return Err(bad(name, "appears twice"));
        }
        let top = parts[0];
        match (map.get_mut(top), parts.len()) {
            (None, 1) => {
                map.insert(top, Entry::File(bytes));
                order.push(top);
            }
            (None, _) => {
                map.insert(top, Entry::Folder(vec![(&name[top.len() + 1..], bytes)]));
                order.push(top);
            }
            (Some(Entry::Folder(v)), n) if n > 1 => v.push((&name[top.len() + 1..], bytes)),
            _ => return Err(bad(top, "is both a file and a folder of the output")),
        }
    }
    Ok(order
        .into_iter()
        .map(|top| (top, map.remove(top).expect("grouped")))
        .collect())
}

/// Writes a folder's files under `root` and syncs them; the error names the failing path.
fn write_folder(
    root: &Path,
    files: &[(&str, &[u8])],
) -> std::result::Result<(), (PathBuf, std::io::Error)> {
    for (rel, bytes) in files {
        let path = root.join(rel);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(|e| (parent.to_path_buf(), e))?;
        }
        write_synced(&path, bytes).map_err(|e| (path.clone(), e))?;
    }
    let mut dirs: Vec<PathBuf> = files
        .iter()
        .filter_map(|(rel, _)| root.join(rel).parent().map(Path::to_path_buf))
        .collect();
    dirs.sort();
    dirs.dedup();
    for d in dirs {
        sync_dir(&d).map_err(|e| (d.clone(), e))?;
    }
    Ok(())
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = File::create(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Makes the renames durable (directories can be opened and synced on Unix only).
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    if cfg!(unix) {
        File::open(dir)?.sync_all()
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh empty directory under the system temp dir, unique per test.
    fn scratch(tag: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("maglev-bif-atomic-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Oracle: the directory listing and the bytes read back.
    #[test]
    fn success_writes_all_files_and_leaves_no_temps() {
        let d = scratch("ok").join("nested");
        let files = vec![
            ("a.png".to_string(), vec![1, 2, 3]),
            ("a.csv".to_string(), b"x\n".to_vec()),
        ];
        let paths = write_atomic(&d, &files).unwrap();
        assert_eq!(paths, vec![d.join("a.png"), d.join("a.csv")]);
        assert_eq!(names(&d), ["a.csv", "a.png"]);
        assert_eq!(fs::read(d.join("a.png")).unwrap(), vec![1, 2, 3]);
        // Overwriting works too.
        write_atomic(&d, &[("a.csv".to_string(), b"y\n".to_vec())]).unwrap();
        assert_eq!(fs::read(d.join("a.csv")).unwrap(), b"y\n");
        fs::remove_dir_all(d.parent().unwrap()).unwrap();
    }

    /// Oracle: the directory listing; the second file's name is an existing directory, so
    /// its rename fails after the first file was already renamed into place.
    #[test]
    fn failure_of_a_later_file_leaves_none_of_them() {
        let d = scratch("fail");
        fs::create_dir_all(d.join("b.csv")).unwrap();
        let files = vec![
            ("a.png".to_string(), vec![1]),
            ("b.csv".to_string(), vec![2]),
            ("c.toml".to_string(), vec![3]),
        ];
        let err = write_atomic(&d, &files).unwrap_err();
        match err {
            Error::Io { path, .. } => assert_eq!(path, d.join("b.csv")),
            other => panic!("expected Io, got {other}"),
        }
        assert_eq!(names(&d), ["b.csv"]);
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn bad_names_are_rejected_before_writing() {
        let d = scratch("names");
        for bad in ["", "..", "x//y", "x/../y", "a\\b"] {
            let e = write_atomic(&d, &[(bad.to_string(), vec![])]).unwrap_err();
            assert!(e.to_string().starts_with("output file name"), "{e}");
        }
        let dup = vec![("a".to_string(), vec![]), ("a".to_string(), vec![])];
        assert!(write_atomic(&d, &dup).is_err());
        let both = vec![("a".to_string(), vec![]), ("a/b".to_string(), vec![])];
        assert!(write_atomic(&d, &both).is_err());
        assert!(!d.exists());
    }

    /// Oracle: the directory listing and the bytes read back; the second write replaces
    /// the folder as a whole (its stale file is gone) and leaves no temp or old folders.
    #[test]
    fn folders_are_written_and_replaced_whole() {
        let d = scratch("folder");
        let files = vec![
            ("s.zarr/zarr.json".to_string(), b"{}".to_vec()),
            ("s.zarr/a/c/0".to_string(), vec![1, 2]),
            ("s.csv".to_string(), b"x\n".to_vec()),
        ];
        let paths = write_atomic(&d, &files).unwrap();
        assert_eq!(paths, vec![d.join("s.zarr"), d.join("s.csv")]);
        assert_eq!(fs::read(d.join("s.zarr/a/c/0")).unwrap(), vec![1, 2]);
        write_atomic(&d, &[("s.zarr/zarr.json".to_string(), b"[]".to_vec())]).unwrap();
        assert_eq!(names(&d), ["s.csv", "s.zarr"]);
        assert_eq!(names(&d.join("s.zarr")), ["zarr.json"]);
        assert_eq!(fs::read(d.join("s.zarr/zarr.json")).unwrap(), b"[]");
        // A failing later entry restores the folder it had moved aside.
        fs::create_dir_all(d.join("z.csv")).unwrap();
        let failing = vec![
            ("s.zarr/zarr.json".to_string(), b"new".to_vec()),
            ("z.csv".to_string(), vec![]),
        ];
        assert!(write_atomic(&d, &failing).is_err());
        assert_eq!(fs::read(d.join("s.zarr/zarr.json")).unwrap(), b"[]");
        assert_eq!(names(&d), ["s.csv", "s.zarr", "z.csv"]);
        fs::remove_dir_all(&d).unwrap();
    }
}

//! Writing a run's files all or nothing: each goes to a temp file in the target directory,
//! is synced, and only when all are written are they renamed into place.

use std::collections::HashSet;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{Error, Result};

/// Distinguishes temp files of concurrent calls within one process.
static CALLS: AtomicU64 = AtomicU64::new(0);

/// Writes `files` (file name, bytes) into `dir` (created if needed) and returns their paths.
///
/// Every file is first written to `.<name>.tmp-<pid>-<n>` in `dir` and synced; then all are
/// renamed to their names (replacing existing files) and the directory is synced. If any
/// step fails, the temp files and the files already renamed by this call are removed, so a
/// failed call leaves none of its files behind (an existing file it had replaced is gone).
///
/// # Errors
/// [`Error::Invalid`] for a name that is empty, `.`/`..`, contains a path separator, or
/// appears twice; [`Error::Io`] with the path involved for any file-system failure.
pub fn write_atomic(dir: &Path, files: &[(String, Vec<u8>)]) -> Result<Vec<PathBuf>> {
    let mut seen = HashSet::new();
    for (name, _) in files {
        let bad =
            name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\', '\0']);
        if bad || !seen.insert(name) {
            return Err(Error::invalid(
                "output file name",
                format!("'{name}' must be a plain, unique file name (no path separators)"),
            ));
        }
    }
    fs::create_dir_all(dir).map_err(|source| Error::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let pid = std::process::id();
    let mut temps: Vec<PathBuf> = Vec::with_capacity(files.len());
    let mut finals: Vec<PathBuf> = Vec::with_capacity(files.len());
    let undo = |temps: &[PathBuf], done: &[PathBuf]| {
        for p in temps.iter().chain(done) {
            let _ = fs::remove_file(p);
        }
    };
    for (name, bytes) in files {
        let tmp = dir.join(format!(".{name}.tmp-{pid}-{call}"));
        temps.push(tmp.clone());
        if let Err(source) = write_synced(&tmp, bytes) {
            undo(&temps, &[]);
            return Err(Error::Io { path: tmp, source });
        }
    }
    for (i, (name, _)) in files.iter().enumerate() {
        let target = dir.join(name);
        if let Err(source) = fs::rename(&temps[i], &target) {
            undo(&temps[i..], &finals);
            return Err(Error::Io {
                path: target,
                source,
            });
        }
        finals.push(target);
    }
    if let Err(source) = sync_dir(dir) {
        undo(&[], &finals);
        return Err(Error::Io {
            path: dir.to_path_buf(),
            source,
        });
    }
    Ok(finals)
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
        for bad in ["", "..", "x/y"] {
            let e = write_atomic(&d, &[(bad.to_string(), vec![])]).unwrap_err();
            assert!(e.to_string().starts_with("output file name"), "{e}");
        }
        let dup = vec![("a".to_string(), vec![]), ("a".to_string(), vec![])];
        assert!(write_atomic(&d, &dup).is_err());
        assert!(!d.exists());
    }
}

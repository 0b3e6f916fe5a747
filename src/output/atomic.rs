//! Output sets as transactions: the files of one run (any list of file name and bytes)
//! replace the previous set of the same stem whole, or not at all.
//!
//! A set `<stem>` is its files plus a hidden manifest `.<stem>.set` naming them. Writing a
//! set: every file goes to a temp file `.<name>.tmp-<pid>-<n>` in the target folder and is
//! synced; then, under one lock, each existing file of the old set (the names of the new set
//! and those of the old manifest) is moved aside to `.<name>.bak-<pid>-<n>`, the temp files
//! are renamed into place and the folder is synced; only then are the moved-aside files
//! removed. Any failure or an interruption before the commit restores the old set exactly.
//! Leftovers of a process that died (SIGKILL) are swept by [`sweep_stale`].

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use crate::cancel::checkpoint;
use crate::{Error, Result};

/// Distinguishes temp files of concurrent calls within one process.
static CALLS: AtomicU64 = AtomicU64::new(0);

/// Files of this process that are not (yet) part of a committed set, by transaction: temp
/// files to remove and moved-aside originals to restore. The commit holds the lock, so an
/// abandon waits for a commit in progress to finish.
static PENDING: Mutex<BTreeMap<u64, Vec<Pending>>> = Mutex::new(BTreeMap::new());

/// A file on disk that a transaction in progress owns.
#[derive(Debug, Clone)]
enum Pending {
    /// A written temp file.
    Temp(PathBuf),
    /// An original moved aside to `backup`, to go back to `target` on failure.
    Moved { backup: PathBuf, target: PathBuf },
}

/// Longest file name most file systems accept, in bytes.
const NAME_MAX: usize = 255;

/// Room the temp and backup names need beyond the file name: `.` + `.tmp-` + pid (at most 10
/// digits) + `-` + counter (at most 20 digits).
pub const NAME_DECORATION: usize = 1 + 5 + 10 + 1 + 20;

/// Longest file name of a set member, so that its temp and backup names still fit.
pub const MAX_FILE_NAME: usize = NAME_MAX - NAME_DECORATION;

/// The manifest of set `stem`.
fn manifest_name(stem: &str) -> String {
    format!(".{stem}.set")
}

/// Writes the output set `stem` into `dir` (created if needed) and returns the paths of its
/// files. `files` are (file name, bytes), or (`folder/relative/path`, bytes) for the files of
/// a directory store (e.g. Zarr): a folder is one member of the set, written into a temp
/// folder and renamed into place whole like a file. The set replaces the previous set of
/// `stem` whole: members the old manifest names and the new set does not produce are
/// removed. `cancel` is checked before each member is written and before the commit.
///
/// # Errors
/// [`Error::Invalid`] for a name that is empty, `.`/`..`, hidden, contains a path separator
/// (beyond a folder's), is longer than [`MAX_FILE_NAME`] bytes or appears twice, and for a
/// file whose target is a folder; [`Error::Interrupted`] when `cancel` is set; [`Error::Io`] with the path involved
/// for any file-system failure. On every error the folder holds the old set unchanged.
pub fn write_set(
    dir: &Path,
    stem: &str,
    files: &[(String, Vec<u8>)],
    cancel: &AtomicBool,
) -> Result<Vec<PathBuf>> {
    let contents: Vec<(String, Content)> = files
        .iter()
        .map(|(n, b)| (n.clone(), Content::Bytes(b.as_slice().into())))
        .collect();
    write_set_streamed(dir, stem, &contents, cancel)
}

/// Writes a member's bytes into the writer it is given.
pub type Writes<'a> = Box<dyn Fn(&mut dyn Write) -> std::io::Result<()> + 'a>;

/// What a member file of a set holds: bytes, or a function that writes them (streamed
/// into the temp file, so that a large table or data array is never held twice in memory).
pub enum Content<'a> {
    /// The bytes.
    Bytes(std::borrow::Cow<'a, [u8]>),
    /// Writes the bytes into the writer it is given.
    Stream(Writes<'a>),
}

impl Content<'_> {
    /// Writes the content into `w`.
    pub fn write_to(&self, w: &mut dyn Write) -> std::io::Result<()> {
        match self {
            Content::Bytes(b) => w.write_all(b),
            Content::Stream(f) => f(w),
        }
    }
}

/// [`write_set`] of members whose content may be streamed ([`Content`]); the same rules
/// and guarantees.
///
/// # Errors
/// As [`write_set`].
pub fn write_set_streamed(
    dir: &Path,
    stem: &str,
    files: &[(String, Content)],
    cancel: &AtomicBool,
) -> Result<Vec<PathBuf>> {
    let mut all = members(files)?;
    let seen: BTreeSet<&str> = all.iter().map(|(n, _)| *n).collect();
    check_name(stem)?;
    fs::create_dir_all(dir).map_err(|source| io(dir, source))?;
    let manifest = manifest_name(stem);
    let mut listing: String = all.iter().map(|(n, _)| format!("{n}\n")).collect();
    listing.insert_str(0, "# maglev-bif output set: the files written together\n");
    let listing = Content::Bytes(listing.as_bytes().into());
    all.push((&manifest, Member::File(&listing)));
    for (name, member) in &all {
        let target = dir.join(name);
        if matches!(member, Member::File(_)) && target.is_dir() {
            return Err(Error::invalid(
                "output file name",
                format!(
                    "{} is a folder; move it away or choose another output stem or --out",
                    target.display()
                ),
            ));
        }
    }
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    let pid = std::process::id();
    let mut temps = Vec::with_capacity(all.len());
    for (name, member) in &all {
        let result = checkpoint(cancel, "write").and_then(|()| {
            let tmp = dir.join(format!(".{name}.tmp-{pid}-{call}"));
            // Under the lock, so that a quit on a second signal removes it once written.
            lock()
                .entry(call)
                .or_default()
                .push(Pending::Temp(tmp.clone()));
            match member {
                Member::File(content) => write_synced(&tmp, content).map_err(|e| io(&tmp, e))?,
                Member::Folder(files) => write_folder(&tmp, files)?,
            }
            Ok(tmp)
        });
        match result {
            Ok(tmp) => temps.push(tmp),
            Err(e) => {
                undo(&mut lock().remove(&call).unwrap_or_default());
                return Err(e);
            }
        }
    }
    // Stale members: named by the old manifest, not produced now.
    let stale: Vec<String> = fs::read_to_string(dir.join(&manifest))
        .unwrap_or_default()
        .lines()
        .filter(|l| !l.starts_with('#') && check_name(l).is_ok() && !seen.contains(l))
        .map(str::to_string)
        .collect();
    if let Err(e) = checkpoint(cancel, "commit") {
        undo(&mut lock().remove(&call).unwrap_or_default());
        return Err(e);
    }
    let mut registry = lock();
    let mut pending = registry.remove(&call).unwrap_or_default();
    // Checked again under the lock: a signal handled meanwhile wins over the commit.
    let result = match cancel.load(Ordering::SeqCst) {
        true => Err(Error::Interrupted),
        false => commit(dir, &all, &temps, &stale, pid, call, &mut pending),
    };
    if result.is_err() {
        undo(&mut pending);
        return result.map(|()| vec![]);
    }
    // Committed: the moved-aside originals are no longer needed.
    for p in pending.drain(..) {
        if let Pending::Moved { backup, .. } = p {
            let _ = remove_any(&backup);
        }
    }
    Ok(all[..all.len() - 1]
        .iter()
        .map(|(n, _)| dir.join(n))
        .collect())
}

/// One member of a set: a file, or a folder with its files by relative path.
enum Member<'a> {
    File(&'a Content<'a>),
    Folder(Vec<(&'a str, &'a Content<'a>)>),
}

/// `files` grouped into the set's members (a folder's files under its name), in order of
/// first appearance; every name checked and unique.
fn members<'a>(files: &'a [(String, Content<'a>)]) -> Result<Vec<(&'a str, Member<'a>)>> {
    let bad = |name: &str, why: &str| Error::invalid("output file name", format!("'{name}' {why}"));
    let mut seen = BTreeSet::new();
    let mut out: Vec<(&str, Member)> = Vec::new();
    for (path, bytes) in files {
        if !seen.insert(path.as_str()) {
            return Err(bad(path, "appears twice in one output set"));
        }
        let (top, rel) = match path.split_once('/') {
            Some((top, rel)) => (top, Some(rel)),
            None => (path.as_str(), None),
        };
        check_name(top)?;
        if let Some(rel) = rel {
            let part_ok =
                |p: &str| !p.is_empty() && p != "." && p != ".." && !p.contains(['\\', '\0']);
            if !rel.split('/').all(part_ok) {
                return Err(bad(
                    path,
                    "must be folder/relative/path without empty, '.' or '..' parts",
                ));
            }
        }
        match (out.iter_mut().find(|(n, _)| *n == top), rel) {
            (None, None) => out.push((top, Member::File(bytes))),
            (None, Some(rel)) => out.push((top, Member::Folder(vec![(rel, bytes)]))),
            (Some((_, Member::Folder(v))), Some(rel)) => v.push((rel, bytes)),
            _ => return Err(bad(top, "is both a file and a folder of one output set")),
        }
    }
    Ok(out)
}

/// Writes a folder's files under `root` (created) and syncs them and their folders.
fn write_folder(root: &Path, files: &[(&str, &Content)]) -> Result<()> {
    let mut dirs = BTreeSet::from([root.to_path_buf()]);
    for (rel, bytes) in files {
        let path = root.join(rel);
        let parent = path.parent().unwrap_or(root).to_path_buf();
        fs::create_dir_all(&parent).map_err(|e| io(&parent, e))?;
        write_synced(&path, bytes).map_err(|e| io(&path, e))?;
        dirs.insert(parent);
    }
    for d in dirs {
        sync_dir(&d).map_err(|e| io(&d, e))?;
    }
    Ok(())
}

/// Removes a file or a folder with everything in it.
fn remove_any(path: &Path) -> std::io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.is_dir() => fs::remove_dir_all(path),
        _ => fs::remove_file(path),
    }
}

/// Moves the old files aside, renames the temps into place and syncs the folder; records
/// each step in `pending` so that [`undo`] can reverse it.
fn commit(
    dir: &Path,
    all: &[(&str, Member)],
    temps: &[PathBuf],
    stale: &[String],
    pid: u32,
    call: u64,
    pending: &mut Vec<Pending>,
) -> Result<()> {
    let olds = all
        .iter()
        .map(|(n, _)| *n)
        .chain(stale.iter().map(String::as_str));
    for name in olds {
        let target = dir.join(name);
        if fs::symlink_metadata(&target).is_err() {
            continue;
        }
        let backup = dir.join(format!(".{name}.bak-{pid}-{call}"));
        fs::rename(&target, &backup).map_err(|source| io(&target, source))?;
        pending.push(Pending::Moved { backup, target });
    }
    for ((name, _), tmp) in all.iter().zip(temps) {
        let target = dir.join(name);
        fs::rename(tmp, &target).map_err(|source| io(&target, source))?;
        // The temp is now the target: on undo, remove the target instead.
        for p in pending.iter_mut() {
            if matches!(p, Pending::Temp(t) if t == tmp) {
                *p = Pending::Temp(target.clone());
            }
        }
    }
    sync_dir(dir).map_err(|source| io(dir, source))
}

/// Reverses a transaction: removes its temp (or already renamed) files, then moves the
/// originals back.
fn undo(pending: &mut Vec<Pending>) {
    for p in pending.iter() {
        if let Pending::Temp(t) = p {
            let _ = remove_any(t);
        }
    }
    for p in pending.drain(..) {
        if let Pending::Moved { backup, target } = p {
            let _ = fs::rename(backup, target);
        }
    }
}

/// Removes this process's temp files and restores anything a transaction in progress moved
/// aside; waits for a commit in progress. For a quit on a second signal.
pub fn abandon_pending() {
    for (_, mut pending) in std::mem::take(&mut *lock()) {
        undo(&mut pending);
    }
}

fn lock() -> std::sync::MutexGuard<'static, BTreeMap<u64, Vec<Pending>>> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Removes temp files `.<name>.tmp-<pid>-<n>` in `dir` whose process is gone, and moves
/// such a process's `.<name>.bak-<pid>-<n>` back to `<name>` where that is missing (else
/// removes it). Returns how many files it touched. Only on Linux, where `/proc` tells which
/// processes live; elsewhere it touches nothing.
pub fn sweep_stale(dir: &Path) -> usize {
    let proc = Path::new("/proc/self");
    let (Ok(entries), true) = (fs::read_dir(dir), proc.exists()) else {
        return 0;
    };
    let mut touched = 0;
    for entry in entries.flatten() {
        let file = entry.file_name();
        let Some((kind, name, pid)) = file.to_str().and_then(parse_own) else {
            continue;
        };
        if Path::new("/proc").join(pid.to_string()).exists() {
            continue;
        }
        let path = entry.path();
        let target = dir.join(name);
        let done = if kind == "bak" && fs::symlink_metadata(&target).is_err() {
            fs::rename(&path, &target)
        } else {
            remove_any(&path)
        };
        touched += usize::from(done.is_ok());
    }
    touched
}

/// Splits `.<name>.<kind>-<pid>-<n>` (kind `tmp` or `bak`) into its parts.
fn parse_own(file: &str) -> Option<(&str, &str, u32)> {
    let rest = file.strip_prefix('.')?;
    let (head, n) = rest.rsplit_once('-')?;
    let (head, pid) = head.rsplit_once('-')?;
    let (name, kind) = head.rsplit_once('.')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !(kind == "tmp" || kind == "bak") || !digits(n) || !digits(pid) || name.is_empty() {
        return None;
    }
    Some((kind, name, pid.parse().ok()?))
}

/// A member name: plain, not hidden, short enough for its temp names.
fn check_name(name: &str) -> Result<()> {
    let plain = !name.is_empty()
        && !name.starts_with('.')
        && !name.contains(['/', '\\', '\0'])
        && name.len() <= MAX_FILE_NAME;
    if plain {
        return Ok(());
    }
    Err(Error::invalid(
        "output file name",
        format!(
            "'{name}' must be a plain file name of 1..={MAX_FILE_NAME} bytes, not hidden, \
             without path separators"
        ),
    ))
}

fn io(path: &Path, source: std::io::Error) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn write_synced(path: &Path, content: &Content) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::with_capacity(1 << 20, File::create(path)?);
    content.write_to(&mut w)?;
    w.into_inner().map_err(|e| e.into_error())?.sync_all()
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

    fn set(files: &[(&str, &[u8])]) -> Vec<(String, Vec<u8>)> {
        files
            .iter()
            .map(|(n, b)| (n.to_string(), b.to_vec()))
            .collect()
    }

    static GO: AtomicBool = AtomicBool::new(false);

    /// Oracle: the directory listing and the bytes read back.
    #[test]
    fn success_writes_all_files_and_the_manifest_and_leaves_no_temps() {
        let d = scratch("ok").join("nested");
        let files = set(&[("a.png", &[1, 2, 3]), ("a.csv", b"x\n")]);
        let paths = write_set(&d, "a", &files, &GO).unwrap();
        assert_eq!(paths, vec![d.join("a.png"), d.join("a.csv")]);
        assert_eq!(names(&d), [".a.set", "a.csv", "a.png"]);
        assert_eq!(fs::read(d.join("a.png")).unwrap(), vec![1, 2, 3]);
        // A new set of the same stem replaces the old one whole: a.png is not produced now.
        write_set(&d, "a", &set(&[("a.csv", b"y\n")]), &GO).unwrap();
        assert_eq!(names(&d), [".a.set", "a.csv"]);
        assert_eq!(fs::read(d.join("a.csv")).unwrap(), b"y\n");
        fs::remove_dir_all(d.parent().unwrap()).unwrap();
    }

    /// Oracle: the bytes of the old set, read back after a second write whose `.npy`
    /// target is now a folder (issue 9 case 1).
    #[test]
    fn a_failed_set_leaves_the_old_set_byte_for_byte() {
        let d = scratch("fail");
        let old = set(&[("a.png", &[1]), ("a.csv", &[2]), ("a.npy", &[3])]);
        write_set(&d, "a", &old, &GO).unwrap();
        fs::remove_file(d.join("a.npy")).unwrap();
        fs::create_dir(d.join("a.npy")).unwrap();
        let new = set(&[("a.png", &[9]), ("a.csv", &[9]), ("a.npy", &[9])]);
        let e = write_set(&d, "a", &new, &GO).unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
        assert_eq!(fs::read(d.join("a.png")).unwrap(), [1]);
        assert_eq!(fs::read(d.join("a.csv")).unwrap(), [2]);
        assert_eq!(names(&d), [".a.set", "a.csv", "a.npy", "a.png"]);
        fs::remove_dir_all(&d).unwrap();
    }

    /// Oracle: the originals' bytes after a commit that fails half-way (its second temp
    /// does not exist, so the second rename fails after the first replaced `a.png`).
    #[test]
    fn undo_after_a_partial_commit_restores_the_originals() {
        let d = scratch("undo");
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("a.png"), [1]).unwrap();
        fs::write(d.join("a.csv"), [2]).unwrap();
        let tmp_png = d.join(".a.png.tmp-1-1");
        fs::write(&tmp_png, [9]).unwrap();
        let nine = Content::Bytes([9u8].as_slice().into());
        let all = vec![
            ("a.png", Member::File(&nine)),
            ("a.csv", Member::File(&nine)),
        ];
        let temps = vec![tmp_png.clone(), d.join(".a.csv.tmp-missing")];
        let mut pending = vec![Pending::Temp(tmp_png)];
        assert!(commit(&d, &all, &temps, &[], 1, 1, &mut pending).is_err());
        undo(&mut pending);
        assert_eq!(fs::read(d.join("a.png")).unwrap(), [1]);
        assert_eq!(fs::read(d.join("a.csv")).unwrap(), [2]);
        assert_eq!(names(&d), ["a.csv", "a.png"]);
        fs::remove_dir_all(&d).unwrap();
    }

    /// Oracle: the bytes the stream writes, read back.
    #[test]
    fn a_streamed_member_is_written_like_bytes() {
        let d = scratch("stream");
        let stream = Content::Stream(Box::new(|w| w.write_all(b"a,b\n1,2\n")));
        let files = vec![("a.csv".to_string(), stream)];
        write_set_streamed(&d, "a", &files, &GO).unwrap();
        assert_eq!(fs::read(d.join("a.csv")).unwrap(), b"a,b\n1,2\n");
        fs::remove_dir_all(&d).unwrap();
    }

    /// Oracle: the directory listing; an interrupted set writes nothing.
    #[test]
    fn an_interrupted_set_writes_nothing() {
        let d = scratch("cancel");
        let stop = AtomicBool::new(true);
        let e = write_set(&d, "a", &set(&[("a.png", &[1])]), &stop).unwrap_err();
        assert!(matches!(e, Error::Interrupted), "{e}");
        assert!(names(&d).is_empty());
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn bad_names_are_rejected_before_writing() {
        let d = scratch("names");
        let long = "x".repeat(MAX_FILE_NAME + 1);
        for bad in ["", "..", "x//y", "x/../y", "/x", ".hidden", long.as_str()] {
            let e = write_set(&d, "a", &set(&[(bad, &[])]), &GO).unwrap_err();
            assert!(e.to_string().starts_with("output file name"), "{e}");
        }
        let dup = set(&[("a", &[]), ("a", &[])]);
        assert!(write_set(&d, "a", &dup, &GO).is_err());
        let both = set(&[("a", &[]), ("a/b", &[])]);
        assert!(write_set(&d, "a", &both, &GO).is_err());
        assert!(!d.exists());
    }

    /// Oracle: the directory listings and the bytes read back: a folder is one member,
    /// replaced whole (its stale file is gone), restored whole when a later member fails,
    /// and removed when a new set no longer produces it.
    #[test]
    fn folders_are_members_replaced_whole() {
        let d = scratch("folder");
        let first = set(&[
            ("a.zarr/zarr.json", b"{}"),
            ("a.zarr/c/0/1", &[1, 2]),
            ("a.csv", b"x"),
        ]);
        let paths = write_set(&d, "a", &first, &GO).unwrap();
        assert_eq!(paths, vec![d.join("a.zarr"), d.join("a.csv")]);
        assert_eq!(fs::read(d.join("a.zarr/c/0/1")).unwrap(), [1, 2]);
        assert_eq!(
            fs::read_to_string(d.join(".a.set")).unwrap().lines().nth(1),
            Some("a.zarr")
        );
        write_set(
            &d,
            "a",
            &set(&[("a.zarr/zarr.json", b"[]"), ("a.csv", b"y")]),
            &GO,
        )
        .unwrap();
        assert_eq!(names(&d), [".a.set", "a.csv", "a.zarr"]);
        assert_eq!(names(&d.join("a.zarr")), ["zarr.json"]);
        fs::create_dir(d.join("a.npy")).unwrap();
        let failing = set(&[("a.zarr/zarr.json", b"new"), ("a.npy", &[3])]);
        assert!(write_set(&d, "a", &failing, &GO).is_err());
        assert_eq!(fs::read(d.join("a.zarr/zarr.json")).unwrap(), b"[]");
        fs::remove_dir(d.join("a.npy")).unwrap();
        write_set(&d, "a", &set(&[("a.csv", b"z")]), &GO).unwrap();
        assert_eq!(names(&d), [".a.set", "a.csv"]);
        fs::remove_dir_all(&d).unwrap();
    }

    /// Oracle: names written by hand; pid 0 is never a user process on Linux.
    #[test]
    fn stale_temps_of_dead_processes_are_swept_and_backups_restored() {
        assert_eq!(parse_own(".a.png.tmp-12-3"), Some(("tmp", "a.png", 12)));
        assert_eq!(parse_own(".a.png.bak-12-3"), Some(("bak", "a.png", 12)));
        assert_eq!(parse_own("a.png"), None);
        assert_eq!(parse_own(".a.png.tmp-x-3"), None);
        let d = scratch("stale");
        fs::create_dir_all(&d).unwrap();
        let live = format!(".b.png.tmp-{}-0", std::process::id());
        for f in [
            ".a.png.tmp-0-0",
            ".c.csv.bak-0-0",
            live.as_str(),
            "keep.txt",
        ] {
            fs::write(d.join(f), [1]).unwrap();
        }
        if Path::new("/proc/self").exists() {
            assert_eq!(sweep_stale(&d), 2);
            assert_eq!(names(&d), [live.as_str(), "c.csv", "keep.txt"]);
        }
        fs::remove_dir_all(&d).unwrap();
    }
}

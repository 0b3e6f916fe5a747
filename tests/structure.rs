//! The module structure: no two module folders of `src/` import each other, directly or
//! through others (REVIEW.md "Change" 3), and neither do the modules inside one folder.
//! Read from the source text: every `crate::` and `super::` path of every file under `src/`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Who imports whom: (importer, imported) -> the files that make the edge.
type Edges = BTreeMap<(String, String), BTreeSet<String>>;

/// The Rust files under `dir`, recursively, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        if p.is_dir() {
            out.extend(rust_files(&p));
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
    out.sort();
    out
}

/// The module path of a file under `src/` (`engine/cells.rs` -> ["engine", "cells"],
/// `scene/plot/mod.rs` -> ["scene", "plot"], `lib.rs` -> []).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    parts
}

/// `text` without comments (line and block) and string literals, so that only code counts.
fn code_only(text: &str) -> String {
    let (b, mut out, mut i) = (text.as_bytes(), String::new(), 0);
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let end = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
            i = end;
        } else if let Some(hashes) = raw_string_start(b, i) {
            // r"..." or r#"..."#: ends at the quote followed by as many '#'.
            let close = format!("\"{}", "#".repeat(hashes));
            let body = i + 2 + hashes;
            i = text[body..]
                .find(&close)
                .map_or(b.len(), |k| body + k + close.len());
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if b[i] == b'\'' && i + 3 < b.len() && b[i + 1] == b'\\' {
            // An escaped char literal ('\n', '\'', '\u{..}').
            i = text[i + 3..].find('\'').map_or(b.len(), |k| i + 3 + k + 1);
        } else if b[i] == b'\'' && i + 2 < b.len() && b[i + 2] == b'\'' {
            // A plain char literal ('"'); lifetimes ('a) are left alone.
            i += 3;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// The number of '#' of a raw string literal starting at `i` (`r"`, `r#"`, `br"`...).
fn raw_string_start(b: &[u8], i: usize) -> Option<usize> {
    let word_start = i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
    if b[i] != b'r' || !(word_start || (i > 0 && b[i - 1] == b'b')) {
        return None;
    }
    let hashes = b[i + 1..].iter().take_while(|c| **c == b'#').count();
    (b.get(i + 1 + hashes) == Some(&b'"')).then_some(hashes)
}

/// Every path that starts at `crate::` or `super::` in `code`, as absolute module paths
/// (the segments after `crate`), with `{a, b::c}` groups expanded to their first segments.
fn imported_paths(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let at_word = i == 0 || !ident(chars[i - 1]);
        let rest: String = chars[i..(i + 7).min(chars.len())].iter().collect();
        let (mut base, mut j) = if at_word && rest.starts_with("crate::") {
            (Vec::new(), i + 7)
        } else if at_word && rest.starts_with("super::") {
            // In `a/b.rs` and in `a/b/mod.rs` (both module a::b) `super` is `a`.
            let mut m = module.to_vec();
            m.pop();
            let mut j = i + 7;
            while chars[j..].starts_with(&['s', 'u', 'p', 'e', 'r', ':', ':']) {
                m.pop();
                j += 7;
            }
            (m, j)
        } else {
            i += 1;
            continue;
        };
        // Plain segments `x::y::`, then either a last segment or a `{...}` group.
        loop {
            let start = j;
            while j < chars.len() && ident(chars[j]) {
                j += 1;
            }
            let empty = start == j;
            if !empty {
                base.push(chars[start..j].iter().collect());
            }
            if chars[j..].starts_with(&[':', ':']) && chars.get(j + 2) != Some(&'{') {
                j += 2;
                continue;
            }
            // The group of `a::{..}`, or of `crate::{..}` right after the prefix.
            let group = if chars[j..].starts_with(&[':', ':', '{']) {
                Some(j + 3)
            } else if empty && chars.get(j) == Some(&'{') {
                Some(j + 1)
            } else {
                None
            };
            if let Some(first) = group {
                let (mut depth, mut k, mut item) = (1, first, String::new());
                let mut firsts = Vec::new();
                while k < chars.len() && depth > 0 {
                    match chars[k] {
                        '{' => depth += 1,
                        '}' => depth -= 1,
                        ',' if depth == 1 => firsts.push(std::mem::take(&mut item)),
                        c if depth == 1 => item.push(c),
                        _ => {}
                    }
                    k += 1;
                }
                firsts.push(item);
                for f in firsts {
                    let seg: String = f.trim().chars().take_while(|c| ident(*c)).collect();
                    if !seg.is_empty() && seg != "self" {
                        let mut p = base.clone();
                        p.push(seg);
                        out.push(p);
                    }
                }
                out.push(base.clone());
                j = k;
            } else {
                out.push(base.clone());
            }
            break;
        }
        i = j.max(i + 1);
    }
    out
}

/// The import edges between the children of `parent` (the crate root: `[]`; a folder:
/// `["render"]`), with root re-exports (`crate::Error`) resolved through `aliases`.
fn edges_under(src: &Path, parent: &[String], aliases: &BTreeMap<String, String>) -> Edges {
    let mut edges = Edges::new();
    let children: BTreeSet<String> = rust_files(src)
        .iter()
        .map(|f| module_of(f.strip_prefix(src).unwrap()))
        .filter(|m| m.len() > parent.len() && m[..parent.len()] == *parent)
        .map(|m| m[parent.len()].clone())
        .collect();
    for file in rust_files(src) {
        let rel = file.strip_prefix(src).unwrap();
        let module = module_of(rel);
        if module.len() <= parent.len() || module[..parent.len()] != *parent {
            continue;
        }
        let from = module[parent.len()].clone();
        let code = code_only(&std::fs::read_to_string(&file).unwrap());
        for path in imported_paths(&code, &module) {
            let mut path = path;
            if let Some(first) = path.first() {
                if parent.is_empty() {
                    if let Some(target) = aliases.get(first) {
                        path[0] = target.clone();
                    }
                }
            }
            if path.len() <= parent.len() || path[..parent.len()] != *parent {
                continue;
            }
            let to = &path[parent.len()];
            if *to != from && children.contains(to) {
                edges
                    .entry((from.clone(), to.clone()))
                    .or_default()
                    .insert(rel.display().to_string());
            }
        }
    }
    edges
}

/// A cycle of `edges` as its modules in order (first = last), if there is one.
fn find_cycle(edges: &Edges) -> Option<Vec<String>> {
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges.keys() {
        next.entry(a).or_default().push(b);
    }
    // Depth-first search; `stack` is the current path, `done` the nodes fully explored.
    fn visit<'a>(
        n: &'a str,
        next: &BTreeMap<&'a str, Vec<&'a str>>,
        stack: &mut Vec<&'a str>,
        done: &mut BTreeSet<&'a str>,
    ) -> Option<Vec<String>> {
        if let Some(k) = stack.iter().position(|s| *s == n) {
            let mut cycle: Vec<String> = stack[k..].iter().map(|s| s.to_string()).collect();
            cycle.push(n.to_string());
            return Some(cycle);
        }
        if done.contains(n) {
            return None;
        }
        stack.push(n);
        for m in next.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, next, stack, done) {
                return Some(c);
            }
        }
        stack.pop();
        done.insert(n);
        None
    }
    let (mut stack, mut done) = (Vec::new(), BTreeSet::new());
    let starts: Vec<&str> = next.keys().copied().collect();
    starts
        .into_iter()
        .find_map(|n| visit(n, &next, &mut stack, &mut done))
}

/// The cycle with the files that make each of its edges, for the failure message.
fn describe(cycle: &[String], edges: &Edges) -> String {
    cycle
        .windows(2)
        .map(|w| {
            let files = &edges[&(w[0].clone(), w[1].clone())];
            let files: Vec<&str> = files.iter().map(String::as_str).collect();
            format!("{} -> {} ({})", w[0], w[1], files.join(", "))
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// `pub use m::{A, B}` at the crate root: `A` and `B` stand for module `m`.
fn root_aliases(src: &Path) -> BTreeMap<String, String> {
    let lib = code_only(&std::fs::read_to_string(src.join("lib.rs")).unwrap());
    let mut out = BTreeMap::new();
    for line in lib
        .lines()
        .filter(|l| l.trim_start().starts_with("pub use "))
    {
        let rest = line.trim_start().trim_start_matches("pub use ");
        let module: String = rest.chars().take_while(|c| *c != ':').collect();
        let items = rest[module.len()..].trim_start_matches("::");
        for item in items.trim_matches(|c| "{};".contains(c)).split(',') {
            out.insert(item.trim().to_string(), module.clone());
        }
    }
    out
}

fn src_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Oracle: the `use` paths written in `src/` (read as text, not through the compiler). The
/// folders form a layered graph: a cycle is reported with the files that make each edge.
/// The known edges checked first make sure the reader sees imports at all.
#[test]
fn module_folders_import_each_other_without_a_cycle() {
    let src = src_dir();
    let aliases = root_aliases(&src);
    let edges = edges_under(&src, &[], &aliases);
    for (a, b) in [("plots", "scene"), ("engine", "gpu"), ("scene", "model")] {
        assert!(
            edges.contains_key(&(a.to_string(), b.to_string())),
            "the reader missed {a} -> {b}; edges: {:?}",
            edges.keys().collect::<Vec<_>>()
        );
    }
    for (a, b) in [("scene", "plots"), ("scene", "engine"), ("gpu", "engine")] {
        assert!(
            !edges.contains_key(&(a.to_string(), b.to_string())),
            "{a} imports {b}: {:?}",
            edges[&(a.to_string(), b.to_string())]
        );
    }
    if let Some(cycle) = find_cycle(&edges) {
        panic!(
            "import cycle between module folders: {}",
            describe(&cycle, &edges)
        );
    }
}

/// Folders whose modules still import each other in a circle, each a known debt: the test
/// fails when one of them becomes clean (take it off the list) or another folder gets one.
/// analysis: hopf <-> stability (the generic Hopf finder and the maglev stability report);
/// model: compile <-> generic (the compiler builds a `Model`, which reads the compiler's
/// graph slots).
const KNOWN_CYCLES: &[&str] = &["analysis", "model"];

/// Oracle: as above, for the modules inside each folder of `src/` (render/layout once
/// imported colorbar and legend, which imported it).
#[test]
fn modules_inside_each_folder_import_each_other_without_a_cycle() {
    let src = src_dir();
    let aliases = root_aliases(&src);
    let mut folders: BTreeSet<Vec<String>> = BTreeSet::new();
    for f in rust_files(&src) {
        let rel = f.strip_prefix(&src).unwrap();
        if rel.file_name().is_some_and(|n| n == "mod.rs") {
            folders.insert(module_of(rel));
        }
    }
    assert!(folders.contains(&vec!["render".to_string()]));
    let mut problems = Vec::new();
    for folder in &folders {
        let name = folder.join("/");
        let edges = edges_under(&src, folder, &aliases);
        match (find_cycle(&edges), KNOWN_CYCLES.contains(&name.as_str())) {
            (Some(cycle), false) => {
                problems.push(format!("cycle in {name}: {}", describe(&cycle, &edges)))
            }
            (None, true) => {
                problems.push(format!("{name} has no cycle now: take it off KNOWN_CYCLES"))
            }
            _ => {}
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Oracle: a hand-made graph with the cycle a -> b -> c -> a and a side branch; and the path
/// reader on lines whose imports are known.
#[test]
fn cycle_finder_reports_a_planted_cycle_and_reader_expands_groups() {
    let mut edges = Edges::new();
    for (a, b) in [("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")] {
        edges.insert((a.into(), b.into()), BTreeSet::from(["f.rs".to_string()]));
    }
    let cycle = find_cycle(&edges).expect("a cycle");
    assert_eq!(cycle.first(), cycle.last());
    assert_eq!(cycle.len(), 4, "{cycle:?}");
    edges.remove(&("c".to_string(), "a".to_string()));
    assert_eq!(find_cycle(&edges), None);

    let module = vec!["scene".to_string(), "plot".to_string(), "x".to_string()];
    let code = code_only(
        "use crate::{engine::{Engine, Ran}, model};\n// use crate::plots;\n\
         let s = \"crate::gpu\";\nuse super::super::budget::X;\nuse super::axis;",
    );
    let firsts: BTreeSet<String> = imported_paths(&code, &module)
        .into_iter()
        .map(|p| p.join("::"))
        .collect();
    for want in ["engine", "model", "scene::budget::X", "scene::plot::axis"] {
        assert!(firsts.contains(want), "{want} not in {firsts:?}");
    }
    assert!(!firsts
        .iter()
        .any(|p| p.contains("plots") || p.contains("gpu")));
}

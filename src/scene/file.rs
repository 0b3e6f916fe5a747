//! `SceneFile`: the literal TOML of a scene, and `--set` overrides applied to it by dotted path.

use super::image::ImageFile;
use super::lists::too_big;
use super::Plot;
use crate::backend::{Backend, Precision};
use crate::error::{Error, Result};
use crate::model::Variant;
use serde::Deserialize;
use std::collections::BTreeMap;

/// A scene as written in the file, before validation. Unknown fields are rejected.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Figure title (empty or omitted: no title band).
    #[serde(default)]
    pub title: String,
    /// Output stem: `<stem>.png`, `.csv`, `.scene.toml` are written into the output folder.
    pub output: String,
    /// Magnet model: "linearized" (seed eq. 7, default) or "full" (MODEL.md §2.6).
    #[serde(default)]
    pub model: Variant,
    /// Sweep backend: "auto" (default), "gpu" or "cpu".
    #[serde(default)]
    pub backend: Backend,
    /// GPU precision: "f32" (default) or "f64".
    #[serde(default)]
    pub precision: Precision,
    /// Overrides of the SI parameters by name; also `omega` (rad/s, instead of `Omega`) and
    /// `i0` (explicit equilibrium current, A).
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// Formats, size (pixels or paper), dpi, text size, style preset, colour map.
    #[serde(default)]
    pub image: ImageFile,
    /// What to draw; `kind` selects the plot.
    pub plot: Plot,
    /// Written by `render` into resolved scenes for provenance; ignored on load.
    #[serde(default)]
    pub derived: Option<toml::Table>,
    /// Written by `render` into resolved scenes for provenance; ignored on load.
    #[serde(default)]
    pub provenance: Option<toml::Table>,
}

/// Parses scene text, applies `overrides` (`dotted.path=VALUE`), and deserialises it.
/// `origin` names the file in errors.
pub fn parse(origin: &str, text: &str, overrides: &[String]) -> Result<SceneFile> {
    check_list_lengths(origin, text, overrides)?;
    if overrides.is_empty() {
        // Straight from the file, so that error positions are the file's own lines.
        return deserialize(origin, text);
    }
    let merged = merge(origin, text, overrides)?;
    deserialize(origin, &merged).map_err(|e| blame(e, origin, text, overrides))
}

/// Refuses a scene or `--set` value whose lists are too long or too deeply nested
/// ([`super::lists`]), before anything is parsed, naming the list.
fn check_list_lengths(origin: &str, text: &str, overrides: &[String]) -> Result<()> {
    if let Some((at, why)) = too_big(text) {
        let line = text[..at].matches('\n').count() + 1;
        let field = field_at(text, at).map_or(String::new(), |f| format!("{f}: "));
        return Err(Error::Scene {
            path: origin.to_string(),
            message: format!("line {line}: {field}{why}"),
        });
    }
    for (key, value) in overrides.iter().filter_map(|o| o.split_once('=')) {
        if let Some((_, why)) = too_big(&format!("v = {value}")) {
            return Err(Error::invalid(format!("--set {}", key.trim()), why));
        }
    }
    Ok(())
}

/// The scene text with `overrides` applied, re-serialised: errors then point into this merged
/// text, which names every field.
fn merge(origin: &str, text: &str, overrides: &[String]) -> Result<String> {
    let mut table: toml::Table = text.parse().map_err(|e| toml_error(origin, text, &e))?;
    for o in overrides {
        apply_override(&mut table, o)?;
    }
    toml::to_string(&table).map_err(|e| Error::Scene {
        path: origin.to_string(),
        message: e.to_string(),
    })
}

/// The error of a merged scene, told where it came from: a `--set` whose path is the field
/// (or inside it) is named as `--set KEY=VALUE`; otherwise the file's own error, with its
/// own line numbers (the merged text's lines mean nothing to the user); and when the file
/// alone is fine, the first `--set` that breaks it (e.g. an unknown top-level field).
fn blame(e: Error, origin: &str, text: &str, overrides: &[String]) -> Error {
    let Error::Scene { message, .. } = &e else {
        return e;
    };
    let rest = without_line(message);
    if let Some((field, detail)) = rest.split_once(": ") {
        let set = overrides.iter().rev().find(|o| {
            let key = o.split_once('=').map_or("", |(k, _)| k.trim());
            key == field
                || key.starts_with(&format!("{field}."))
                || field.starts_with(&format!("{key}."))
        });
        if let Some(o) = set {
            return Error::invalid(format!("--set {o}"), detail);
        }
    }
    if let Err(own) = deserialize(origin, text) {
        return own;
    }
    let first_bad = (1..=overrides.len()).find_map(|n| {
        let e = deserialize(origin, &merge(origin, text, &overrides[..n]).ok()?).err()?;
        match e {
            Error::Scene { message, .. } => {
                Some((&overrides[n - 1], without_line(&message).to_string()))
            }
            _ => None,
        }
    });
    match first_bad {
        Some((o, detail)) => Error::invalid(format!("--set {o}"), detail),
        None => Error::Scene {
            path: format!("{origin} with --set"),
            message: rest.to_string(),
        },
    }
}

/// `message` without its leading "line N: ".
fn without_line(message: &str) -> &str {
    message
        .split_once(": ")
        .filter(|(l, _)| l.starts_with("line "))
        .map_or(message, |(_, r)| r)
}

/// Deserialises scene text; an error inside `[plot]` is re-read through the kind's own spec
/// so that the message names the field.
fn deserialize(origin: &str, text: &str) -> Result<SceneFile> {
    toml::from_str(text).map_err(|e| {
        let generic = toml_error(origin, text, &e);
        let Error::Scene { message, .. } = &generic else {
            return generic;
        };
        let Some(detail) = plot_error(text, message) else {
            return generic;
        };
        // Keep the "line N" of the generic message (the [plot] table's position).
        let line = message
            .split_once(": ")
            .map(|(l, _)| l)
            .filter(|l| l.starts_with("line "));
        let message = match line {
            Some(l) => format!("{l}: {detail}"),
            None => detail,
        };
        Error::Scene {
            path: origin.to_string(),
            message,
        }
    })
}

/// The error of the `[plot]` table read alone as its kind's spec, naming `plot.<field>`.
/// `message` is the error of the whole scene.
fn plot_error(text: &str, message: &str) -> Option<String> {
    let table: toml::Table = text.parse().ok()?;
    let mut plot = table.get("plot")?.as_table()?.clone();
    let kind = plot.remove("kind")?.as_str()?.to_string();
    let sub = toml::to_string(&plot).ok()?;
    let Some(e) = super::plot::spec_error(&kind, &sub) else {
        return long_array(&table, message);
    };
    let field = e
        .span()
        .and_then(|s| field_at(&sub, s.start.min(sub.len())));
    let field = field.map_or("plot".to_string(), |f| format!("plot.{f}"));
    let message = e.message().trim().replace('\n', " ");
    Some(format!("{field}: {message}"))
}

/// Arrays tried by [`long_array`]; a scene has a handful of fixed-size arrays.
const LONG_ARRAY_CANDIDATES: usize = 32;

/// One step of a path into a TOML value: a key or an array index.
#[derive(Clone)]
enum Step {
    Key(String),
    Index(usize),
}

/// A fixed-size array inside `[plot]` given too many numbers ("invalid length 3, expected 2
/// elements"): the tagged `Plot` enum reports it without a position and the spec read alone
/// silently drops the extra numbers, so each array of that length is cut to the expected one
/// until the error goes away; that array is named, e.g. "plot.x.range: 3 numbers given,
/// takes 2".
fn long_array(table: &toml::Table, message: &str) -> Option<String> {
    let (given, rest) = message
        .split_once("invalid length ")?
        .1
        .split_once(", expected ")?;
    let given: usize = given.parse().ok()?;
    let takes: usize = rest.split(' ').next()?.parse().ok()?;
    let mut found = Vec::new();
    arrays_of_len(table.get("plot")?, &mut Vec::new(), given, &mut found);
    found.into_iter().find_map(|path| {
        let mut t = table.clone();
        let mut node = t.get_mut("plot")?;
        for step in &path {
            node = match step {
                Step::Key(k) => node.get_mut(k.as_str())?,
                Step::Index(i) => node.get_mut(*i)?,
            };
        }
        node.as_array_mut()?.truncate(takes);
        let still = toml::from_str::<SceneFile>(&toml::to_string(&t).ok()?)
            .err()
            .is_some_and(|e| e.message().contains(&format!("invalid length {given}")));
        let name: String = path
            .iter()
            .map(|s| match s {
                Step::Key(k) => format!(".{k}"),
                Step::Index(i) => format!("[{i}]"),
            })
            .collect();
        (!still).then(|| format!("plot{name}: {given} numbers given, takes {takes}"))
    })
}

/// Collects into `out` the paths (below `path`) of every array of `len` elements in `v`.
fn arrays_of_len(v: &toml::Value, path: &mut Vec<Step>, len: usize, out: &mut Vec<Vec<Step>>) {
    if out.len() >= LONG_ARRAY_CANDIDATES {
        return;
    }
    let children: Vec<(Step, &toml::Value)> = match v {
        toml::Value::Array(a) => {
            if a.len() == len {
                out.push(path.clone());
            }
            a.iter()
                .enumerate()
                .map(|(i, x)| (Step::Index(i), x))
                .collect()
        }
        toml::Value::Table(t) => t.iter().map(|(k, x)| (Step::Key(k.clone()), x)).collect(),
        _ => return,
    };
    for (step, child) in children {
        path.push(step);
        arrays_of_len(child, path, len, out);
        path.pop();
    }
}

/// One line naming the problem: "line N: [field: ]message".
fn toml_error(origin: &str, text: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().replace('\n', " ");
    let location = e
        .span()
        .filter(|s| text.is_char_boundary(s.start.min(text.len())))
        .map(|s| {
            let at = s.start.min(text.len());
            let line = text[..at].matches('\n').count() + 1;
            match field_at(text, at) {
                Some(field) => format!("line {line}: {field}: "),
                None => format!("line {line}: "),
            }
        })
        .unwrap_or_default();
    Error::Scene {
        path: origin.to_string(),
        message: format!("{location}{message}"),
    }
}

/// What the error at byte `at` is about: for a value (type errors point at it) the last
/// `[table]` header above plus its key; for a `[table]` header (unknown fields, and every
/// error inside `[plot]`, whose tagged enum loses the values' positions) the table's name.
/// `None` elsewhere, e.g. for errors about the whole document.
fn field_at(text: &str, at: usize) -> Option<String> {
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let header = |l: &str| {
        l.strip_prefix('[')
            .filter(|l| !l.starts_with('['))
            .and_then(|l| l.split(']').next())
            .map(|t| t.trim().to_string())
            .filter(|t| !t.is_empty())
    };
    let line = text[start..].lines().next().unwrap_or("").trim_start();
    if line.starts_with('[') && !text[start..at].contains('=') {
        return header(line);
    }
    let (key, _) = text[start..at].split_once('=')?;
    let key = key.trim().trim_matches('"');
    if key.is_empty() || key.starts_with('[') || key.starts_with('#') {
        return None;
    }
    let table = text[..start]
        .lines()
        .rev()
        .map(str::trim_start)
        .find(|l| l.starts_with('['))
        .and_then(header);
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key.to_string(),
    })
}

/// Sets `path.to.key = VALUE` in `table`. VALUE is read as a TOML value (number, boolean,
/// string, array, inline table); anything that does not parse is taken as a string.
pub fn apply_override(table: &mut toml::Table, assignment: &str) -> Result<()> {
    let (path, raw) = assignment.split_once('=').ok_or_else(|| {
        Error::invalid(
            "--set",
            format!("'{assignment}' is not KEY=VALUE (e.g. params.kp=9000)"),
        )
    })?;
    let path = path.trim();
    let keys: Vec<&str> = path.split('.').collect();
    if path.is_empty() || keys.iter().any(|k| k.is_empty()) {
        return Err(Error::invalid(
            "--set",
            format!("'{path}' is not a dotted field path"),
        ));
    }
    let value = format!("v = {}", raw.trim())
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.trim().to_string()));
    let mut node = table;
    for key in &keys[..keys.len() - 1] {
        let entry = node
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry.as_table_mut().ok_or_else(|| {
            Error::invalid(
                "--set",
                format!("'{path}': '{key}' is not a table in the scene"),
            )
        })?;
    }
    node.insert(keys[keys.len() - 1].to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the expected TOML trees written by hand.
    #[test]
    fn overrides_set_nested_values_and_parse_types() {
        let mut t: toml::Table = "a = 1\n[plot]\nkind = 'x'\n".parse().unwrap();
        apply_override(&mut t, "params.kp=9000").unwrap();
        apply_override(&mut t, "plot.t_end = 2.5").unwrap();
        apply_override(&mut t, "plot.kind=time_response").unwrap();
        assert_eq!(t["params"]["kp"].as_integer(), Some(9000));
        assert_eq!(t["plot"]["t_end"].as_float(), Some(2.5));
        assert_eq!(t["plot"]["kind"].as_str(), Some("time_response"));
        assert!(apply_override(&mut t, "novalue").is_err());
        assert!(apply_override(&mut t, "a.b=1").is_err());
        assert!(apply_override(&mut t, "x..y=1").is_err());
    }

    /// Oracle: scene texts with one error at a known line and field, written by hand.
    #[test]
    fn errors_name_the_line_and_the_field() {
        let head = "title = 't'\noutput = 'o'\n";
        let plot = "[plot]\nkind = 'time_response'\n";
        let cases = [
            (
                format!("[image]\nwidth = -3\n{plot}"),
                "line 4: image.width: ",
            ),
            // Blank lines and comments: positions are the file's own.
            (
                format!("\n# c\n[params]\nF0 = 0.0\n\n[image]\nheight = 1.5\n{plot}"),
                "line 9: image.height: ",
            ),
            // Inside [plot] the value is re-read through the kind's spec, which names it.
            (
                format!("{plot}t_end = 'x'\n"),
                "line 3: plot.t_end: invalid type",
            ),
            (
                format!("{plot}\n\nt_stop = 1\n"),
                "line 3: plot: unknown field `t_stop`",
            ),
            (
                format!("colour = 1\n{plot}"),
                "line 3: unknown field `colour`",
            ),
            // A fixed-size array with too many numbers, which the tagged plot table reports
            // without a position.
            (
                "[plot]\nkind = 'bifurcation'\nx = { param = 'kp', range = [1.0, 2.0, 3.0], steps = 3 }\n"
                    .into(),
                "line 3: plot.x.range: 3 numbers given, takes 2",
            ),
        ];
        for (body, want) in cases {
            let e = parse("s", &format!("{head}{body}"), &[]).unwrap_err();
            assert!(e.to_string().starts_with(&format!("s: {want}")), "{e}");
        }
        // Through an override the error points into the merged text, which names the field.
        let e = parse("s", &format!("{head}{plot}"), &["image.height=1.5".into()]).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("--set image.height=1.5: invalid type"),
            "{e}"
        );
    }

    /// Oracle: the field written in the scene text (wrong-typed values inside `[plot]`).
    #[test]
    fn wrong_types_inside_plot_name_the_field() {
        let text = "title = 't'\noutput = 'o'\n[plot]\nkind = 'time_response'\nt_end = 'x'\n";
        let e = parse("s.toml", text, &[]).unwrap_err().to_string();
        assert!(e.contains("plot.t_end"), "{e}");
        let text = "title = 't'\noutput = 'o'\n[plot]\nkind = 'bifurcation'\n\
                    x = { param = 'kp', range = [1.0, 'a'], steps = 3 }\n";
        let e = parse("s.toml", text, &[]).unwrap_err().to_string();
        assert!(e.contains("plot.x.range"), "{e}");
        let e = parse("s.toml", text, &["plot.samples=abc".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("plot."), "{e}");
    }
}

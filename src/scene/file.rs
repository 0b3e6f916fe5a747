//! `SceneFile`: the literal TOML of a scene, and `--set` overrides applied to it by dotted path.

use crate::engine::{Backend, Precision};
use crate::error::{Error, Result};
use crate::model::Variant;
use crate::plots::Plot;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A scene as written in the file, before validation. Unknown fields are rejected.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Figure title.
    pub title: String,
    /// Output stem: `<stem>.png`, `.csv`, `.scene.toml` are written into the output folder.
    pub output: String,
    /// Magnet model: "linearized" (seed eq. 7, default) or "full" (MODEL.md §2.6).
    #[serde(default)]
    pub model: Variant,
    /// Sweep backend: "gpu" (default) or "cpu".
    #[serde(default)]
    pub backend: Backend,
    /// GPU precision: "f32" (default) or "f64".
    #[serde(default)]
    pub precision: Precision,
    /// Overrides of the SI parameters by name; also `omega` (rad/s, instead of `Omega`) and
    /// `i0` (explicit equilibrium current, A).
    #[serde(default)]
    pub params: BTreeMap<String, f64>,
    /// Image size in pixels.
    #[serde(default)]
    pub image: Image,
    /// What to draw; `kind` selects the plot.
    pub plot: Plot,
    /// Written by `render` into resolved scenes for provenance; ignored on load.
    #[serde(default)]
    pub derived: Option<toml::Table>,
    /// Written by `render` into resolved scenes for provenance; ignored on load.
    #[serde(default)]
    pub provenance: Option<toml::Table>,
}

/// Image size in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Image {
    /// Width, 160..=8000.
    pub width: u32,
    /// Height, 120..=8000.
    pub height: u32,
}

impl Default for Image {
    fn default() -> Self {
        Image {
            width: 1600,
            height: 1000,
        }
    }
}

/// Parses scene text, applies `overrides` (`dotted.path=VALUE`), and deserialises it.
/// `origin` names the file in errors.
pub fn parse(origin: &str, text: &str, overrides: &[String]) -> Result<SceneFile> {
    let mut table: toml::Table = text.parse().map_err(|e| toml_error(origin, text, &e))?;
    for o in overrides {
        apply_override(&mut table, o)?;
    }
    // Re-serialise so that errors of overridden values point at a readable text.
    let merged = toml::to_string(&table).map_err(|e| Error::Scene {
        path: origin.to_string(),
        message: e.to_string(),
    })?;
    toml::from_str(&merged).map_err(|e| {
        let shown = if overrides.is_empty() {
            text
        } else {
            merged.as_str()
        };
        toml_error(origin, shown, &e)
    })
}

/// One line naming the problem: "line N: message".
fn toml_error(origin: &str, text: &str, e: &toml::de::Error) -> Error {
    let message = e.message().trim().replace('\n', " ");
    let location = e
        .span()
        .map(|s| {
            format!(
                "line {}: ",
                text[..s.start.min(text.len())].lines().count().max(1)
            )
        })
        .unwrap_or_default();
    Error::Scene {
        path: origin.to_string(),
        message: format!("{location}{message}"),
    }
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
}

//! The bundled models (`models/*.toml`, embedded in the binary) and loading a model by
//! bundled name or file path.

use super::compile::compile;
use super::definition::{read, Source};
use super::generic::Model;
use crate::error::{Error, Result};

/// Every bundled model: name and file text.
pub const BUNDLED: [(&str, &str); 7] = [
    (
        "maglev_linearized",
        include_str!("../../models/maglev_linearized.toml"),
    ),
    ("maglev_full", include_str!("../../models/maglev_full.toml")),
    ("lorenz", include_str!("../../models/lorenz.toml")),
    ("rossler", include_str!("../../models/rossler.toml")),
    ("duffing", include_str!("../../models/duffing.toml")),
    ("van_der_pol", include_str!("../../models/van_der_pol.toml")),
    ("ems_1dof", include_str!("../../models/ems_1dof.toml")),
];

/// Compiles the model file `text`; `file` names it in error locations.
///
/// # Errors
/// [`Error::Model`] at `file:line:col` (see [`compile`] and [`read`]).
pub fn from_toml(file: &str, text: &str) -> Result<Model> {
    let src = Source { file, text };
    compile(src, read(src)?)
}

/// The bundled model `name`.
///
/// # Errors
/// [`Error::Invalid`] listing the bundled names when there is none of that name.
pub fn bundled(name: &str) -> Result<Model> {
    match BUNDLED.iter().find(|(n, _)| *n == name) {
        Some((n, text)) => from_toml(&format!("<bundled>/{n}.toml"), text),
        None => Err(Error::invalid(
            "model",
            format!(
                "no bundled model '{name}'; bundled: {} (or give a path to a .toml file)",
                BUNDLED.map(|(n, _)| n).join(", ")
            ),
        )),
    }
}

/// A bundled model by name, or else the model file at path `name_or_path`.
///
/// # Errors
/// As [`bundled`] and [`from_toml`]; [`Error::Io`] when the file cannot be read.
pub fn load(name_or_path: &str) -> Result<Model> {
    if BUNDLED.iter().any(|(n, _)| *n == name_or_path) {
        return bundled(name_or_path);
    }
    let looks_like_path = name_or_path.ends_with(".toml") || name_or_path.contains('/');
    if !looks_like_path {
        return bundled(name_or_path);
    }
    let text = std::fs::read_to_string(name_or_path).map_err(|source| Error::Io {
        path: name_or_path.into(),
        source,
    })?;
    from_toml(name_or_path, &text)
}

//! `SceneFile` -> `Scene`: every error names the field path, the bad value and the allowed
//! range.

use super::{Scene, SceneFile};
use crate::error::{Error, Result};
use crate::model::{check_model, check_range, param_index, Derived, Params, PARAMS};
use crate::output::MAX_FILE_NAME;
use std::collections::BTreeMap;

/// Longest output stem: room is left for the longest suffix a set uses (up to 32 bytes,
/// e.g. `.scene.toml`) within [`MAX_FILE_NAME`].
pub const MAX_STEM: usize = MAX_FILE_NAME - 32;

/// Validates a parsed scene file.
pub fn validate(f: SceneFile) -> Result<Scene> {
    let stem_ok = !f.output.is_empty()
        && f.output.len() <= MAX_STEM
        && f.output
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c))
        && !f.output.starts_with('.');
    if !stem_ok {
        return Err(Error::OutOfRange {
            field: "output".into(),
            value: format!("{:?}", f.output),
            allowed: format!(
                "a file stem of 1..={MAX_STEM} letters, digits, '_', '-' and '.', not starting \
                 with '.' (the folder is --out)"
            ),
        });
    }
    let image = f.image.resolve()?;
    let params = params_from_map(&f.params)?;
    check_model(&params, f.model, "params.ka")?;
    let plot = f.plot.validate(&params, f.model)?;
    Ok(Scene {
        title: f.title,
        output: f.output,
        model: f.model,
        backend: f.backend,
        precision: f.precision,
        params,
        image,
        plot,
    })
}

/// Defaults plus `[params]`-style overrides by name; `omega` (rad/s) and `i0` (A) are
/// special. Errors name `params.<name>`.
pub fn params_from_map(map: &BTreeMap<String, f64>) -> Result<Params> {
    let mut p = Params::default();
    for (name, &value) in map {
        let field = format!("params.{name}");
        match name.as_str() {
            "omega" | "i0" => {}
            _ => {
                param_index(name).map_err(|_| Error::UnknownParam {
                    name: field.clone(),
                    known: format!(
                        "{}, omega, i0",
                        PARAMS.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
                    ),
                })?;
                p.set(name, value, &field)?;
            }
        }
    }
    if let Some(&i0) = map.get("i0") {
        check_range("params.i0", i0, 1e-6, 1e6)?;
        p.i0 = Some(i0);
    }
    if let Some(&omega) = map.get("omega") {
        if map.contains_key("Omega") {
            return Err(Error::invalid(
                "params.omega",
                "give either omega (rad/s) or Omega (normalised), not both",
            ));
        }
        let w0 = Derived::new(&p).w0;
        check_range("params.omega", omega, 1e-4 * w0, 1e3 * w0)?;
        p.set("Omega", omega / w0, "params.omega")?;
    }
    Ok(p)
}

//! `SceneFile` -> `Scene`: every error names the field path, the bad value and the allowed
//! range.

use super::{Scene, SceneFile};
use crate::error::{Error, Result};
use crate::model::{check_model, check_range, param_index, Model, Params, Variant, PARAMS};
use crate::output::MAX_FILE_NAME;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

/// Longest output stem: room is left for the longest suffix a set uses (up to 32 bytes,
/// e.g. `.scene.toml`) within [`MAX_FILE_NAME`].
pub const MAX_STEM: usize = MAX_FILE_NAME - 32;

/// Validates a parsed scene file read from `origin` (model file paths are relative to its
/// folder).
pub fn validate(f: SceneFile, origin: &str) -> Result<Scene> {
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
    let (model, model_source, variant) = scene_model(&f.model, origin)?;
    let (params, values) = match variant {
        Some(v) => {
            let params = params_from_map(&f.params)?;
            check_model(&params, v, "params.ka")?;
            let values = params.values_for(&model);
            (params, values)
        }
        None => (Params::default(), values_from_map(&model, &f.params)?),
    };
    let plot = f
        .plot
        .validate(&model, &values, variant.map(|v| (&params, v)))?;
    Ok(Scene {
        title: f.title,
        output: f.output,
        model,
        model_source,
        values,
        variant,
        backend: f.backend,
        precision: f.precision,
        params,
        image,
        plot,
    })
}

/// The model a scene's `model` key names, how the resolved scene names it, and its maglev
/// variant: "linearized" / "full" (also "maglev_linearized" / "maglev_full") are the bundled
/// maglev models, another name a bundled model, and a value ending in `.toml` or holding a
/// `/` a model file, relative to the folder of the scene file `origin`. Errors name `model`
/// (unknown name, with the bundled ones) or the model file (line, column, symbol).
fn scene_model(key: &str, origin: &str) -> Result<(Arc<Model>, String, Option<Variant>)> {
    let variant = match key {
        "linearized" | "maglev_linearized" => Some(Variant::Linearized),
        "full" | "maglev_full" => Some(Variant::Full),
        _ => None,
    };
    if let Some(v) = variant {
        return Ok((v.shared(), v.name().to_string(), Some(v)));
    }
    if !(key.ends_with(".toml") || key.contains('/')) {
        let m = crate::model::bundled(key).map_err(|e| match e {
            Error::Invalid { message, .. } => Error::invalid(
                "model",
                format!("{message}; the maglev models are \"linearized\" and \"full\""),
            ),
            e => e,
        })?;
        return Ok((Arc::new(m), key.to_string(), None));
    }
    let folder = Path::new(origin).parent().unwrap_or(Path::new(""));
    let path = folder.join(key);
    let source = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
    let m = crate::model::load(&path.display().to_string())?;
    Ok((Arc::new(m), source.display().to_string(), None))
}

/// The defaults of `model` with `[params]` overrides by name, range-checked; errors name
/// `params.<name>` (an unknown name with the model's parameters).
pub fn values_from_map(model: &Model, map: &BTreeMap<String, f64>) -> Result<Vec<f64>> {
    let mut v = model.defaults();
    for (name, &value) in map {
        let i = model.param_index(name).map_err(|e| match e {
            Error::UnknownParam { known, .. } => Error::UnknownParam {
                name: format!("params.{name}"),
                known: format!("{known} (the parameters of model {})", model.name()),
            },
            e => e,
        })?;
        v[i] = value;
    }
    model.check(&v)?;
    Ok(v)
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
        let w0 = p.derived("w0");
        check_range("params.omega", omega, 1e-4 * w0, 1e3 * w0)?;
        p.set("Omega", omega / w0, "params.omega")?;
    }
    Ok(p)
}

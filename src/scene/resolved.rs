//! The resolved scene written beside every figure: every parameter including defaults and
//! derived quantities, the plot spec with defaults filled in, tool version and backend. It is
//! itself a valid scene file.

use super::Scene;
use crate::error::{Error, Result};
use crate::model::PARAMS;

/// TOML text of the resolved scene; `provenance` adds lines such as the adapter name.
pub fn resolved_toml(scene: &Scene, provenance: &[(String, String)]) -> Result<String> {
    let ser = |what: &str, e: &dyn std::fmt::Display| {
        Error::invalid("scene", format!("cannot write the resolved {what}: {e}"))
    };
    let mut root = toml::Table::new();
    let s = |v: &str| toml::Value::String(v.to_string());
    root.insert("title".into(), s(&scene.title));
    root.insert("output".into(), s(&scene.output));
    root.insert("model".into(), s(&scene.model_source));
    root.insert(
        "backend".into(),
        toml::Value::try_from(scene.backend).expect("enum"),
    );
    root.insert(
        "precision".into(),
        toml::Value::try_from(scene.precision).expect("enum"),
    );
    let mut params = toml::Table::new();
    match scene.variant {
        Some(_) => {
            for (spec, v) in PARAMS.iter().zip(scene.params.values) {
                params.insert(spec.name.into(), toml::Value::Float(v));
            }
            if let Some(i0) = scene.params.i0 {
                params.insert("i0".into(), toml::Value::Float(i0));
            }
        }
        None => {
            for (p, &v) in scene.model.params().iter().zip(&scene.values) {
                params.insert(p.name.name.clone(), toml::Value::Float(v));
            }
        }
    }
    root.insert("params".into(), toml::Value::Table(params));
    root.insert(
        "image".into(),
        toml::Value::try_from(&scene.image).expect("image"),
    );
    root.insert(
        "plot".into(),
        toml::Value::try_from(&scene.plot).map_err(|e| ser("plot", &e))?,
    );
    let mut derived = toml::Table::new();
    let ev = scene.model.evaluator(&scene.values);
    for (d, v) in scene.model.derived().iter().zip(ev.derived()) {
        derived.insert(d.name.name.clone(), toml::Value::Float(v));
    }
    root.insert("derived".into(), toml::Value::Table(derived));
    let mut prov = toml::Table::new();
    prov.insert(
        "tool".into(),
        s(concat!("maglev-bif ", env!("CARGO_PKG_VERSION"))),
    );
    for (k, v) in provenance {
        prov.insert(k.clone(), s(v));
    }
    root.insert("provenance".into(), toml::Value::Table(prov));
    let body = toml::to_string(&root).map_err(|e| ser("scene", &e))?;
    Ok(format!(
        "# Resolved scene written by maglev-bif: every parameter, defaults included.\n\
         # [derived] and [provenance] are informational and ignored when this file is loaded.\n{body}"
    ))
}

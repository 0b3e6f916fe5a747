//! Scenes: one TOML file describes one figure. `load` reads, overrides and validates a scene
//! once; inner code only sees the checked [`Scene`].

mod file;
mod image;
mod lists;
pub mod plot;
mod resolved;
pub mod schema;
mod validate;

pub use file::{apply_override, parse, SceneFile};
pub use image::{ColormapName, Format, Image, ImageFile, Style};
pub use plot::Plot;
pub use resolved::resolved_toml;
pub use validate::params_from_map;

use crate::backend::{Backend, Precision};
use crate::error::{Error, Result};
use crate::model::{Model, Params, Variant};
use std::path::Path;
use std::sync::Arc;

/// Largest scene file read, in bytes (scenes are a few kB; the limit bounds parsing memory).
pub const MAX_SCENE_BYTES: u64 = 1 << 20;

/// The embedded default scene, rendered by `render` with no argument: the seed paper's
/// Figure 13 bifurcation diagram over kp (`scenes/fig13_bifurcation_kp.toml`).
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/fig13_bifurcation_kp.toml");

/// A validated scene: every value checked against its allowed range.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Figure title.
    pub title: String,
    /// Output file stem.
    pub output: String,
    /// The model (bundled or read from a model file).
    pub model: Arc<Model>,
    /// How the resolved scene names the model: "linearized", "full", a bundled name, or the
    /// model file's absolute path.
    pub model_source: String,
    /// The model's parameter values (defaults plus `[params]`), in its order.
    pub values: Vec<f64>,
    /// The maglev magnet model when `model` is a bundled maglev model (its physical
    /// constraints are checked at validation and its paper figures keep their own words).
    pub variant: Option<Variant>,
    /// Sweep backend.
    pub backend: Backend,
    /// GPU precision.
    pub precision: Precision,
    /// The maglev parameters (defaults plus overrides; the defaults for other models).
    pub params: Params,
    /// Formats, pixel size, dpi, text size and colour map.
    pub image: Image,
    /// What to draw (validated).
    pub plot: Plot,
}

/// Parameters from command-line assignments `NAME=VALUE` or `params.NAME=VALUE` (the
/// `--set` of `stability` and `lyapunov`), validated like a scene's `[params]`.
pub fn params_from_assignments(sets: &[String]) -> Result<Params> {
    let mut map = std::collections::BTreeMap::new();
    for a in sets {
        let (k, v) = a.split_once('=').ok_or_else(|| {
            Error::invalid("--set", format!("'{a}' is not NAME=VALUE (e.g. kd=-0.9)"))
        })?;
        let name = k.trim().strip_prefix("params.").unwrap_or(k.trim());
        let value: f64 = v.trim().parse().map_err(|_| {
            Error::invalid(
                format!("params.{name}"),
                format!("'{}' is not a number", v.trim()),
            )
        })?;
        map.insert(name.to_string(), value);
    }
    params_from_map(&map)
}

/// Reads a scene file of at most [`MAX_SCENE_BYTES`] (checked before parsing, reading no
/// more than that: `/dev/zero` is refused at once).
fn read_limited(p: &Path) -> Result<String> {
    use std::io::Read;
    let io = |source| Error::Io {
        path: p.to_path_buf(),
        source,
    };
    let mut bytes = Vec::new();
    std::fs::File::open(p)
        .map_err(io)?
        .take(MAX_SCENE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_SCENE_BYTES {
        return Err(Error::Scene {
            path: p.display().to_string(),
            message: format!(
                "larger than {} kB; scene files are a few kB (use grids, not long lists)",
                MAX_SCENE_BYTES >> 10
            ),
        });
    }
    String::from_utf8(bytes).map_err(|_| Error::Scene {
        path: p.display().to_string(),
        message: "not UTF-8 text".into(),
    })
}

impl Scene {
    /// Reads the scene file at `path` (or the embedded default for `None`), applies the
    /// `--set` overrides and validates it.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Scene> {
        let (origin, text) = match path {
            Some(p) => (p.display().to_string(), read_limited(p)?),
            None => ("<default scene>".to_string(), DEFAULT_SCENE.to_string()),
        };
        Scene::from_text(&origin, &text, overrides)
    }

    /// Parses and validates scene text; `origin` names it in errors.
    pub fn from_text(origin: &str, text: &str, overrides: &[String]) -> Result<Scene> {
        validate::validate(parse(origin, text, overrides)?, origin)
    }
}

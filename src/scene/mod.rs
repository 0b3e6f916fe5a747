//! Scenes: one TOML file describes one figure. `load` reads, overrides and validates a scene
//! once; inner code only sees the checked [`Scene`].

mod file;
mod resolved;
mod validate;

pub use file::{apply_override, parse, Image, SceneFile};
pub use resolved::resolved_toml;
pub use validate::check_model;

use crate::engine::{Backend, Precision};
use crate::error::{Error, Result};
use crate::model::{Params, Variant};
use crate::plots::Plot;
use std::path::Path;

/// The embedded default scene (`scenes/default.toml`), rendered by `render` with no argument.
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/default.toml");

/// A validated scene: every value checked against its allowed range.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Figure title.
    pub title: String,
    /// Output file stem.
    pub output: String,
    /// Magnet model.
    pub model: Variant,
    /// Sweep backend.
    pub backend: Backend,
    /// GPU precision.
    pub precision: Precision,
    /// All SI parameters (defaults plus overrides).
    pub params: Params,
    /// Image size.
    pub image: Image,
    /// What to draw (validated).
    pub plot: Plot,
}

impl Scene {
    /// Reads the scene file at `path` (or the embedded default for `None`), applies the
    /// `--set` overrides and validates it.
    pub fn load(path: Option<&Path>, overrides: &[String]) -> Result<Scene> {
        let (origin, text) = match path {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|source| Error::Io {
                    path: p.to_path_buf(),
                    source,
                })?;
                (p.display().to_string(), text)
            }
            None => ("<default scene>".to_string(), DEFAULT_SCENE.to_string()),
        };
        Scene::from_text(&origin, &text, overrides)
    }

    /// Parses and validates scene text; `origin` names it in errors.
    pub fn from_text(origin: &str, text: &str, overrides: &[String]) -> Result<Scene> {
        validate::validate(parse(origin, text, overrides)?)
    }
}

//! The two bundled maglev models by magnet model (`models/maglev_linearized.toml`,
//! `models/maglev_full.toml`, docs/maglev.md), as maglev scenes name them, and why a maglev
//! integration stopped early.

use super::{bundled, Model};

/// Which magnet model a maglev scene uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// The seed paper's eq. 7: magnet force linearised at (i0, c0), cubic spring only.
    #[default]
    Linearized,
    /// Inverse-square magnet, unipolar current clamp at 0, rail-contact event (MODEL.md §2.6).
    Full,
}

impl Variant {
    /// Name as written in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Linearized => "linearized",
            Variant::Full => "full",
        }
    }

    /// The bundled model file of this magnet model, compiled once per process
    /// (`models/maglev_linearized.toml`, `models/maglev_full.toml`).
    pub fn model(self) -> &'static Model {
        self.slot()
    }

    /// [`Variant::model`] as a shared handle (what a sweep holds).
    pub fn shared(self) -> std::sync::Arc<Model> {
        self.slot().clone()
    }

    fn slot(self) -> &'static std::sync::Arc<Model> {
        static MODELS: [std::sync::OnceLock<std::sync::Arc<Model>>; 2] =
            [std::sync::OnceLock::new(), std::sync::OnceLock::new()];
        let (slot, name) = match self {
            Variant::Linearized => (&MODELS[0], "maglev_linearized"),
            Variant::Full => (&MODELS[1], "maglev_full"),
        };
        slot.get_or_init(|| {
            std::sync::Arc::new(bundled(name).expect("bundled maglev models compile"))
        })
    }
}

/// Why an integration stopped early.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stop {
    /// A state became non-finite or a bounded state exceeded the model's divergence bound.
    Diverged,
    /// Full model: the air gap closed (gap <= contact margin).
    Contact,
}

impl std::fmt::Display for Stop {
    /// "diverged" or "touched the rail", for sentences like "the trajectory diverged at ...".
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stop::Diverged => "diverged",
            Stop::Contact => "touched the rail",
        })
    }
}

//! The library's one error type. Every variant carries the values that explain it and its
//! message says what to change; the CLI maps user errors to exit code 2.

use std::path::PathBuf;

/// Everything that can go wrong in maglev-bif.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A value outside its allowed range.
    #[error("{field} = {value} is out of range ({allowed})")]
    OutOfRange {
        /// Dotted path of the field, e.g. `params.kp` or `plot.steps`.
        field: String,
        /// The rejected value as written.
        value: String,
        /// The allowed range or set.
        allowed: String,
    },
    /// A parameter name that the model does not have.
    #[error("unknown parameter '{name}'; known parameters: {known}")]
    UnknownParam {
        /// The name given.
        name: String,
        /// Comma-separated valid names.
        known: String,
    },
    /// A field that is invalid for a reason other than its range.
    #[error("{field}: {message}")]
    Invalid {
        /// Dotted path of the field.
        field: String,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A scene file that does not parse or has unknown fields.
    #[error("{path}: {message}")]
    Scene {
        /// The scene file (or `<default scene>`).
        path: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// No GPU adapter could be opened.
    #[error("no GPU adapter found{detail}; install mesa-vulkan-drivers (software Vulkan) or pass --backend cpu")]
    NoAdapter {
        /// Extra detail (adapter filter, backend error), starting with "; " when present.
        detail: String,
    },
    /// The adapter lacks a feature the run needs.
    #[error("{0}")]
    Unsupported(String),
    /// A WGSL shader or pipeline failed validation.
    #[error("shader {file}: {message}")]
    Shader {
        /// The shader file under `shaders/`.
        file: String,
        /// wgpu's validation message.
        message: String,
    },
    /// A GPU operation failed at run time (device lost, out of memory, mapping failed).
    #[error("GPU error: {0}")]
    Gpu(String),
    /// A trajectory that a figure needs diverged or hit the rail.
    #[error("the trajectory {what} at t = {t:.6} s; {hint}")]
    Trajectory {
        /// "diverged" or "touched the rail".
        what: String,
        /// Time of the event, s.
        t: f64,
        /// What to change.
        hint: String,
    },
    /// An iterative method (harmonic balance Newton, continuation) did not converge.
    #[error("{what} did not converge at Omega = {omega}; {hint}")]
    NoConvergence {
        /// The method and what it was solving.
        what: String,
        /// Normalised forcing frequency where it failed.
        omega: f64,
        /// What to change.
        hint: String,
    },
    /// The adaptive integrator could not go on: its step size underflowed or it spent its
    /// step budget.
    #[error("the integration failed at t = {t} (normalised time): {reason}")]
    IntegrationFailed {
        /// Time reached, normalised.
        t: f64,
        /// What happened and what to change.
        reason: String,
    },
    /// The figure's SVG could not be rasterised or converted to PDF (a bug in the renderer,
    /// not in the input).
    #[error("rendering the figure failed: {0}; please report this with the scene")]
    Render(String),
    /// The run was interrupted (Ctrl-C); no output was written.
    #[error("interrupted; no output written")]
    Interrupted,
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Error {
        Error::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error with the allowed range of an `OutOfRange` reworded by `f` (other
    /// variants unchanged), e.g. to add a limit that only one backend has.
    pub fn map_allowed(self, f: impl FnOnce(String) -> String) -> Error {
        match self {
            Error::OutOfRange {
                field,
                value,
                allowed,
            } => Error::OutOfRange {
                field,
                value,
                allowed: f(allowed),
            },
            e => e,
        }
    }

    /// Process exit code: 2 for input the user can fix (scene, flags, files), 130 for an
    /// interruption, 1 for environment or GPU failures.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Interrupted => 130,
            Error::NoAdapter { .. } | Error::Shader { .. } | Error::Gpu(_) | Error::Render(_) => 1,
            _ => 2,
        }
    }
}

/// Result with the library's error type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

//! Progress reporting and cancellation for long sweeps.

use crate::error::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// How a sweep reports progress and learns that it should stop.
#[derive(Debug, Clone, Default)]
pub struct Progress {
    /// Draw a progress bar on stderr (only when stderr is a terminal).
    pub visible: bool,
    /// Set (e.g. by a Ctrl-C handler) to stop the run with [`Error::Interrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
}

impl Progress {
    /// No bar, no cancellation.
    pub fn hidden() -> Progress {
        Progress::default()
    }

    /// A bar over `total` instance-steps, hidden unless visible and stderr is a terminal.
    pub fn bar(&self, total: u64, label: &str) -> ProgressBar {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        if self.visible && std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{msg} [{bar:40}] {percent:>3}% {human_pos}/{human_len} steps, eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            bar.set_style(style);
            bar.set_message(label.to_string());
        }
        bar
    }

    /// Whether cancellation was requested.
    pub fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// `Err(Interrupted)` once cancellation was requested.
    pub fn check(&self) -> Result<()> {
        if self.cancelled() {
            Err(Error::Interrupted)
        } else {
            Ok(())
        }
    }
}

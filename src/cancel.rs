//! Cancellation between phases: a run checks its cancel flag (set by SIGINT or SIGTERM, see
//! `cli`) at every phase boundary (each scene, after the sweep, after drawing, after encoding,
//! before each file write and before the commit) and stops with [`Error::Interrupted`].
//!
//! Test support: with the environment variable `MAGLEV_BIF_TEST_PAUSE=<phase>` the run prints
//! `maglev-bif: paused at <phase>` on stderr when it reaches that checkpoint and waits (up to
//! 60 s) for its cancel flag, so that tests can signal it at a known phase without timing
//! assumptions. Phases: `scene`, `sweep`, `drawing`, `encoding`, `write`, `commit`.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The environment variable of the test-only pause.
pub const TEST_PAUSE_ENV: &str = "MAGLEV_BIF_TEST_PAUSE";

/// `Err(Interrupted)` once `cancel` is set; `phase` names the boundary (see the module doc for
/// the test-only pause).
pub fn checkpoint(cancel: &AtomicBool, phase: &str) -> Result<()> {
    if std::env::var_os(TEST_PAUSE_ENV).is_some_and(|p| p == phase) {
        eprintln!("maglev-bif: paused at {phase}");
        let start = Instant::now();
        while !cancel.load(Ordering::SeqCst) && start.elapsed() < Duration::from_secs(60) {
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    match cancel.load(Ordering::SeqCst) {
        true => Err(Error::Interrupted),
        false => Ok(()),
    }
}

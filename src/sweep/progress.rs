//! Progress reporting and cancellation for long sweeps: a bar on a terminal, one line every
//! few seconds in a log (stderr redirected, as under a batch scheduler).

use crate::error::{Error, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Seconds between two progress lines in a log, unless [`set_log_interval`] changes it.
pub const DEFAULT_LOG_INTERVAL: f64 = 10.0;

/// The log interval in milliseconds (one setting per process, like a log level).
static LOG_INTERVAL_MS: AtomicU64 = AtomicU64::new((DEFAULT_LOG_INTERVAL * 1e3) as u64);

/// The threads writing progress lines, joined by [`finish_logs`].
static LOGGERS: Mutex<Vec<JoinHandle<()>>> = Mutex::new(Vec::new());

/// Set by [`finish_logs`]: the sweeps are over, finished or not.
static SWEEPS_OVER: AtomicBool = AtomicBool::new(false);

/// Sets the seconds between two progress lines when stderr is not a terminal
/// (`--progress-interval`; at least 1 ms).
pub fn set_log_interval(seconds: f64) {
    LOG_INTERVAL_MS.store((seconds * 1e3).max(1.0) as u64, Ordering::Relaxed);
}

/// Waits until every progress log has written its last line (each ends within a fraction of
/// a second of its sweep), so that the summary comes before what the caller prints next.
pub fn finish_logs() {
    let handles: Vec<JoinHandle<()>> =
        std::mem::take(&mut *LOGGERS.lock().unwrap_or_else(|e| e.into_inner()));
    for h in handles {
        let _ = h.join();
    }
}

/// How a sweep reports progress and learns that it should stop.
#[derive(Debug, Clone, Default)]
pub struct Progress {
    /// Report progress on stderr: a bar on a terminal, otherwise a line every log interval
    /// (percent, instance-steps/s, ETA) and a summary line at the end.
    pub visible: bool,
    /// Set (e.g. by a Ctrl-C handler) to stop the run with [`Error::Interrupted`].
    pub cancel: Option<Arc<AtomicBool>>,
}

impl Progress {
    /// No bar, no cancellation.
    pub fn hidden() -> Progress {
        Progress::default()
    }

    /// A bar over `total` instance-steps named `label`: drawn when visible and stderr is a
    /// terminal, logged as lines when visible and stderr is not one, hidden otherwise.
    pub fn bar(&self, total: u64, label: &str) -> ProgressBar {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        if !self.visible {
            return bar;
        }
        if std::io::stderr().is_terminal() {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            let style = ProgressStyle::with_template(
                "{msg} [{bar:40}] {percent:>3}% {human_pos}/{human_len} steps, eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            bar.set_style(style);
            bar.set_message(label.to_string());
        } else {
            let interval = Duration::from_millis(LOG_INTERVAL_MS.load(Ordering::Relaxed));
            let (bar, label) = (bar.clone(), label.to_string());
            let handle = std::thread::spawn(move || log_lines(bar, &label, interval));
            LOGGERS
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(handle);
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

/// Writes a [`progress_line`] every `interval` while `bar` runs, then its [`summary_line`]
/// when it finishes, or where it stopped when [`finish_logs`] ends it unfinished.
fn log_lines(bar: ProgressBar, label: &str, interval: Duration) {
    let start = Instant::now();
    let mut next = start + interval;
    let poll = Duration::from_millis(20).min(interval);
    loop {
        std::thread::sleep(poll);
        // Finished first: a finished bar's position is final.
        let finished = bar.is_finished();
        let (pos, total) = (bar.position(), bar.length().unwrap_or(0));
        let elapsed = start.elapsed().as_secs_f64();
        if finished {
            eprintln!("{}", summary_line(label, pos, elapsed));
            return;
        }
        if SWEEPS_OVER.load(Ordering::SeqCst) {
            let pct = 100.0 * pos as f64 / total.max(1) as f64;
            eprintln!("{label}: stopped at {pct:.1}% after {}", duration(elapsed));
            return;
        }
        if Instant::now() >= next {
            eprintln!("{}", progress_line(label, pos, total, elapsed));
            next += interval;
        }
    }
}

/// `label: 42.0% of 3.84e9 instance-steps, 3.1e8 instance-steps/s, ETA 12 s`.
pub fn progress_line(label: &str, done: u64, total: u64, elapsed: f64) -> String {
    let pct = 100.0 * done as f64 / total.max(1) as f64;
    let rate = done as f64 / elapsed.max(1e-9);
    let eta = match rate > 0.0 {
        true => duration(total.saturating_sub(done) as f64 / rate),
        false => "unknown".into(),
    };
    format!(
        "{label}: {pct:.1}% of {} instance-steps, {} instance-steps/s, ETA {eta}",
        sci(total as f64),
        sci(rate)
    )
}

/// `label: done, 3.84e9 instance-steps in 12.3 s, 3.1e8 instance-steps/s`.
pub fn summary_line(label: &str, done: u64, elapsed: f64) -> String {
    format!(
        "{label}: done, {} instance-steps in {}, {} instance-steps/s",
        sci(done as f64),
        duration(elapsed),
        sci(done as f64 / elapsed.max(1e-9))
    )
}

/// `v` with three significant digits in e-notation (`3.84e9`).
fn sci(v: f64) -> String {
    let s = format!("{v:.2e}");
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
        None => s,
    }
}

/// Seconds as `12.3 s`, `4 min 05 s` or `2 h 07 min`.
pub fn duration(s: f64) -> String {
    match s {
        s if s < 60.0 => format!("{s:.1} s"),
        s if s < 3600.0 => format!("{} min {:02} s", (s / 60.0) as u64, (s % 60.0) as u64),
        s => format!(
            "{} h {:02} min",
            (s / 3600.0) as u64,
            ((s % 3600.0) / 60.0) as u64
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the lines written out by hand for round numbers.
    #[test]
    fn log_lines_read_as_percent_rate_and_eta() {
        assert_eq!(
            progress_line("gpu", 1_000_000, 4_000_000, 2.0),
            "gpu: 25.0% of 4e6 instance-steps, 5e5 instance-steps/s, ETA 6.0 s"
        );
        assert_eq!(
            summary_line("cpu", 3_840_000_000, 128.0),
            "cpu: done, 3.84e9 instance-steps in 2 min 08 s, 3e7 instance-steps/s"
        );
        assert_eq!(duration(7300.0), "2 h 01 min");
        assert!(progress_line("cpu", 0, 10, 1.0).ends_with("ETA unknown"));
    }
}

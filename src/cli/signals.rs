//! SIGINT (Ctrl-C) and SIGTERM: the first asks the run to stop at its next checkpoint
//! ([`crate::cancel`]), so that nothing new is written; a second quits at once after removing
//! the temp files of a write in progress (and restoring what it had moved aside). Either way
//! the exit code is 128 + the first signal's number: 130 for SIGINT, 143 for SIGTERM.

use signal_hook::consts::{SIGINT, SIGTERM};
use signal_hook::iterator::Signals;
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, OnceLock};

/// The first signal received (0: none yet).
static FIRST: AtomicI32 = AtomicI32::new(0);

/// Installs the handler once per process and returns the cancel flag it sets.
pub fn cancel_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = flag.clone();
        // Without a handler (e.g. signals unavailable) the default action still ends the
        // process, and nothing is on disk outside a commit.
        if let Ok(mut signals) = Signals::new([SIGINT, SIGTERM]) {
            std::thread::spawn(move || {
                for sig in signals.forever() {
                    if FIRST
                        .compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst)
                        .is_ok()
                    {
                        set.store(true, Ordering::SeqCst);
                        eprintln!(
                            "interrupting (again to quit at once); no new output will be written"
                        );
                    } else {
                        crate::output::abandon_pending();
                        std::process::exit(exit_code());
                    }
                }
            });
        }
        flag
    })
    .clone()
}

/// Exit code of an interrupted run: 128 + the first signal's number (130 when none was
/// recorded, e.g. a flag set by a caller).
pub fn exit_code() -> i32 {
    match FIRST.load(Ordering::SeqCst) {
        0 => 130,
        sig => 128 + sig,
    }
}

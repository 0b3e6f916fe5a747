//! The `maglev-bif` binary: parse the command line, run, print errors as one line.

use clap::Parser;

fn main() {
    quiet_mesa_runtime_dir();
    let cli = maglev_bif::cli::Cli::parse();
    let result = maglev_bif::cli::run(cli);
    report_peak_memory();
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(maglev_bif::cli::exit_code(&e));
    }
}

/// Test support: with `MAGLEV_BIF_TEST_PEAK_MEMORY` set, prints this process's peak resident
/// memory (`VmHWM` of `/proc/self/status`, Linux) on stderr before exiting, so that tests can
/// check that oversized input is refused before it is allocated. (The parent's wait4 would
/// include the memory of the test process that spawned it.)
fn report_peak_memory() {
    if std::env::var_os("MAGLEV_BIF_TEST_PEAK_MEMORY").is_none() {
        return;
    }
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    if let Some(line) = status.lines().find(|l| l.starts_with("VmHWM:")) {
        eprintln!("maglev-bif: {line}");
    }
}

/// Mesa's Vulkan drivers print "XDG_RUNTIME_DIR is invalid" at every start when the variable
/// is unset (headless machines, CI): point it at a private 0700 folder in that case.
fn quiet_mesa_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let dir = std::env::temp_dir().join("maglev-bif-runtime");
    if std::fs::create_dir_all(&dir).is_ok() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        std::env::set_var("XDG_RUNTIME_DIR", &dir);
    }
}

//! The `maglev-bif` binary: parse the command line, run, print errors as one line.

use clap::Parser;

fn main() {
    quiet_mesa_runtime_dir();
    let cli = maglev_bif::cli::Cli::parse();
    if let Err(e) = maglev_bif::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(maglev_bif::cli::exit_code(&e));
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

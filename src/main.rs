//! The `maglev-bif` binary: parse the command line, run, print errors as one line.

use clap::Parser;

fn main() {
    let cli = maglev_bif::cli::Cli::parse();
    if let Err(e) = maglev_bif::cli::run(cli) {
        eprintln!("error: {e}");
        std::process::exit(e.exit_code());
    }
}

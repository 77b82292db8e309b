//! The `shaker` binary: argument parsing only; everything else is in the library.

use clap::Parser;

fn main() {
    let cli = shaker::cli::Cli::parse();
    if let Err(e) = shaker::cli::run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

//! The `shaker` binary: argument parsing only; everything else is in the library.

use clap::Parser;

fn main() {
    // A closed stdout pipe (`shaker config show F | head -1`) ends the process quietly, as it
    // does other Unix tools: the default SIGPIPE action instead of Rust's ignored SIGPIPE, which
    // turns the next `println!` into a panic ("failed printing to stdout: Broken pipe").
    // SAFETY: called first, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = shaker::cli::Cli::parse();
    if let Err(e) = shaker::cli::run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

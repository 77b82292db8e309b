//! Subcommands of the `shaker` binary: one file each, holding its clap arguments and its
//! `run` function, which calls into the library.

mod bench;
mod config;
mod inspect;

use clap::{Parser, Subcommand};

/// shaker: vibrated granular cylinder simulations (LAMMPS, LIGGGHTS, native DEM), series,
/// spectra and Langevin fits after Plati & Puglisi.
#[derive(Debug, Parser)]
#[command(name = "shaker", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Check or show a workflow file.
    #[command(subcommand)]
    Config(config::ConfigCmd),
    /// List the groups, datasets and attributes of an HDF5 file.
    Inspect(inspect::Args),
    /// Benchmarks (`bench dem`: native DEM against LAMMPS).
    #[command(subcommand)]
    Bench(bench::BenchCmd),
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Config(c) => config::run(c),
        Command::Inspect(a) => inspect::run(a),
        Command::Bench(c) => bench::run(c),
    }
}

//! Subcommands of the `shaker` binary: one file each, holding its clap arguments and its
//! `run` function, which calls into the library.

mod config;
mod inspect;
mod spectra;
mod simulate;
mod fit;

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
    /// Welch PSD and MSD of Theta of /series/NAME, written into the same file.
    Spectra(spectra::Args),
    /// Exact simulation of a Langevin model (ou, two-ou, tracer3, itinerant, baldovin).
    Simulate(simulate::Args),
    /// Fit a Langevin model to the spectrum of /series/NAME; writes /fits/NAME/MODEL.
    Fit(fit::Args),
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Config(c) => config::run(c),
        Command::Inspect(a) => inspect::run(a),
        Command::Spectra(a) => spectra::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Fit(a) => fit::run(a),
    }
}

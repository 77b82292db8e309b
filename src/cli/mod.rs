//! Subcommands of the `shaker` binary: one file each, holding its clap arguments and its
//! `run` function, which calls into the library.

mod bench;
mod config;
mod engine;
mod inspect;
mod make;
mod run;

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
    /// Build the targets of a workflow (deck, run, spectra, fit, report) that are out of date.
    Make(make::Args),
    /// Table of points x stages: done, stale, running, interrupted, failed, missing.
    Status(make::StatusArgs),
    /// Remove the outputs of a stage and everything downstream.
    Clean(make::CleanArgs),
    /// Run the engine for the points of a workflow.
    Run(run::Args),
    /// Build the patched LAMMPS, or audit an engine's contact physics.
    #[command(subcommand)]
    Engine(engine::EngineCmd),
    /// Benchmarks (`bench dem`: native DEM against LAMMPS).
    #[command(subcommand)]
    Bench(bench::BenchCmd),
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Config(c) => config::run(c),
        Command::Inspect(a) => inspect::run(a),
        Command::Make(a) => make::run(a),
        Command::Status(a) => make::status(a),
        Command::Clean(a) => make::clean(a),
        Command::Run(a) => run::run(a),
        Command::Engine(c) => engine::run(c),
        Command::Bench(c) => bench::run(c),
    }
}

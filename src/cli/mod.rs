//! Subcommands of the `shaker` binary: one file each, holding its clap arguments and its
//! `run` function, which calls into the library.

mod bed;
mod bench;
mod config;
mod deck;
mod engine;
mod fit;
mod inspect;
mod make;
mod model;
mod observables;
mod report;
mod run;
mod series;
mod simulate;
mod spectra;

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
    /// Welch PSD and MSD of Theta of /series/NAME, written into the same file.
    Spectra(spectra::Args),
    /// Write the LAMMPS deck of one sweep point.
    Deck(deck::Args),
    /// Settle one point's grains into a bed that runs start from (`[run] initial_bed`).
    Bed(bed::Args),
    /// Omega(t) and Omega_I(t) from LAMMPS/LIGGGHTS dumps into an HDF5 series file.
    Series(series::Args),
    /// Build the patched LAMMPS, or audit an engine's contact physics.
    #[command(subcommand)]
    Engine(engine::EngineCmd),
    /// Exact simulation of a Langevin model (ou, two-ou, tracer3, itinerant, baldovin).
    Simulate(simulate::Args),
    /// Spectrum or MSD of a Langevin model from given parameters (the paper's Fig. 6 tool).
    #[command(subcommand)]
    Model(model::ModelCmd),
    /// Fit a Langevin model to the spectrum of /series/NAME; writes /fits/NAME/MODEL.
    Fit(fit::Args),
    /// Benchmarks (`bench dem`: native DEM against LAMMPS).
    #[command(subcommand)]
    Bench(bench::BenchCmd),
    /// HTML/Markdown report of a built workflow, or (`--validate`) LAMMPS against native DEM.
    Report(report::Args),
    /// Bulk observables of every finished run with batch-means errors (convergence studies).
    Observables(observables::Args),
}

/// A count argument that must be at least 1 (`--log-bins`).
pub(crate) fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        Ok(n) => Err(format!("{n}: at least 1 is needed")),
        Err(e) => Err(format!("`{s}`: {e}")),
    }
}

/// A finite number argument (refuses `nan`, `inf`).
pub(crate) fn finite(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(format!("`{s}`: {x} is not a finite number")),
        Err(e) => Err(format!("`{s}`: {e}")),
    }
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
        Command::Spectra(a) => spectra::run(a),
        Command::Deck(a) => deck::run(a),
        Command::Bed(a) => bed::run(a),
        Command::Series(a) => series::run(a),
        Command::Engine(c) => engine::run(c),
        Command::Simulate(a) => simulate::run(a),
        Command::Model(c) => model::run(c),
        Command::Fit(a) => fit::run(a),
        Command::Bench(c) => bench::run(c),
        Command::Report(a) => report::run(a),
        Command::Observables(a) => observables::run(a),
    }
}

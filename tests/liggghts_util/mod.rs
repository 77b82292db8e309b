//! Helpers of the LIGGGHTS tests: a small system, workflows from TOML text, running the engine.
#![allow(dead_code)]

use shaker::config::{LoadedWorkflow, Point};
use shaker::engine::{liggghts::Liggghts, Engine, RunOptions, RunOutput};
use std::path::Path;

#[path = "../fixture/mod.rs"]
pub mod fixture;
pub use fixture::workflow;

/// The small system (tests/fixture) on LIGGGHTS, with LIGGGHTS's own restitution law.
pub const BASE: &str =
    fixture::small_system!("liggghts", "[system.grains]\ndamping = \"restitution\"\n");

/// Run the LIGGGHTS engine on `point` in `dir` with `segments` per circle.
pub fn run(
    w: &LoadedWorkflow,
    point: &Point,
    dir: &Path,
    segments: u32,
) -> anyhow::Result<RunOutput> {
    run_with(w, point, dir, segments, false)
}

/// Run the LIGGGHTS engine, optionally with a text dump beside the binary one.
pub fn run_with(
    w: &LoadedWorkflow,
    point: &Point,
    dir: &Path,
    segments: u32,
    text_dump: bool,
) -> anyhow::Result<RunOutput> {
    let mut e = Liggghts::new(&w.workflow.engines);
    e.deck.segments = segments;
    e.deck.text_dump = text_dump;
    e.run(w, point, dir, &RunOptions::default())
}

/// The `liggghts` binary of the tests (`SHAKER_LIGGGHTS` overrides).
pub fn bin() -> String {
    std::env::var("SHAKER_LIGGGHTS").unwrap_or_else(|_| "liggghts".into())
}

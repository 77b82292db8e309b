//! Helpers of the LIGGGHTS tests: a small system, workflows from TOML text, running the engine.
#![allow(dead_code)]

use shaker::config::{self, LoadedWorkflow, Point};
use shaker::engine::{liggghts::Liggghts, Engine, RunOptions, RunOutput};
use std::path::Path;

/// A small system: 15 mm radius cylinder, raised cone, 150 grains, E = 2e9, dt = 1e-6.
pub const BASE: &str = r#"
[workflow]
name = "t"
workspace = "ws"
[system.container]
radius = 0.015
height = 0.06
cone_apex_height = 0.002
cap_radius = 0.003
orientation = "up"
[system.grains]
damping = "restitution"
[drive]
frequency = 200
gamma = 40.0
[run]
engine = "liggghts"
n_grains = 150
timestep = 1e-6
seed = 7
"#;

/// Parse `text` as a workflow placed in `dir` and return it with its points.
pub fn workflow(dir: &Path, text: &str) -> (LoadedWorkflow, Vec<Point>) {
    let path = dir.join("wf.toml");
    std::fs::write(&path, text).expect("write workflow");
    let w = config::parse(&path, text.to_string()).unwrap_or_else(|e| panic!("{e}"));
    let p = w.points().unwrap_or_else(|e| panic!("{e}"));
    (w, p)
}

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

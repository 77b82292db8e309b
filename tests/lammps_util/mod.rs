//! Helpers of the LAMMPS tests: workflows from TOML text, points, running the engine.
#![allow(dead_code)]

use shaker::config::{self, LoadedWorkflow, Point};
use shaker::engine::{lammps::Lammps, Engine, RunOptions, RunOutput};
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
[drive]
frequency = 200
gamma = 40.0
[run]
engine = "lammps"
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

/// Run the LAMMPS engine on `point` in `dir`.
pub fn run(
    w: &LoadedWorkflow,
    point: &Point,
    dir: &Path,
    resume: bool,
) -> anyhow::Result<RunOutput> {
    let e = Lammps::new(&w.workflow.engines);
    e.run(
        w,
        point,
        dir,
        &RunOptions {
            progress: false,
            resume,
            bar: None,
        },
    )
}

/// Run `lmp` on a deck text in `dir`, returning the log text.
pub fn lmp(dir: &Path, deck: &str) -> String {
    std::fs::write(dir.join("in.test"), deck).expect("write deck");
    let out = std::process::Command::new("lmp")
        .args(["-in", "in.test", "-log", "log.test"])
        .current_dir(dir)
        .output()
        .expect("lmp is installed (apt-get install lammps)");
    let log = std::fs::read_to_string(dir.join("log.test")).unwrap_or_default();
    assert!(out.status.success(), "lmp failed:\n{log}");
    log
}

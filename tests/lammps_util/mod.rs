//! Helpers of the LAMMPS tests: workflows from TOML text, points, running the engine.
#![allow(dead_code)]

use shaker::config::{LoadedWorkflow, Point};
use shaker::engine::{lammps::Lammps, Engine, RunOptions, RunOutput};
use std::path::Path;

#[path = "../fixture/mod.rs"]
pub mod fixture;
pub use fixture::workflow;

/// The small system (tests/fixture) on LAMMPS.
pub const BASE: &str = fixture::small_system!("lammps");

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
    let out = shaker::spawn::command("lmp")
        .args(["-in", "in.test", "-log", "log.test"])
        .current_dir(dir)
        .output()
        .expect("lmp is installed (apt-get install lammps)");
    let log = std::fs::read_to_string(dir.join("log.test")).unwrap_or_default();
    assert!(out.status.success(), "lmp failed:\n{log}");
    log
}

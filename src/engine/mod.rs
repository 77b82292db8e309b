//! Engines: one trait, one implementation per engine (native DEM, LAMMPS, LIGGGHTS). An engine
//! runs one sweep point in its own directory and leaves `series.h5` there (written atomically),
//! holding at least /series/omega and /series/omega_i (and /series/blade with a blade), with
//! provenance naming the engine and its version.

pub mod bed;
pub mod lammps;
pub mod liggghts;
pub mod native;
pub mod patched;
pub mod progress;

use crate::config::{EngineKind, Engines, LoadedWorkflow, Point};
use std::path::{Path, PathBuf};

/// Version of what the engines write into `series.h5` (series names, units, sampling, the
/// dump-to-series conversion of the external engines): part of every run stage's inputs, bumped
/// when that output changes.
pub const OUTPUT_VERSION: &str = "1";

/// File name of an engine's series output inside a point directory.
pub const SERIES_FILE: &str = "series.h5";

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Show a progress bar (only when stderr is a terminal).
    pub progress: bool,
    /// Continue from the newest restart/checkpoint in the directory when there is one.
    pub resume: bool,
    /// A caller's progress line (e.g. `shaker make`'s spinner of the point): the run sets its
    /// message to where it is ([`progress::Tracker`]).
    pub bar: Option<indicatif::ProgressBar>,
}

/// What a finished run left behind.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The series file (`<dir>/series.h5`).
    pub series_file: PathBuf,
    /// Engine name and version as recorded in the provenance.
    pub engine: String,
    pub engine_version: String,
}

/// A simulation engine.
pub trait Engine {
    /// Short name (`native`, `lammps`, `liggghts`).
    fn name(&self) -> &'static str;
    /// Version string of the engine (binary's own for external engines).
    fn version(&self) -> anyhow::Result<String>;
    /// Run `point` of `workflow` in `dir` (created if needed) and write `dir/series.h5`.
    fn run(
        &self,
        workflow: &LoadedWorkflow,
        point: &Point,
        dir: &Path,
        opts: &RunOptions,
    ) -> anyhow::Result<RunOutput>;
}

/// The engine of a kind, configured with the binaries of `[engines]`.
pub fn for_kind(kind: EngineKind, engines: &Engines) -> anyhow::Result<Box<dyn Engine>> {
    match kind {
        EngineKind::Native => Ok(Box::new(native::Native::default())),
        EngineKind::Lammps => Ok(Box::new(lammps::Lammps::new(engines))),
        EngineKind::Liggghts => Ok(Box::new(liggghts::Liggghts::new(engines))),
    }
}

/// What the engine of `point` will refuse before it starts, computed by the very functions the
/// run uses: the step schedule ([`crate::config::Schedule`]) and the insertion capacity (the
/// native lattice of [`native::initial_state`], or the deck's insertion layers of
/// [`crate::deck::lammps::plan`] for LAMMPS and LIGGGHTS). `config check` calls it, so a check
/// that passes is a run that starts.
pub fn preflight(point: &Point) -> anyhow::Result<()> {
    preflight_schedule(point)?;
    preflight_capacity(point)
}

/// [`preflight`] of every point, the capacity computed once per distinct container, grains,
/// blade, N, engine and initial bed (a Gamma sweep shares one).
pub fn preflight_all(points: &[Point]) -> anyhow::Result<()> {
    let mut seen = std::collections::HashSet::new();
    for p in points {
        preflight_schedule(p)?;
        let r = &p.config.run;
        let key = serde_json::to_string(&(&p.config.system, r.n_grains, r.engine, &r.initial_bed))?;
        if seen.insert(key) {
            preflight_capacity(p)?;
        }
    }
    Ok(())
}

fn preflight_schedule(point: &Point) -> anyhow::Result<()> {
    point
        .schedule()
        .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
    Ok(())
}

/// A point's `run.initial_bed` fits its container ([`native::bed_state`]; every engine starts
/// from the same grains, so the native geometry judges them all). Nothing without one.
pub fn check_bed(point: &Point) -> anyhow::Result<()> {
    if let Some(path) = &point.initial_bed {
        native::bed_state(point, &native::dem_params(point)?, path)?;
    }
    Ok(())
}

fn preflight_capacity(point: &Point) -> anyhow::Result<()> {
    match point.config.run.engine {
        EngineKind::Native => {
            // the insertion, or the bed checked by native::bed_state
            let params = native::dem_params(point)?;
            native::initial_state(point, &params)?;
        }
        EngineKind::Lammps | EngineKind::Liggghts => {
            check_bed(point)?;
            crate::deck::lammps::plan(point)?;
        }
    }
    Ok(())
}

//! The LIGGGHTS engine: renders `deck::liggghts` into the point directory and runs `liggghts`
//! through the LAMMPS engine's launcher (stdout piped and followed for progress, never
//! `-screen none`, which segfaults while LIGGGHTS 3.8.0 reads a mesh; `mpirun -np K` for
//! `run.mpi_ranks` > 1), with the same failure detection (exit status, `ERROR:` lines, lost
//! atoms, NaN thermo, a log that ends before the run completed, e.g. a silent abort on a mesh).
//! The fix print file `series.dat` (step, Omega, Omega_I, z_w) becomes `series.h5`:
//! /series/omega, /series/omega_i, /series/wall_z, /series/ke (J), /series/bed_height (m) (and /series/blade with a blade), sampled every `run.output_interval` over
//! the shaken time, t0 the absolute simulated time of the first sample. Every run starts afresh
//! (no restarts).

use super::lammps::{write_shaken_series, Lammps, SeriesColumn};
use super::{Engine, RunOptions, RunOutput, SERIES_FILE};
use crate::config::{Engines, LoadedWorkflow, Point};
use crate::deck::lammps::{plan, Options as LammpsOptions, Plan};
use crate::deck::liggghts::{
    self as deck, Options, BLADE_BIN, DUMP_BIN, DUMP_TXT, MAIN, SERIES, SPIN_TXT,
};
use crate::store::Provenance;
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Stdio;

/// Name of the log file.
pub const LOG: &str = "log.liggghts";

/// The LIGGGHTS engine with its binaries.
#[derive(Debug, Clone)]
pub struct Liggghts {
    /// `liggghts` binary; `SHAKER_LIGGGHTS` overrides `[engines] liggghts`.
    pub bin: String,
    /// `mpirun` binary; `SHAKER_MPIRUN` overrides `[engines] mpirun`.
    pub mpirun: String,
    /// Deck options (mesh resolution, text dump).
    pub deck: Options,
}

impl Liggghts {
    pub fn new(engines: &Engines) -> Self {
        Self {
            bin: std::env::var("SHAKER_LIGGGHTS").unwrap_or_else(|_| engines.liggghts.clone()),
            mpirun: std::env::var("SHAKER_MPIRUN").unwrap_or_else(|_| engines.mpirun.clone()),
            deck: Options::default(),
        }
    }
}

/// The version in the banner `LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled ...)`:
/// everything inside the parentheses after `Version `.
pub fn parse_version(banner: &str) -> Option<String> {
    let line = banner.lines().find(|l| l.starts_with("LIGGGHTS ("))?;
    let inner = line.split_once("(Version ")?.1;
    Some(inner.strip_suffix(')').unwrap_or(inner).trim().to_string())
}

/// Rows (step, Omega, Omega_I, z_w, KE, bed height[, blade omega][, Omega_ring]) of a fix print file, `ncols` values each;
/// a malformed line is an error naming the file and line.
pub fn read_series_dat(path: &Path, ncols: usize) -> Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut rows = vec![];
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = l
            .split_whitespace()
            .map(|w| w.parse::<f64>())
            .collect::<Result<_, _>>()
            .with_context(|| format!("{}:{}: not a number in {l:?}", path.display(), i + 1))?;
        if v.len() != ncols {
            bail!(
                "{}:{}: {} values, {ncols} expected (step Om OmI zw KE hbed [bomega] [OmR])",
                path.display(),
                i + 1,
                v.len()
            );
        }
        rows.push(v);
    }
    Ok(rows)
}

/// Remove the outputs of an earlier run (only the names this engine writes).
fn clear_outputs(dir: &Path) -> Result<()> {
    for name in [
        SERIES,
        DUMP_BIN,
        DUMP_TXT,
        SPIN_TXT,
        BLADE_BIN,
        LOG,
        SERIES_FILE,
    ] {
        let f = dir.join(name);
        if f.exists() {
            std::fs::remove_file(&f).with_context(|| format!("cannot remove {}", f.display()))?;
        }
    }
    Ok(())
}

fn write_series_file(dir: &Path, p: &Plan, prov: &Provenance, n_grains: u64) -> Result<PathBuf> {
    let src = dir.join(SERIES);
    // step Om OmI zw KE hbed [bomega] [OmR]
    let blade = usize::from(p.blade.is_some());
    let ring = usize::from(p.ring.is_some());
    let ncols = 6 + blade + ring;
    let rows = read_series_dat(&src, ncols)?;
    let columns: Vec<SeriesColumn> = [
        ("omega", 1, "rad/s", n_grains),
        ("omega_i", 2, "rad/s", n_grains),
        ("wall_z", 3, "m", 0),
        ("ke", 4, "J", n_grains),
        ("bed_height", 5, "m", n_grains),
        ("blade", 6 * blade, "rad/s", 0),
        ("omega_ring", (6 + blade) * ring, "rad/s", n_grains),
    ]
    .into_iter()
    .filter(|&(_, j, _, _)| j > 0)
    .map(|(name, column, units, n)| SeriesColumn {
        name,
        column,
        units,
        n_grains: n,
        source: format!("liggghts fix print column {column} ({SERIES})"),
    })
    .collect();
    write_shaken_series(dir, &src, p, &rows, &columns, prov)
}

impl Engine for Liggghts {
    fn name(&self) -> &'static str {
        "liggghts"
    }

    /// The version the binary prints at start, e.g.
    /// `LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26-19:42:32 by buildd, git commit unknown`.
    fn version(&self) -> Result<String> {
        let out = crate::spawn::command(&self.bin)
            .args(["-log", "none", "-h"]) // a bare `-h` leaves log.liggghts in the cwd
            .stdin(Stdio::null())
            .output()
            .with_context(|| {
                format!(
                    "cannot run `{} -h` (is LIGGGHTS installed? set [engines] liggghts or SHAKER_LIGGGHTS)",
                    self.bin
                )
            })?;
        parse_version(&String::from_utf8_lossy(&out.stdout))
            .with_context(|| format!("`{} -h` printed no LIGGGHTS version line", self.bin))
    }

    fn run(
        &self,
        workflow: &LoadedWorkflow,
        point: &Point,
        dir: &Path,
        opts: &RunOptions,
    ) -> Result<RunOutput> {
        let version = self.version()?;
        super::check_bed(point)?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let p = plan(point)?;
        clear_outputs(dir)?;
        deck::render(point, &self.deck)?.write_to(dir)?;
        let launcher = Lammps {
            lmp: self.bin.clone(),
            mpirun: self.mpirun.clone(),
            deck: LammpsOptions::default(),
        };
        let ranks = point.config.run.mpi_ranks.max(1);
        // progress follows the thermo lines; fresh runs only (opts.resume has nothing to resume)
        let fresh = RunOptions {
            progress: opts.progress,
            resume: false,
            bar: opts.bar.clone(),
        };
        launcher
            .launch(&p, ranks, dir, MAIN, LOG, &fresh)
            .context("the LIGGGHTS run failed (the launcher is shared with LAMMPS)")?;
        let prov = Provenance::now()
            .with_engine("liggghts", &version)
            .with_seed(point.seed)
            .with_hashes(&workflow.hash(), &point.config_hash());
        let series_file = write_series_file(dir, &p, &prov, point.config.run.n_grains)?;
        Ok(RunOutput {
            series_file,
            engine: "liggghts".into(),
            engine_version: version,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn version_from_banner() {
        let b = "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26-19:42:32 by buildd, git commit unknown)\n\nCommand line options:\n";
        assert_eq!(
            parse_version(b).as_deref(),
            Some(
                "LIGGGHTS-PUBLIC 3.8.0, compiled 2022-01-26-19:42:32 by buildd, git commit unknown"
            )
        );
        assert_eq!(parse_version("LAMMPS (29 Sep 2021)"), None);
    }

    #[test]
    fn series_dat_errors_name_file_and_line() {
        let d = tempfile::tempdir().unwrap();
        let f = d.path().join("s.dat");
        std::fs::write(&f, "# step Om OmI zw\n10 1e-3 2e-3 0\n20 x 1 0\n").unwrap();
        let e = format!("{:#}", read_series_dat(&f, 4).unwrap_err());
        assert!(e.contains("s.dat:3"), "{e}");
        std::fs::write(&f, "# step Om OmI zw\n10 1e-3 2e-3 0\n20 1 0\n").unwrap();
        let e = format!("{:#}", read_series_dat(&f, 4).unwrap_err());
        assert!(e.contains("s.dat:3") && e.contains("3 values"), "{e}");
        std::fs::write(&f, "# step Om OmI zw\n10 1e-3 2e-3 0\n").unwrap();
        assert_eq!(
            read_series_dat(&f, 4).unwrap(),
            vec![vec![10.0, 1e-3, 2e-3, 0.0]]
        );
    }
}

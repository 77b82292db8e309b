//! The LAMMPS engine: renders the deck of a point (`deck::lammps`) into its directory, runs
//! `lmp` (serial, or `mpirun -np K` with `--allow-run-as-root` when root), follows the thermo
//! steps on its screen output for a progress bar, detects failure (non-zero exit, an `ERROR:`
//! line, lost atoms, NaN in thermo) and reports LAMMPS's message with the deck line it failed
//! on. A killed run resumes from its newest `restart.<step>` file as a new output segment.
//! Finally the fix ave/time files of all segments become `series.h5`: /series/omega,
//! /series/omega_i, /series/blade (with a blade) and /series/wall_z, sampled every
//! `run.output_interval` over the shaken time, t0 the absolute simulated time of the first sample.

use super::{Engine, RunOptions, RunOutput, SERIES_FILE};
use crate::config::{Engines, LoadedWorkflow, Point};
use crate::deck::lammps::{self as deck, Options, Plan, MAIN, MODEL, RESUME};
use crate::dump;
use crate::store::{write_series, AtomicFile, Provenance, SeriesMeta};
use anyhow::{bail, Context, Result};
use std::io::{BufRead, BufReader, IsTerminal};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// The LAMMPS engine with its binaries.
#[derive(Debug, Clone)]
pub struct Lammps {
    /// `lmp` binary (name on PATH or path); `SHAKER_LMP` overrides `[engines] lammps`.
    pub lmp: String,
    /// `mpirun` binary; `SHAKER_MPIRUN` overrides `[engines] mpirun`.
    pub mpirun: String,
    /// Deck options (text dumps).
    pub deck: Options,
}

impl Lammps {
    /// The engine of `[engines]`. `lammps = "patched"` marks the deck for the patched build
    /// ([`Options::patched_walls`]) and runs the binary that `shaker engine build --patched`
    /// registered. `SHAKER_MPIRUN=srun` (scheduler jobs) launches ranks with `srun -n K`.
    pub fn new(engines: &Engines) -> Self {
        let lmp = std::env::var("SHAKER_LMP").unwrap_or_else(|_| engines.lammps.clone());
        Self {
            deck: Options {
                patched_walls: lmp == "patched",
                ..Options::default()
            },
            lmp,
            mpirun: std::env::var("SHAKER_MPIRUN").unwrap_or_else(|_| engines.mpirun.clone()),
        }
    }
}

/// Whether this process runs as root (mpirun then needs `--allow-run-as-root`).
fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false)
}

/// Steps of the `restart.<step>` files in `dir`, ascending.
pub fn restart_steps(dir: &Path) -> Vec<u64> {
    let mut v: Vec<u64> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            e.file_name()
                .to_str()?
                .strip_prefix("restart.")?
                .parse()
                .ok()
        })
        .collect();
    v.sort_unstable();
    v
}

/// The restart a resumed run of `total_steps` continues from: the newest `restart.<step>` in
/// `dir` before the run's end, provided an earlier segment wrote its output there.
pub fn resume_step(dir: &Path, total_steps: u64) -> Option<u64> {
    if segments(dir) == 0 {
        return None;
    }
    restart_steps(dir).into_iter().rfind(|&s| s < total_steps)
}

/// Number of output segments already in `dir` (`series.<k>.dat` for k = 0, 1, ...).
fn segments(dir: &Path) -> u32 {
    (0..)
        .find(|k| !dir.join(format!("series.{k}.dat")).exists())
        .unwrap_or(0)
}

/// Remove the outputs of an earlier run (only the names this engine writes).
fn clear_outputs(dir: &Path) -> Result<()> {
    for e in std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        let ours = |prefix: &str, suffix: &str| {
            name.strip_prefix(prefix)
                .and_then(|r| r.strip_suffix(suffix))
                .is_some_and(|mid| !mid.is_empty() && mid.bytes().all(|b| b.is_ascii_digit()))
        };
        if ours("series.", ".dat")
            || ours("dump.", ".bin")
            || ours("dump.", ".txt")
            || ours("spin.", ".txt")
            || ours("restart.", "")
            || ours("log.", ".lammps")
        {
            std::fs::remove_file(e.path())
                .with_context(|| format!("cannot remove {}", e.path().display()))?;
        }
    }
    Ok(())
}

/// The file:line of the deck where `command` (LAMMPS's `Last command:`) appears.
fn deck_line(dir: &Path, command: &str) -> Option<String> {
    let want: Vec<&str> = command
        .split('#')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    for f in [RESUME, MAIN, MODEL] {
        let Ok(text) = std::fs::read_to_string(dir.join(f)) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            let code = line.split('#').next().unwrap_or("");
            let got: Vec<&str> = code.split_whitespace().collect();
            if !got.is_empty()
                && (got == want
                    || (want.len() >= 2 && got.starts_with(&want[..2]) && got.len() == want.len()))
            {
                return Some(format!(
                    "{}:{}: {}",
                    dir.join(f).display(),
                    i + 1,
                    line.trim()
                ));
            }
        }
    }
    None
}

/// Why a finished `lmp` failed, from its exit status and log; `None` when it succeeded.
pub fn diagnose(dir: &Path, log: &Path, status: Option<i32>, screen_tail: &str) -> Option<String> {
    let bytes = std::fs::read(log).unwrap_or_default();
    let info = dump::read_log(&bytes);
    let mut msg = String::new();
    if let Some((line, text)) = info.errors.first() {
        msg.push_str(&format!("{text} ({}:{line})", log.display()));
        let lost = text.contains("Lost atoms");
        if lost {
            msg.push_str("\n  grains left the box: the time step is too large for the contacts, or a wall let them through");
        }
    } else if screen_tail.contains("ERROR") {
        let l = screen_tail
            .lines()
            .find(|l| l.contains("ERROR"))
            .unwrap_or("");
        msg.push_str(l.trim());
    }
    let nan = info
        .sections
        .iter()
        .flat_map(|s| s.rows.iter().map(move |r| (s, r)))
        .find(|(_, r)| r.iter().any(|v| !v.is_finite()));
    if let Some((sec, row)) = nan {
        if msg.is_empty() {
            msg.push_str(&format!(
                "NaN or infinite thermo value at step {} ({}): the dynamics blew up (time step too large?)",
                row.first().copied().unwrap_or(f64::NAN),
                sec.columns.join(" ")
            ));
        }
    }
    if msg.is_empty() && status != Some(0) {
        msg = match status {
            Some(c) => format!("lmp exited with status {c}"),
            None => "lmp was killed by a signal".into(),
        };
        if !screen_tail.trim().is_empty() {
            msg.push_str(&format!("; its last output:\n{screen_tail}"));
        }
    }
    if msg.is_empty() && !info.sections.last().is_some_and(|s| s.complete) {
        msg = format!("the log {} ends before the run completed", log.display());
    }
    if msg.is_empty() {
        return None;
    }
    if let Some(cmd) = &info.last_command {
        match deck_line(dir, cmd) {
            Some(at) => msg.push_str(&format!("\n  at deck line {at}")),
            None => msg.push_str(&format!("\n  last command: {cmd}")),
        }
    }
    Some(msg)
}

impl Lammps {
    /// The binary to run: `patched` resolves to the registered patched build.
    fn binary(&self) -> Result<std::path::PathBuf> {
        super::patched::resolve_lammps_binary(&self.lmp)
    }

    /// The command line that runs `input` in `dir` writing `log`.
    fn command(&self, ranks: u32, input: &str, log: &str) -> Result<Command> {
        let lmp = self.binary()?;
        let mut c;
        if ranks > 1 {
            c = crate::spawn::command(&self.mpirun);
            if is_root() && self.mpirun != "srun" {
                c.arg("--allow-run-as-root");
            }
            c.arg(if self.mpirun == "srun" { "-n" } else { "-np" })
                .arg(ranks.to_string())
                .arg(&lmp);
        } else {
            c = crate::spawn::command(&lmp);
        }
        c.arg("-in").arg(input).arg("-log").arg(log);
        Ok(c)
    }

    /// Run `lmp` on `input` in `dir`, following its thermo output.
    pub(crate) fn launch(
        &self,
        plan: &Plan,
        ranks: u32,
        dir: &Path,
        input: &str,
        log: &str,
        opts: &RunOptions,
    ) -> Result<()> {
        let mut cmd = self.command(ranks, input, log)?;
        cmd.current_dir(dir)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped());
        let mut child = cmd.spawn().with_context(|| {
            format!("cannot start `{}` (set [engines] lammps/mpirun in the workflow, or SHAKER_LMP / SHAKER_MPIRUN)", if ranks > 1 { &self.mpirun } else { &self.lmp })
        })?;
        let bar = (opts.progress && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(plan.total_steps);
            b.set_style(
                indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_prefix(
                dir.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            );
            b
        });
        let mut tracker = super::progress::Tracker::new(
            dir,
            0,
            plan.total_steps,
            plan.dt,
            bar.clone().or_else(|| opts.bar.clone()),
        );
        let stderr = child.stderr.take();
        let err_thread = std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(mut e) = stderr {
                let _ = std::io::Read::read_to_string(&mut e, &mut s);
            }
            s
        });
        let mut tail: std::collections::VecDeque<String> = Default::default();
        if let Some(out) = child.stdout.take() {
            for line in BufReader::new(out).lines().map_while(|l| l.ok()) {
                // a thermo line: numbers only, the step first
                let w: Vec<&str> = line.split_whitespace().collect();
                if w.len() >= 3 && w.iter().all(|t| t.parse::<f64>().is_ok()) {
                    if let Ok(step) = w[0].parse::<u64>() {
                        tracker.update(step);
                        if let Some(b) = &bar {
                            b.set_position(step);
                        }
                    }
                }
                tail.push_back(line);
                if tail.len() > 20 {
                    tail.pop_front();
                }
            }
        }
        let status = child.wait().context("waiting for lmp")?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        tracker.finish();
        let mut screen: String = tail.into_iter().collect::<Vec<_>>().join("\n");
        let err = err_thread.join().unwrap_or_default();
        if !err.trim().is_empty() {
            screen.push('\n');
            screen.push_str(err.trim());
        }
        if let Some(why) = diagnose(dir, &dir.join(log), status.code(), &screen) {
            bail!("LAMMPS failed in {}: {why}", dir.display());
        }
        Ok(())
    }
}

/// The rows of all fix ave/time segments of a run, later segments replacing the steps they
/// repeat. Columns: TimeStep, c_Om, v_OmI, [c_bomega,] v_zw, v_KE, v_hbed[, v_OmR].
pub fn merged_series(dir: &Path, nseg: u32) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let mut columns = vec![];
    let mut rows: Vec<Vec<f64>> = vec![];
    for k in 0..nseg {
        let f = dir.join(format!("series.{k}.dat"));
        let bytes = std::fs::read(&f).with_context(|| format!("cannot read {}", f.display()))?;
        let a = dump::read_ave_time(&bytes);
        if let Some(mut e) = a.error.clone() {
            e.file = Some(f.clone());
            // a killed segment: its complete rows are kept, the next segment continues
            if k + 1 == nseg {
                bail!("{e}");
            }
        }
        if let Some(first) = a.rows.first() {
            rows.retain(|r| r[0] < first[0]);
        }
        if columns.is_empty() {
            columns = a.columns.clone();
        } else if columns != a.columns {
            bail!(
                "{}: columns {:?} differ from the first segment's {:?}",
                f.display(),
                a.columns,
                columns
            );
        }
        rows.extend(a.rows);
    }
    Ok((columns, rows))
}

/// One series of an on-the-fly output file: its name in `/series`, its column, units, the
/// number of grains it averages over, and where it came from.
pub(crate) struct SeriesColumn {
    pub name: &'static str,
    pub column: usize,
    pub units: &'static str,
    pub n_grains: u64,
    pub source: String,
}

/// Write `dir/series.h5` from step-stamped rows (column 0 = step) of an engine's on-the-fly
/// output: only the shaken part (step > settle_steps), whose sample count must be the plan's;
/// dt = output_every * dt, t0 = the first shaken sample's time. `src` names the output in errors.
pub(crate) fn write_shaken_series(
    dir: &Path,
    src: &Path,
    plan: &Plan,
    rows: &[Vec<f64>],
    columns: &[SeriesColumn],
    prov: &Provenance,
) -> Result<PathBuf> {
    let rows: Vec<&Vec<f64>> = rows
        .iter()
        .filter(|r| r[0] > plan.settle_steps as f64)
        .collect();
    let expected = (plan.total_steps - plan.settle_steps) / plan.output_every;
    if rows.len() as u64 != expected {
        bail!(
            "{}: {} samples of the shaken run, {expected} expected",
            src.display(),
            rows.len()
        );
    }
    let dt = plan.output_every as f64 * plan.dt;
    let t0 = rows.first().map(|r| r[0] * plan.dt).unwrap_or(0.0);
    let target = dir.join(SERIES_FILE);
    let out = AtomicFile::create(&target, prov)?;
    for c in columns {
        let v: Vec<f64> = rows.iter().map(|r| r[c.column]).collect();
        let meta = SeriesMeta {
            dt,
            t0,
            units: c.units.into(),
            source: c.source.clone(),
            n_grains: c.n_grains,
        };
        write_series(out.file(), c.name, &v, &meta)
            .with_context(|| format!("writing {}", target.display()))?;
    }
    Ok(out.commit()?)
}

/// Write `dir/series.h5` from the merged fix ave/time rows (shaking part only).
fn write_series_file(
    dir: &Path,
    plan: &Plan,
    nseg: u32,
    prov: &Provenance,
    n_grains: u64,
) -> Result<PathBuf> {
    let (names, rows) = merged_series(dir, nseg)?;
    let columns: Vec<SeriesColumn> = [
        ("omega", "c_Om", "rad/s", n_grains),
        ("omega_i", "v_OmI", "rad/s", n_grains),
        ("blade", "c_bomega", "rad/s", 0),
        ("wall_z", "v_zw", "m", 0),
        ("ke", "v_KE", "J", n_grains),
        ("bed_height", "v_hbed", "m", n_grains),
        ("omega_ring", "v_OmR", "rad/s", n_grains),
    ]
    .into_iter()
    .filter_map(|(name, c, units, n)| {
        let column = names.iter().position(|x| x == c)?;
        let source = format!("lammps fix ave/time {c} (series.*.dat)");
        Some(SeriesColumn {
            name,
            column,
            units,
            n_grains: n,
            source,
        })
    })
    .collect();
    write_shaken_series(dir, dir, plan, &rows, &columns, prov)
}

impl Engine for Lammps {
    fn name(&self) -> &'static str {
        "lammps"
    }

    /// The version `lmp -h` prints, e.g. `29 Sep 2021 - Update 2`.
    fn version(&self) -> Result<String> {
        let out = crate::spawn::command(self.binary()?)
            .arg("-h")
            .stdin(Stdio::null())
            .output()
            .with_context(|| {
                format!(
                    "cannot run `{} -h` (is LAMMPS installed? set [engines] lammps or SHAKER_LMP)",
                    self.lmp
                )
            })?;
        let text = String::from_utf8_lossy(&out.stdout);
        text.lines()
            .find_map(|l| {
                l.split_once("Parallel Simulator - ")
                    .map(|(_, v)| v.trim().to_string())
            })
            .with_context(|| format!("`{} -h` printed no LAMMPS version line", self.lmp))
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
        let plan = deck::plan(point)?;
        let ranks = point.config.run.mpi_ranks.max(1);
        if ranks > 1 && self.deck.patched_walls {
            bail!("run.mpi_ranks = {ranks}: the patched LAMMPS build is serial (no MPI); set run.mpi_ranks = 1");
        }
        let restart = if opts.resume {
            resume_step(dir, plan.total_steps)
        } else {
            None
        };
        let nseg = segments(dir);
        let (input, seg) = match restart {
            Some(step) => {
                let text = deck::render_resume(point, step, nseg)?;
                let d = deck::render(point, &self.deck)?;
                d.write_to(dir)?; // in.model as of this configuration
                crate::deck::Deck {
                    files: vec![(RESUME.into(), text)],
                }
                .write_to(dir)?;
                (RESUME, nseg)
            }
            _ => {
                clear_outputs(dir)?;
                deck::render(point, &self.deck)?.write_to(dir)?;
                (MAIN, 0)
            }
        };
        let log = format!("log.{seg}.lammps");
        self.launch(&plan, ranks, dir, input, &log, opts)?;
        let prov = Provenance::now()
            .with_engine("lammps", &version)
            .with_seed(point.seed)
            .with_hashes(&workflow.hash(), &point.config_hash());
        let series_file = write_series_file(dir, &plan, seg + 1, &prov, point.config.run.n_grains)?;
        Ok(RunOutput {
            series_file,
            engine: "lammps".into(),
            engine_version: version,
        })
    }
}

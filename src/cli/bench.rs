//! `shaker bench dem [--json]`: throughput of the native DEM against LAMMPS on the same
//! vibrated bed (N = 2600, Gamma = 40, f = 200 Hz, E = 2e9 Pa, dt = 1e-6 s by default), for
//! 1 and 2 cores, in one invocation.
//!
//! Both engines start from the same settled, shaken state: a LAMMPS data file (`--data`, by
//! default `data_N<N>_shaken` of the trial decks) read into the native engine and given to
//! the LAMMPS deck (`--lammps-dir`, the directory holding `in.vib`, run with `-var init`).
//! The native run uses the configuration of `--workflow` (first point) or the built-in one.
//! Timings on a shared machine are noisy: the numbers are medians of `--repeat` runs.

use crate::config::{self, Point, Workflow};
use crate::dem::{Simulation, State};
use crate::engine::native;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const TRIAL_DIR: &str = "/work/shared/reference/lammps_trial";

#[derive(Debug, clap::Subcommand)]
pub enum BenchCmd {
    /// Native DEM against LAMMPS on the same vibrated bed.
    Dem(DemArgs),
}

#[derive(Debug, clap::Args)]
pub struct DemArgs {
    /// Print one JSON object per case instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Steps timed per run (after 200 warm-up steps for the native engine).
    #[arg(long, default_value_t = 5000)]
    pub steps: u64,
    /// Core counts to run (threads for native, MPI ranks for LAMMPS).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub cores: Vec<usize>,
    /// Timed runs per case; the median is reported.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// LAMMPS data file with the initial state (default: <lammps-dir>/data_N2600_shaken).
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Directory of the LAMMPS deck `in.vib` (and its includes); `none` skips LAMMPS.
    #[arg(long, default_value = TRIAL_DIR)]
    pub lammps_dir: String,
    /// LAMMPS binary.
    #[arg(long, default_value = "lmp")]
    pub lmp: String,
    /// MPI launcher for LAMMPS runs on more than one core.
    #[arg(long, default_value = "mpirun")]
    pub mpirun: String,
    /// Workflow whose first point configures the native run (default: built-in reference).
    #[arg(long)]
    pub workflow: Option<PathBuf>,
    /// Grain counts to run (each needs its data file `data_N<N>_shaken` unless `--data`).
    #[arg(long, value_delimiter = ',')]
    pub n_grains: Vec<u64>,
}

/// One benchmark case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Case {
    pub n_grains: usize,
    pub cores: usize,
    pub steps: u64,
    pub native_steps_per_s: f64,
    pub native_particle_steps_per_s: f64,
    pub native_sim_seconds_per_wall_hour: f64,
    pub native_peak_rss_mb: f64,
    pub lammps_steps_per_s: Option<f64>,
    pub lammps_peak_mb_per_rank: Option<f64>,
    pub ratio: Option<f64>,
    /// Steps per CPU-second (all threads/ranks): less sensitive to other load on the machine.
    pub native_steps_per_cpu_s: f64,
    pub lammps_steps_per_cpu_s: Option<f64>,
    pub cpu_ratio: Option<f64>,
    pub native_profile: String,
}

pub fn run(c: BenchCmd) -> anyhow::Result<()> {
    match c {
        BenchCmd::Dem(a) => dem(a),
    }
}

/// The reference point of issue 7: N = 2600, Gamma = 40, f = 200 Hz, E = 2e9, dt = 1e-6,
/// tsuji damping, friction 0.3, the default container.
fn reference_point() -> Point {
    let mut w = Workflow::default();
    w.run.n_grains = 2600;
    w.run.timestep = Some(1e-6);
    w.run.settle_time = 0.0;
    w.drive.frequency = 200.0;
    w.drive.gamma = config::OneOrMany::One(40.0);
    w.system.grains.young_modulus = 2e9;
    w.system.grains.density = 7800.0;
    Point {
        id: "bench".into(),
        gamma: 40.0,
        params: Default::default(),
        config: w,
        seed: 1,
    }
}

/// Read the Atoms (id type diameter density x y z) and Velocities (id vx vy vz wx wy wz)
/// sections of a LAMMPS `atom_style sphere` data file, keeping type-1 atoms, sorted by id.
pub fn read_lammps_data(path: &Path) -> anyhow::Result<State> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut atoms = std::collections::BTreeMap::new();
    let mut vels = std::collections::BTreeMap::new();
    let mut section = "";
    for (ln, line) in text.lines().enumerate() {
        let t = line.split('#').next().unwrap_or("").trim();
        if t.is_empty() {
            continue;
        }
        if t.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            section = if t.starts_with("Atoms") {
                "atoms"
            } else if t.starts_with("Velocities") {
                "vel"
            } else {
                "other"
            };
            continue;
        }
        if section != "atoms" && section != "vel" {
            continue;
        }
        let f: Vec<f64> = t
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow::anyhow!("{}:{}: {e}", path.display(), ln + 1))?;
        match section {
            "atoms" if f.len() >= 7 && f[1] == 1.0 => {
                atoms.insert(f[0] as u64, [f[2], f[3], f[4], f[5], f[6]]);
            }
            "atoms" if f.len() >= 7 => {}
            "vel" if f.len() >= 7 => {
                vels.insert(f[0] as u64, [f[1], f[2], f[3], f[4], f[5], f[6]]);
            }
            "atoms" | "vel" => bail!(
                "{}:{}: too few columns for atom_style sphere",
                path.display(),
                ln + 1
            ),
            _ => {}
        }
    }
    if atoms.is_empty() {
        bail!("{}: no type-1 atoms in an Atoms section", path.display());
    }
    let mut s = State::default();
    for (id, a) in &atoms {
        let v = vels.get(id).copied().unwrap_or([0.0; 6]);
        s.push(
            [a[2], a[3], a[4]],
            [v[0], v[1], v[2]],
            [v[3], v[4], v[5]],
            a[0] / 2.0,
            a[1],
        );
        let last = s.id.len() - 1;
        s.id[last] = *id;
    }
    Ok(s)
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU time of this process (user + system, all threads) [s], from /proc/self/stat.
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // fields after the parenthesised command name; utime and stime are fields 14 and 15
    let rest = s.rsplit_once(')').map_or("", |r| r.1);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = 100.0; // USER_HZ on Linux
    match (
        f.get(11).and_then(|v| v.parse::<f64>().ok()),
        f.get(12).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(k)) => (u + k) / tick,
        _ => f64::NAN,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn native_case(
    point: &Point,
    state: &State,
    cores: usize,
    steps: u64,
) -> anyhow::Result<(f64, f64, String)> {
    let mut p = native::dem_params(point)?;
    p.threads = cores;
    p.drive.start = 0.0;
    let mut sim = Simulation::new(p, state.clone(), 0.0).map_err(anyhow::Error::msg)?;
    sim.run(200).map_err(anyhow::Error::msg)?;
    sim.counters = Default::default();
    let t = Instant::now();
    let c0 = cpu_seconds();
    sim.run(steps).map_err(anyhow::Error::msg)?;
    let s = steps as f64 / t.elapsed().as_secs_f64();
    let cpu = steps as f64 / (cpu_seconds() - c0);
    let prof = format!(
        "{} pair-list builds; {}",
        sim.nbr.builds,
        sim.counters.report().replace('\n', "; ")
    );
    Ok((s, cpu, prof))
}

/// A scratch directory removed on drop.
struct TmpDir(PathBuf);
impl TmpDir {
    fn new() -> anyhow::Result<Self> {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos());
        let p = std::env::temp_dir().join(format!("shaker-bench-{}-{nanos}", std::process::id()));
        std::fs::create_dir_all(&p).with_context(|| format!("creating {}", p.display()))?;
        Ok(Self(p))
    }
    fn path(&self) -> &Path {
        &self.0
    }
}
impl Drop for TmpDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn lammps_case(
    a: &DemArgs,
    data: &Path,
    point: &Point,
    cores: usize,
) -> anyhow::Result<(f64, f64, Option<f64>)> {
    let deck_dir = Path::new(&a.lammps_dir);
    let tmp = TmpDir::new()?;
    for e in
        std::fs::read_dir(deck_dir).with_context(|| format!("reading {}", deck_dir.display()))?
    {
        let e = e?;
        std::os::unix::fs::symlink(e.path(), tmp.path().join(e.file_name()))?;
    }
    // the deck's `if` parser refuses dots in file names: link the data under a plain name
    let _ = std::fs::remove_file(tmp.path().join("benchdata"));
    std::os::unix::fs::symlink(std::fs::canonicalize(data)?, tmp.path().join("benchdata"))?;
    let c = &point.config;
    let vars = [
        ("init", "benchdata".to_string()),
        ("N", c.run.n_grains.to_string()),
        ("E", format!("{:e}", c.system.grains.young_modulus)),
        ("dt", format!("{:e}", point.derived().timestep)),
        ("tsettle", "0".into()),
        ("nrun", a.steps.to_string()),
        ("Gamma", point.gamma.to_string()),
        ("freq", c.drive.frequency.to_string()),
    ];
    let mut cmd = if cores > 1 {
        let mut m = Command::new(&a.mpirun);
        m.args(["--allow-run-as-root", "-np", &cores.to_string(), &a.lmp]);
        m
    } else {
        Command::new(&a.lmp)
    };
    cmd.current_dir(tmp.path())
        .args(["-in", "in.vib", "-log", "log.bench", "-screen", "none"]);
    for (k, v) in &vars {
        cmd.args(["-var", k, v]);
    }
    let out = cmd.output().with_context(|| format!("running {}", a.lmp))?;
    let log = std::fs::read_to_string(tmp.path().join("log.bench")).unwrap_or_default();
    if !out.status.success() {
        bail!(
            "LAMMPS failed ({}): {}",
            out.status,
            log.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
        );
    }
    let loop_line = log
        .lines()
        .rfind(|l| l.starts_with("Loop time of"))
        .context("no `Loop time` line in the LAMMPS log")?;
    let w: Vec<&str> = loop_line.split_whitespace().collect();
    let secs: f64 = w
        .get(3)
        .and_then(|s| s.parse().ok())
        .context("bad Loop time line")?;
    let mem = log
        .lines()
        .rfind(|l| l.contains("Per MPI rank memory allocation"))
        .and_then(|l| {
            l.split('=')
                .nth(1)?
                .split_whitespace()
                .rev()
                .nth(1)?
                .parse::<f64>()
                .ok()
        });
    let cpu_frac = log
        .lines()
        .rfind(|l| l.contains("% CPU use"))
        .and_then(|l| l.split('%').next()?.trim().parse::<f64>().ok())
        .map_or(f64::NAN, |p| p / 100.0);
    Ok((
        a.steps as f64 / secs,
        a.steps as f64 / (secs * cpu_frac * cores as f64),
        mem,
    ))
}

fn dem(a: DemArgs) -> anyhow::Result<()> {
    let point = match &a.workflow {
        Some(w) => config::load(w)?.points()?.remove(0),
        None => reference_point(),
    };
    let sizes = if a.n_grains.is_empty() {
        vec![point.config.run.n_grains]
    } else {
        a.n_grains.clone()
    };
    let mut cases = Vec::new();
    for n in sizes {
        let mut p = point.clone();
        p.config.run.n_grains = n;
        cases.extend(dem_cases(&a, &p)?);
    }
    if a.json {
        for c in &cases {
            println!("{}", serde_json::to_string(c)?);
        }
    } else {
        print_table(&cases);
    }
    Ok(())
}

fn dem_cases(a: &DemArgs, point: &Point) -> anyhow::Result<Vec<Case>> {
    let point = point.clone();
    let n = point.config.run.n_grains as usize;
    let data = a
        .data
        .clone()
        .unwrap_or_else(|| Path::new(&a.lammps_dir).join(format!("data_N{n}_shaken")));
    let state = read_lammps_data(&data)?;
    if state.len() != n {
        bail!(
            "{}: {} grains, the configuration has {n}",
            data.display(),
            state.len()
        );
    }
    let mut cases = Vec::new();
    for &cores in &a.cores {
        let (mut nat, mut nat_cpu) = (Vec::new(), Vec::new());
        let mut prof = String::new();
        for _ in 0..a.repeat.max(1) {
            let (s, c, p) = native_case(&point, &state, cores, a.steps)?;
            nat.push(s);
            nat_cpu.push(c);
            prof = p;
        }
        let (lmp, lmp_cpu, mem) = if a.lammps_dir == "none" {
            (None, None, None)
        } else {
            let (mut v, mut vc) = (Vec::new(), Vec::new());
            let mut mem = None;
            for _ in 0..a.repeat.max(1) {
                let (s, c, m) = lammps_case(a, &data, &point, cores)?;
                v.push(s);
                vc.push(c);
                mem = m;
            }
            (Some(median(v)), Some(median(vc)), mem)
        };
        let ns = median(nat);
        let nc = median(nat_cpu);
        let dt = point.derived().timestep;
        cases.push(Case {
            n_grains: n,
            cores,
            steps: a.steps,
            native_steps_per_s: ns,
            native_particle_steps_per_s: ns * n as f64,
            native_sim_seconds_per_wall_hour: ns * dt * 3600.0,
            native_peak_rss_mb: peak_rss_mb(),
            lammps_steps_per_s: lmp,
            lammps_peak_mb_per_rank: mem,
            ratio: lmp.map(|l| ns / l),
            native_steps_per_cpu_s: nc,
            lammps_steps_per_cpu_s: lmp_cpu,
            cpu_ratio: lmp_cpu.map(|l| nc / l),
            native_profile: prof,
        });
    }
    Ok(cases)
}

fn print_table(cases: &[Case]) {
    println!(
        "{:>7} {:>5} {:>12} {:>14} {:>12} {:>10} {:>12} {:>8}",
        "N",
        "cores",
        "native st/s",
        "particle-st/s",
        "sim s/wall h",
        "RSS MB",
        "lammps st/s",
        "ratio"
    );
    for c in cases {
        println!(
            "{:>7} {:>5} {:>12.0} {:>14.3e} {:>12.2} {:>10.1} {:>12} {:>8}",
            c.n_grains,
            c.cores,
            c.native_steps_per_s,
            c.native_particle_steps_per_s,
            c.native_sim_seconds_per_wall_hour,
            c.native_peak_rss_mb,
            c.lammps_steps_per_s
                .map_or("-".into(), |v| format!("{v:.0}")),
            c.ratio.map_or("-".into(), |v| format!("{v:.2}"))
        );
        println!(
            "        per CPU-second: native {:.0}, lammps {}, ratio {}",
            c.native_steps_per_cpu_s,
            c.lammps_steps_per_cpu_s
                .map_or("-".into(), |v| format!("{v:.0}")),
            c.cpu_ratio.map_or("-".into(), |v| format!("{v:.2}"))
        );
        println!(
            "        native profile ({} cores): {}",
            c.cores, c.native_profile
        );
    }
}

//! `shaker bench dem [--json]`: throughput of the native DEM against LAMMPS on the same
//! vibrated bed (N = 2600, Gamma = 40, f = 200 Hz, E = 2e9 Pa, dt = 1e-6 s by default), for
//! 1 and 2 cores and N = 500, 2600, 10000, 50000, in one invocation.
//!
//! One configuration (`--workflow`, its first point, or the built-in one) gives every bed
//! (`engine::bed`): the container radius scaled with sqrt(N / 2600) so the bed depth stays
//! that of the paper's bed, a dense packing relaxed and shaken by the native engine (cached
//! under `--cache`), written as a LAMMPS data file; LAMMPS runs the tool's own deck for the
//! point reading that file, the native engine reads the same file: both start from the
//! identical state and run the same steps. The steps per case scale as `--steps` x 2600 / N,
//! so every case costs about the same. Cost per particle-step is printed per N with its ratio
//! to N = 2600 (linear scaling = constant cost). Timings on a shared machine are noisy: the
//! numbers are medians of `--repeat` runs, native and LAMMPS runs alternate and the ratios are
//! medians of the paired runs' ratios; per-CPU-second rates are printed beside them.

use crate::config::{self, Point};
use crate::dem::{Simulation, State};
use crate::engine::bed;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// Steps timed per run at N = 2600; a case of N grains runs steps x 2600 / N (at least 20),
    /// after 200 x 2600 / N warm-up steps for the native engine.
    #[arg(long, default_value_t = 5000)]
    pub steps: u64,
    /// Core counts to run (threads for native, MPI ranks for LAMMPS).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub cores: Vec<usize>,
    /// Timed runs per case; the median is reported.
    #[arg(long, default_value_t = 1)]
    pub repeat: usize,
    /// Skip LAMMPS (native only).
    #[arg(long)]
    pub no_lammps: bool,
    /// LAMMPS binary (a stock build: the deck carries the wall-modulus workaround).
    #[arg(long, default_value = "lmp")]
    pub lmp: String,
    /// MPI launcher for LAMMPS runs on more than one core.
    #[arg(long, default_value = "mpirun")]
    pub mpirun: String,
    /// Workflow whose first point configures the bench (default: built-in reference).
    #[arg(long)]
    pub workflow: Option<PathBuf>,
    /// Grain counts to run.
    #[arg(long, value_delimiter = ',', default_value = "500,2600,10000,50000")]
    pub n_grains: Vec<u64>,
    /// Directory of the cached beds (default: ~/.cache/shaker/bench).
    #[arg(long)]
    pub cache: Option<PathBuf>,
}

/// One benchmark case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Case {
    pub n_grains: usize,
    pub cores: usize,
    pub steps: u64,
    /// The median over the repeats, and beside it the slowest and the fastest repeat (a
    /// machine whose second core comes and goes shows it as a wide range).
    pub native_steps_per_s: f64,
    pub native_steps_per_s_range: [f64; 2],
    pub native_particle_steps_per_s: f64,
    pub native_sim_seconds_per_wall_hour: f64,
    pub native_peak_rss_mb: f64,
    pub lammps_steps_per_s: Option<f64>,
    pub lammps_peak_mb_per_rank: Option<f64>,
    /// Native over LAMMPS steps/s: the median of the ratios of paired runs (each native run is
    /// followed by a LAMMPS run).
    pub ratio: Option<f64>,
    /// Steps per CPU-second (all threads/ranks): less sensitive to other load on the machine.
    pub native_steps_per_cpu_s: f64,
    pub lammps_steps_per_cpu_s: Option<f64>,
    pub cpu_ratio: Option<f64>,
    /// Wall-clock cost per particle-step [ns] and its ratio to the N = 2600 case of the same
    /// engine and core count (1 for linear scaling).
    pub native_ns_per_particle_step: f64,
    pub lammps_ns_per_particle_step: Option<f64>,
    pub native_cost_vs_2600: Option<f64>,
    pub lammps_cost_vs_2600: Option<f64>,
    pub native_profile: String,
    /// With more than one core: this case's native steps/s over those of a one-thread run of
    /// the same bed just before it, the median over the repeats (each multi-thread run is
    /// preceded by its own one-thread run, so that both see the same machine; the medians of
    /// the two cases, minutes apart, also carry the machine's drift in between).
    pub native_vs_one_thread: Option<f64>,
    /// With 2 cores: the summed steps/s of two independent one-thread native runs of the same
    /// bed at the same time (the other way to use two cores: `shaker make -j 2`, one thread per
    /// point), and that sum over the two-thread run's steps/s.
    pub native_two_single_runs_steps_per_s: Option<f64>,
    pub two_single_runs_vs_two_threads: Option<f64>,
    /// The machine's steal time over the case's runs [% of its CPU time] (/proc/stat): time
    /// the host of a virtual machine gave its cores to others, which a team of threads that
    /// waits for its slowest member feels most. None where not readable.
    pub steal_percent: Option<f64>,
}

pub fn run(c: BenchCmd) -> anyhow::Result<()> {
    match c {
        BenchCmd::Dem(a) => dem(a),
    }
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

/// The machine's (steal, total) CPU ticks so far, from the `cpu` line of /proc/stat (user
/// nice system idle iowait irq softirq steal ...).
fn machine_ticks() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/stat").ok()?;
    let line = s.lines().find(|l| l.starts_with("cpu "))?;
    let f: Vec<u64> = line
        .split_whitespace()
        .skip(1)
        .take(8)
        .map(|v| v.parse().ok())
        .collect::<Option<_>>()?;
    (f.len() == 8).then(|| (f[7], f.iter().sum()))
}

/// Steal time between two [`machine_ticks`] readings [% of the CPU time].
fn steal_percent(a: Option<(u64, u64)>, b: Option<(u64, u64)>) -> Option<f64> {
    let ((s0, t0), (s1, t1)) = (a?, b?);
    (t1 > t0).then(|| 100.0 * s1.saturating_sub(s0) as f64 / (t1 - t0) as f64)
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
    warm: u64,
) -> anyhow::Result<(f64, f64, String)> {
    let p = bed::bench_params(point, cores)?;
    let mut sim = Simulation::new(p, state.clone(), 0.0).map_err(anyhow::Error::msg)?;
    sim.run(warm).map_err(anyhow::Error::msg)?;
    sim.counters = Default::default();
    let t = Instant::now();
    let c0 = cpu_seconds();
    sim.run(steps).map_err(anyhow::Error::msg)?;
    let s = steps as f64 / t.elapsed().as_secs_f64();
    let cpu = steps as f64 / (cpu_seconds() - c0);
    let prof = format!(
        "{} pair-list builds, {} inner-list builds; {}",
        sim.nbr.builds,
        sim.nbr.inner_builds,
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

/// Run the bench deck of `point` from `data` on `cores` ranks for `steps` steps; returns
/// steps/s (LAMMPS's `Loop time`), steps per CPU-second and the per-rank memory [MB].
fn lammps_case(
    a: &DemArgs,
    data: &Path,
    point: &Point,
    cores: usize,
    steps: u64,
) -> anyhow::Result<(f64, f64, Option<f64>)> {
    let tmp = TmpDir::new()?;
    let deck = bed::bench_deck(point, "bench.data", steps)?;
    deck.write_to(tmp.path())?;
    std::os::unix::fs::symlink(std::fs::canonicalize(data)?, tmp.path().join("bench.data"))?;
    let mut cmd = if cores > 1 {
        let mut m = crate::spawn::command(&a.mpirun);
        m.args(["--allow-run-as-root", "-np", &cores.to_string(), &a.lmp]);
        m
    } else {
        crate::spawn::command(&a.lmp)
    };
    cmd.current_dir(tmp.path()).args([
        "-in",
        bed::BENCH_MAIN,
        "-log",
        "log.bench",
        "-screen",
        "none",
    ]);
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
        steps as f64 / secs,
        steps as f64 / (secs * cpu_frac * cores as f64),
        mem,
    ))
}

fn dem(a: DemArgs) -> anyhow::Result<()> {
    let base = match &a.workflow {
        Some(w) => config::load(w)?.points()?.remove(0),
        None => bed::builtin_workflow()?.points()?.remove(0),
    };
    let cache = a.cache.clone().unwrap_or_else(bed::default_cache_dir);
    let mut sizes = a.n_grains.clone();
    sizes.sort_unstable();
    sizes.dedup();
    let mut cases = Vec::new();
    for n in sizes {
        cases.extend(dem_cases(&a, &base, n, &cache)?);
    }
    // cost relative to N = 2600 of the same engine and core count
    let reference: Vec<(usize, f64, Option<f64>)> = cases
        .iter()
        .filter(|c| c.n_grains as u64 == bed::REFERENCE_N)
        .map(|c| {
            (
                c.cores,
                c.native_ns_per_particle_step,
                c.lammps_ns_per_particle_step,
            )
        })
        .collect();
    for c in &mut cases {
        if let Some((_, nat, lmp)) = reference.iter().find(|r| r.0 == c.cores) {
            c.native_cost_vs_2600 = Some(c.native_ns_per_particle_step / nat);
            c.lammps_cost_vs_2600 = c.lammps_ns_per_particle_step.zip(*lmp).map(|(x, r)| x / r);
        }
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

/// Steps of a case of `n` grains: `steps` x 2600 / n, at least 20.
fn scaled_steps(steps: u64, n: u64) -> u64 {
    ((steps as f64 * bed::REFERENCE_N as f64 / n.max(1) as f64).round() as u64).max(20)
}

fn dem_cases(a: &DemArgs, base: &Point, n: u64, cache: &Path) -> anyhow::Result<Vec<Case>> {
    let steps = scaled_steps(a.steps, n);
    let warm = scaled_steps(200, n).min(steps);
    let point = bed::scaled_point(base, n, steps)?;
    let threads = a.cores.iter().copied().max().unwrap_or(1);
    let (data, mut state) = bed::prepare(&point, &bed::Prep::default(), cache, threads)?;
    bed::spatial_order(&mut state, bed::bench_params(&point, 1)?.skin);
    let n = n as usize;
    let mut cases = Vec::new();
    for &cores in &a.cores {
        // native and LAMMPS runs alternate, so that both see the same machine (a shared
        // machine's speed drifts over seconds); the ratios are medians of the paired runs
        let (mut nat, mut nat_cpu, mut scaling) = (Vec::new(), Vec::new(), Vec::new());
        let (mut v, mut vc, mut pair, mut pair_cpu) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut mem = None;
        let mut prof = String::new();
        let ticks = machine_ticks();
        for _ in 0..a.repeat.max(1) {
            let one = if cores > 1 {
                Some(native_case(&point, &state, 1, steps, warm)?.0)
            } else {
                None
            };
            let (s, c, p) = native_case(&point, &state, cores, steps, warm)?;
            scaling.extend(one.map(|one| s / one));
            nat.push(s);
            nat_cpu.push(c);
            prof = p;
            if !a.no_lammps {
                let (ls, lc, m) = lammps_case(a, &data, &point, cores, steps)?;
                v.push(ls);
                vc.push(lc);
                pair.push(s / ls);
                pair_cpu.push(c / lc);
                mem = m;
            }
        }
        let (lmp, lmp_cpu, ratio, cpu_ratio) = if a.no_lammps {
            (None, None, None, None)
        } else {
            (
                Some(median(v)),
                Some(median(vc)),
                Some(median(pair)),
                Some(median(pair_cpu)),
            )
        };
        let range = [
            nat.iter().copied().fold(f64::INFINITY, f64::min),
            nat.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ];
        let ns = median(nat);
        let nc = median(nat_cpu);
        let dt = point.derived().timestep;
        let per_ps = |sps: f64| 1e9 / (sps * n as f64);
        cases.push(Case {
            n_grains: n,
            cores,
            steps,
            native_steps_per_s: ns,
            native_steps_per_s_range: range,
            native_particle_steps_per_s: ns * n as f64,
            native_sim_seconds_per_wall_hour: ns * dt * 3600.0,
            native_peak_rss_mb: peak_rss_mb(),
            lammps_steps_per_s: lmp,
            lammps_peak_mb_per_rank: mem,
            ratio,
            native_steps_per_cpu_s: nc,
            lammps_steps_per_cpu_s: lmp_cpu,
            cpu_ratio,
            native_ns_per_particle_step: per_ps(ns),
            lammps_ns_per_particle_step: lmp.map(per_ps),
            native_cost_vs_2600: None,
            lammps_cost_vs_2600: None,
            native_profile: prof,
            native_vs_one_thread: (!scaling.is_empty()).then(|| median(scaling)),
            native_two_single_runs_steps_per_s: None,
            two_single_runs_vs_two_threads: None,
            steal_percent: steal_percent(ticks, machine_ticks()),
        });
    }
    if let Some(c) = cases.iter_mut().find(|c| c.cores == 2) {
        let mut sums = Vec::new();
        for _ in 0..a.repeat.max(1) {
            sums.push(two_single_runs(&point, &state, steps, warm)?);
        }
        let sum = median(sums);
        c.native_two_single_runs_steps_per_s = Some(sum);
        c.two_single_runs_vs_two_threads = Some(sum / c.native_steps_per_s);
    }
    Ok(cases)
}

/// Two one-thread native runs of the same bed at the same time, on two threads of this
/// process: the sum of their steps/s.
fn two_single_runs(point: &Point, state: &State, steps: u64, warm: u64) -> anyhow::Result<f64> {
    let run = || native_case(point, state, 1, steps, warm).map(|r| r.0);
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(run);
        let b = s.spawn(run);
        (a.join(), b.join())
    });
    let join = |r: std::thread::Result<anyhow::Result<f64>>| {
        r.map_err(|_| anyhow::anyhow!("a bench run panicked"))?
    };
    Ok(join(a)? + join(b)?)
}

fn print_table(cases: &[Case]) {
    let opt = |v: Option<f64>, prec: usize| v.map_or("-".into(), |v| format!("{v:.prec$}"));
    println!(
        "{:>7} {:>5} {:>6} {:>12} {:>14} {:>12} {:>10} {:>12} {:>10} {:>8}",
        "N",
        "cores",
        "steps",
        "native st/s",
        "particle-st/s",
        "sim s/wall h",
        "RSS MB",
        "lammps st/s",
        "lammps MB",
        "ratio"
    );
    for c in cases {
        println!(
            "{:>7} {:>5} {:>6} {:>12.0} {:>14.3e} {:>12.2} {:>10.1} {:>12} {:>10} {:>8}",
            c.n_grains,
            c.cores,
            c.steps,
            c.native_steps_per_s,
            c.native_particle_steps_per_s,
            c.native_sim_seconds_per_wall_hour,
            c.native_peak_rss_mb,
            opt(c.lammps_steps_per_s, 0),
            opt(c.lammps_peak_mb_per_rank, 1),
            opt(c.ratio, 2)
        );
        let [lo, hi] = c.native_steps_per_s_range;
        if hi > lo {
            println!("        native repeats: {lo:.0} to {hi:.0} steps/s");
        }
        println!(
            "        per CPU-second: native {:.0}, lammps {}, ratio {}",
            c.native_steps_per_cpu_s,
            opt(c.lammps_steps_per_cpu_s, 0),
            opt(c.cpu_ratio, 2)
        );
        println!(
            "        native profile ({} cores): {}",
            c.cores, c.native_profile
        );
        if let Some(r) = c.native_vs_one_thread {
            println!(
                "        {} threads over one thread, paired runs: {r:.2} (median)",
                c.cores
            );
        }
        if let (Some(sum), Some(r)) = (
            c.native_two_single_runs_steps_per_s,
            c.two_single_runs_vs_two_threads,
        ) {
            println!(
                "        two one-thread runs side by side: {sum:.0} steps/s together, {r:.2} x the two-thread run"
            );
        }
        if let Some(st) = c.steal_percent {
            println!("        steal time during the case: {st:.1} % of the machine's CPU time");
        }
    }
    println!("\nscaling: ns per particle-step (ratio to N = 2600, same engine and cores)");
    println!(
        "{:>7} {:>5} {:>10} {:>8} {:>10} {:>8}",
        "N", "cores", "native", "vs 2600", "lammps", "vs 2600"
    );
    for c in cases {
        println!(
            "{:>7} {:>5} {:>10.1} {:>8} {:>10} {:>8}",
            c.n_grains,
            c.cores,
            c.native_ns_per_particle_step,
            opt(c.native_cost_vs_2600, 2),
            opt(c.lammps_ns_per_particle_step, 1),
            opt(c.lammps_cost_vs_2600, 2)
        );
    }
}

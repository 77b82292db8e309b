//! Bulk observables of every finished run of a workspace, with batch-means errors: the numbers
//! a convergence study compares between settings (`shaker observables WORKFLOW`).
//!
//! For each point whose run is done, from `run/series.h5` (and the series that further files
//! named with `--also` add, e.g. `omega_ring` from `shaker series --ring`), after dropping `warmup` seconds of shaking, the series is cut into
//! [`BLOCKS`] equal blocks (batch means, as [`super::validate`]); a statistic is the mean of its
//! per-block values and its error their spread / sqrt(K):
//! - levels: the grains' kinetic energy (container frame) and the bed height;
//! - every angular-velocity series (`omega`, `omega_i`, `omega_ring`, ...): the variance within
//!   blocks, the ratio of the largest to the smallest block variance (how far one block is from
//!   another: a heavy-tailed series such as the paper's Omega, dominated by rare passages of
//!   grains near the axis, has a large one) and the kurtosis `<dx^4> / <dx^2>^2` of the whole
//!   series (3 for a Gaussian);
//! - the two-OU fit of each series from `fits.json` (tau1, q1 with their standard errors as
//!   the fit reported them; `null` where it gave none);
//! - the cost: simulated seconds per wall hour of the native engine (`native_timing.txt`:
//!   steps and wall time of the last session of the run, so a loaded machine shows up here).

use super::validate::{per_block, variance, BatchMean, BLOCKS};
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::path::Path;

/// A statistic with its batch-means standard error, tested as the validation tests it
/// ([`BatchMean`]): `converged` false when the error grew over longer blocks, in which case
/// `stderr` is the longer blocks' error and only a lower bound.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub value: f64,
    pub stderr: f64,
    pub converged: bool,
}

impl Estimate {
    fn of_blocks(v: &[f64]) -> Self {
        let b = BatchMean::of(v);
        Self {
            value: b.mean,
            stderr: b.se,
            converged: b.converged(),
        }
    }
}

/// Statistics of one fluctuating series.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fluctuation {
    pub variance: Estimate,
    /// Largest / smallest block variance.
    pub block_spread: f64,
    /// `<dx^4> / <dx^2>^2` over the whole analysed span.
    pub kurtosis: f64,
    /// Two-OU fit of the series (fits.json), when there is one: tau1, q1, tau2, q2 -> (value,
    /// stderr or null).
    pub two_ou: BTreeMap<String, (f64, Option<f64>)>,
}

/// The observables of one point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointObservables {
    pub point: String,
    pub gamma: f64,
    /// Swept values besides Gamma (`run.timestep` -> 2e-6, ...), as text.
    pub params: BTreeMap<String, String>,
    /// Time step of the engine [s] and duration analysed [s].
    pub timestep: f64,
    pub span: f64,
    pub kinetic_energy: Option<Estimate>,
    pub bed_height: Option<Estimate>,
    pub series: BTreeMap<String, Fluctuation>,
    /// Simulated seconds per wall hour (native engine), when recorded.
    pub sim_s_per_hour: Option<f64>,
}

use crate::series::kurtosis;

/// `N steps, T s` of native_timing.txt -> simulated s per wall hour at step `dt`.
fn cost(run_dir: &Path, dt: f64) -> Option<f64> {
    let text = std::fs::read_to_string(run_dir.join("native_timing.txt")).ok()?;
    let first = text.lines().next()?;
    let (steps, secs) = first.split_once(" steps, ")?;
    let steps: f64 = steps.trim().parse().ok()?;
    let secs: f64 = secs.trim().trim_end_matches(" s").parse().ok()?;
    (secs > 0.0).then(|| steps * dt / secs * 3600.0)
}

/// The two-OU parameters of `series` in a point's fits.json (read as plain JSON, so that the
/// fit record may carry more than this needs).
fn two_ou(point_dir: &Path, series: &str) -> BTreeMap<String, (f64, Option<f64>)> {
    let Ok(text) = std::fs::read_to_string(point_dir.join("fits.json")) else {
        return BTreeMap::new();
    };
    let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
        return BTreeMap::new();
    };
    let fits = v["fits"].as_array().cloned().unwrap_or_default();
    let Some(f) = fits
        .iter()
        .find(|f| f["series"] == series && f["model"] == "two-ou")
    else {
        return BTreeMap::new();
    };
    let mut out = BTreeMap::new();
    if let Some(params) = f["params"].as_object() {
        for (k, val) in params {
            if let Some(x) = val.as_f64() {
                out.insert(k.clone(), (x, f["stderr"][k].as_f64()));
            }
        }
    }
    out
}

/// Observables of point `p` from the series files in its run directory `point_dir/run`.
pub fn of_point(
    point_dir: &Path,
    p: &crate::config::Point,
    warmup: f64,
    also: &[String],
) -> anyhow::Result<PointObservables> {
    let run_dir = point_dir.join("run");
    // (file, label suffix): the series of a further file are named `name (file stem)`
    let mut files = vec![(run_dir.join(crate::engine::SERIES_FILE), String::new())];
    files.extend(also.iter().map(|f| {
        let stem = Path::new(f)
            .file_stem()
            .map_or_else(|| f.clone(), |s| s.to_string_lossy().into_owned());
        (run_dir.join(f), format!(" ({stem})"))
    }));
    let mut levels: BTreeMap<&str, Estimate> = BTreeMap::new();
    let mut series = BTreeMap::new();
    let mut span = 0.0;
    let main = crate::store::series_names(&files[0].0)?;
    for (file, suffix) in files.iter().filter(|(f, _)| f.exists()) {
        for name in crate::store::series_names(file)? {
            // a further file adds the series the run's own file lacks
            if !suffix.is_empty() && main.contains(&name) {
                continue;
            }
            let s = crate::store::read_series(file, &name)?;
            let skip = ((warmup / s.meta.dt).round().max(0.0) as usize).min(s.values.len());
            let x = &s.values[skip..];
            let block = x.len() / BLOCKS;
            anyhow::ensure!(
                block >= 16,
                "{}: /series/{name} has {} samples after a warm-up of {warmup} s, too few for \
                 {BLOCKS} blocks",
                file.display(),
                x.len()
            );
            let x = &x[..block * BLOCKS];
            span = block as f64 * BLOCKS as f64 * s.meta.dt;
            match name.as_str() {
                "ke" | "bed_height" if suffix.is_empty() => {
                    let key = if name == "ke" { "ke" } else { "bed_height" };
                    levels.insert(
                        key,
                        Estimate::of_blocks(&per_block(x, block, super::validate::mean)),
                    );
                }
                n if n == "blade" || n.starts_with("omega") => {
                    let vars = per_block(x, block, variance);
                    let (lo, hi) = vars
                        .iter()
                        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
                    series.insert(
                        format!("{name}{suffix}"),
                        Fluctuation {
                            variance: Estimate::of_blocks(&vars),
                            block_spread: hi / lo,
                            kurtosis: kurtosis(x),
                            two_ou: two_ou(point_dir, &name),
                        },
                    );
                }
                _ => {}
            }
        }
    }
    let timestep = p.derived().timestep;
    Ok(PointObservables {
        point: p.id.clone(),
        gamma: p.gamma,
        params: p
            .params
            .iter()
            .filter(|(k, _)| k.as_str() != "drive.gamma")
            .map(|(k, v)| (k.clone(), crate::config::value_label(v)))
            .collect(),
        timestep,
        span,
        kinetic_energy: levels.get("ke").copied(),
        bed_height: levels.get("bed_height").copied(),
        series,
        sim_s_per_hour: cost(&run_dir, timestep),
    })
}

/// `x +- e`, or `x (s.e. >= e)` where the block error did not converge.
fn pm(e: &Estimate) -> String {
    if e.converged {
        format!("{:.4e} +- {:.1e}", e.value, e.stderr)
    } else {
        format!("{:.4e} (s.e. >= {:.1e})", e.value, e.stderr)
    }
}

fn fit_cell(f: &Fluctuation, k: &str) -> String {
    match f.two_ou.get(k) {
        Some((v, Some(se))) => format!("{v:.3e} +- {se:.1e}"),
        Some((v, None)) => format!("{v:.3e} (no error)"),
        None => "-".into(),
    }
}

/// Markdown: one table of levels and cost, one per series of the fluctuations and fits.
pub fn markdown(obs: &[PointObservables], missing: &[String], warmup: f64) -> String {
    let mut out = String::new();
    let name = |o: &PointObservables| {
        let mut s = format!("Gamma = {}", o.gamma);
        for (k, v) in &o.params {
            let _ = write!(s, ", {} = {v}", k.rsplit('.').next().unwrap_or(k));
        }
        s
    };
    let _ = writeln!(
        out,
        "Statistics after {warmup} s of shaking, {BLOCKS} blocks (value +- batch-means standard error; `s.e. >=`: the error grew over blocks 4x longer, so it is theirs and a lower bound).\n"
    );
    let _ = writeln!(
        out,
        "| point | dt [s] | analysed [s] | KE [J] | bed height [m] | simulated s per wall hour |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|");
    for o in obs {
        let _ = writeln!(
            out,
            "| {} | {:.3e} | {:.2} | {} | {} | {} |",
            name(o),
            o.timestep,
            o.span,
            o.kinetic_energy.as_ref().map_or("-".into(), pm),
            o.bed_height.as_ref().map_or("-".into(), pm),
            o.sim_s_per_hour.map_or("-".into(), |c| format!("{c:.1}")),
        );
    }
    let names: std::collections::BTreeSet<&String> =
        obs.iter().flat_map(|o| o.series.keys()).collect();
    for s in names {
        let _ = writeln!(
            out,
            "\n`{s}`:\n\n| point | variance [s^-2] | block spread | kurtosis | tau1 [s] | q1 [s^-2] |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|");
        for o in obs {
            if let Some(f) = o.series.get(s) {
                let _ = writeln!(
                    out,
                    "| {} | {} | {:.1} | {:.1} | {} | {} |",
                    name(o),
                    pm(&f.variance),
                    f.block_spread,
                    f.kurtosis,
                    fit_cell(f, "tau1"),
                    fit_cell(f, "q1"),
                );
            }
        }
    }
    if !missing.is_empty() {
        let _ = writeln!(out, "\nNot run (yet): {}", missing.join(", "));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kurtosis_of_two_levels_and_a_spike() {
        // +-1 equally often: <x^4>/<x^2>^2 = 1
        let x: Vec<f64> = (0..1000)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        assert!((kurtosis(&x) - 1.0).abs() < 1e-12);
        // one spike of height h among n zeros: mean h/n; kurtosis -> n for large n
        let mut y = vec![0.0; 10_000];
        y[17] = 5.0;
        assert!((kurtosis(&y) / 10_000.0 - 1.0).abs() < 1e-3);
    }

    #[test]
    fn the_cost_is_simulated_time_per_wall_hour() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("native_timing.txt"),
            "72000 steps, 3.600 s\n  pairs 1 s\n",
        )
        .unwrap();
        // 20 000 steps/s of 2 us: 0.04 simulated s per wall s, 144 per hour
        assert!((cost(dir.path(), 2e-6).unwrap() - 144.0).abs() < 1e-9);
    }
}

//! What each target does. Every output is written under a temporary name and renamed.

use super::plan::{Stage, Workspace};
use super::stamp::write_atomic;
use crate::config::Point;
use crate::engine::{self, RunOptions};
use indicatif::ProgressBar;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Build one target of `p` (or the report when `p` is `None`) in `dir`.
pub fn run(
    ws: &Workspace,
    p: Option<&Point>,
    stage: Stage,
    dir: &Path,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<()> {
    match (stage, p) {
        (Stage::Deck, Some(p)) => deck(ws, p, dir),
        (Stage::Run, Some(p)) => run_engine(ws, p, dir, bar),
        (Stage::Spectra, Some(p)) => spectra(ws, p, dir),
        (Stage::Fit, Some(p)) => fit(ws, p, dir),
        (Stage::Report, None) => report(ws, dir),
        (s, _) => anyhow::bail!("stage {} has no such target", s.name()),
    }
}

/// `point.toml`: the resolved configuration of the point, with its id, seed and hashes; for
/// LAMMPS points also the deck in `deck/`.
fn deck(ws: &Workspace, p: &Point, dir: &Path) -> anyhow::Result<()> {
    let text = format!(
        "# shaker point {}\n# seed {}\n# config hash {}\n# workflow {} (hash {})\n{}",
        p.id,
        p.seed,
        p.config_hash(),
        ws.workflow.path.display(),
        ws.workflow.hash(),
        p.to_toml()
    );
    // The engine's input deck beside it, for the user to read or run by hand (the engine
    // renders the same deck again in its run directory).
    if p.config.run.engine == crate::config::EngineKind::Lammps {
        crate::deck::lammps::render(p, &crate::deck::lammps::Options::default())?.write_to(&dir.join("deck"))?;
    }
    write_atomic(&dir.join("point.toml"), text.as_bytes())?;
    Ok(())
}

/// The engine run, resumed from its checkpoint when one is there.
fn run_engine(
    ws: &Workspace,
    p: &Point,
    dir: &Path,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<()> {
    let eng = engine::for_kind(p.config.run.engine, &ws.workflow.workflow.engines)?;
    if let Some(b) = bar {
        b.set_message(format!("run ({})", eng.name()));
    }
    let opts = RunOptions {
        progress: false,
        resume: true,
    };
    eng.run(&ws.workflow, p, &dir.join("run"), &opts)?;
    Ok(())
}

fn spectra(_ws: &Workspace, _p: &Point, _dir: &Path) -> anyhow::Result<()> {
    anyhow::bail!("the spectra stage needs the spectra module")
}

fn fit(_ws: &Workspace, _p: &Point, _dir: &Path) -> anyhow::Result<()> {
    anyhow::bail!("the fit stage needs the fit module")
}

/// One fitted model of one series at one point, as stored in `fits.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitRecord {
    pub series: String,
    pub model: String,
    /// Parameter name -> value (names as in physics.md: tau1, q1, tau2, q2, tau, q, alpha...).
    pub params: BTreeMap<String, f64>,
    /// Parameter name -> standard error (absent for a held parameter).
    pub stderr: BTreeMap<String, f64>,
    /// Objective name (`whittle`, `log-lsq`) and its value at the optimum.
    pub objective: String,
    pub objective_value: f64,
    pub aic: f64,
    pub bic: f64,
    /// Fitted band [Hz].
    pub fmin: f64,
    pub fmax: f64,
}

/// `fits.json` of a point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointFits {
    pub point: String,
    pub gamma: f64,
    pub seed: u64,
    pub fits: Vec<FitRecord>,
}

/// `report/summary.json` and `report/summary.md`: every point's fits in one table per series
/// and model, points sorted by Gamma, with the provenance of the sweep.
fn report(ws: &Workspace, dir: &Path) -> anyhow::Result<()> {
    let mut all = Vec::new();
    for p in &ws.points {
        let path = ws.point_dir(p).join("fits.json");
        let text = std::fs::read_to_string(&path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let fits: PointFits =
            serde_json::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        all.push(fits);
    }
    all.sort_by(|a, b| a.gamma.total_cmp(&b.gamma).then(a.point.cmp(&b.point)));
    let mut md = String::new();
    md.push_str(&format!(
        "# {} — fitted Langevin models\n\nworkflow `{}` (hash {}), shaker {}, {} point(s)\n",
        ws.workflow.workflow.workflow.name,
        ws.workflow.path.display(),
        &ws.workflow.hash()[..16],
        env!("CARGO_PKG_VERSION"),
        all.len()
    ));
    let mut groups: BTreeMap<(String, String), Vec<(&PointFits, &FitRecord)>> = BTreeMap::new();
    for pf in &all {
        for f in &pf.fits {
            groups
                .entry((f.series.clone(), f.model.clone()))
                .or_default()
                .push((pf, f));
        }
    }
    for ((series, model), rows) in &groups {
        let names: Vec<&String> = rows[0].1.params.keys().collect();
        md.push_str(&format!(
            "\n## {series}: {model}\n\n| point | Gamma | seed |"
        ));
        for n in &names {
            md.push_str(&format!(" {n} |"));
        }
        md.push_str(" AIC | BIC |\n|---|---|---|");
        md.push_str(&"---|".repeat(names.len() + 2));
        md.push('\n');
        for (pf, f) in rows {
            md.push_str(&format!("| {} | {} | {} |", pf.point, pf.gamma, pf.seed));
            for n in &names {
                let v = f.params.get(*n).copied().unwrap_or(f64::NAN);
                match f.stderr.get(*n) {
                    Some(e) => md.push_str(&format!(" {v:.3e} ± {e:.1e} |")),
                    None => md.push_str(&format!(" {v:.3e} (held) |")),
                }
            }
            md.push_str(&format!(" {:.2} | {:.2} |\n", f.aic, f.bic));
        }
    }
    let json = serde_json::json!({
        "workflow": ws.workflow.path.display().to_string(),
        "workflow_hash": ws.workflow.hash(),
        "shaker_version": env!("CARGO_PKG_VERSION"),
        "points": all,
    });
    write_atomic(
        &dir.join("report/summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    write_atomic(&dir.join("report/summary.md"), md.as_bytes())?;
    Ok(())
}

//! What each target does. Every output is written under a temporary name and renamed.

use super::plan::{Stage, Workspace};
use super::stamp::write_atomic;
use crate::config::Point;
use crate::engine::{self, RunOptions};
use indicatif::ProgressBar;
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

/// `point.toml`: the resolved configuration of the point, with its id, seed and hashes.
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

fn report(_ws: &Workspace, _dir: &Path) -> anyhow::Result<()> {
    anyhow::bail!("the report stage needs the fit module")
}

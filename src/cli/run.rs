use crate::config::EngineKind;
use crate::engine::{self, RunOptions};
use crate::workflow::Workspace;
use std::io::IsTerminal;
use std::path::PathBuf;

/// `shaker run`: run the engine for points of a workflow (no stamps: `shaker make` is the
/// incremental driver; this is the direct command).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workflow TOML file.
    pub workflow: PathBuf,
    /// Engine (overrides `run.engine`).
    #[arg(long, value_parser = ["native", "lammps", "liggghts"])]
    pub engine: Option<String>,
    /// Only this point (id as `shaker config check` prints it).
    #[arg(long)]
    pub point: Option<String>,
    /// Output directory per point (default: the workspace's `points/<id>/run`).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let ws = Workspace::open(&a.workflow)?;
    let kind = match a.engine.as_deref() {
        Some("lammps") => Some(EngineKind::Lammps),
        Some("liggghts") => Some(EngineKind::Liggghts),
        Some(_) => Some(EngineKind::Native),
        None => None,
    };
    let points: Vec<_> = ws
        .points
        .iter()
        .filter(|p| a.point.as_ref().is_none_or(|id| *id == p.id))
        .collect();
    if points.is_empty() {
        anyhow::bail!(
            "no point `{}` in {}",
            a.point.unwrap_or_default(),
            a.workflow.display()
        );
    }
    let n_points = points.len();
    for p in points {
        let mut p = p.clone();
        if let Some(k) = kind {
            p.config.run.engine = k;
        }
        let eng = engine::for_kind(p.config.run.engine, &ws.workflow.workflow.engines)?;
        let dir = match &a.out {
            Some(o) if n_points > 1 => o.join(&p.id),
            Some(o) => o.clone(),
            None => ws.point_dir(&p).join("run"),
        };
        let opts = RunOptions {
            progress: std::io::stderr().is_terminal(),
            resume: true,
            bar: None,
        };
        let out = eng.run(&ws.workflow, &p, &dir, &opts)?;
        println!(
            "{}: {} ({} {})",
            p.id,
            out.series_file.display(),
            out.engine,
            out.engine_version
        );
    }
    Ok(())
}

//! `shaker observables WORKFLOW`: bulk observables of every finished run with batch-means
//! errors (kinetic energy, bed height, variances, kurtosis, two-OU fits, cost), as Markdown or
//! JSON ([`crate::report::observables`]).

use crate::report::observables::{markdown, of_point, PointObservables};
use crate::workflow::{Stage, Workspace};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workflow file (TOML).
    pub workflow: PathBuf,
    /// Shaking dropped before the statistics [s].
    #[arg(long, default_value_t = 0.5)]
    pub warmup: f64,
    /// Further series files in each point's run directory (e.g. rings.h5 from `shaker series
    /// --ring`), whose /series are analysed too.
    #[arg(long, value_delimiter = ',')]
    pub also: Vec<String>,
    /// JSON instead of Markdown.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.warmup.is_finite() && a.warmup >= 0.0,
        "--warmup {}: expected a duration >= 0 s",
        a.warmup
    );
    let mut ws = Workspace::open(&a.workflow)?;
    let (obs, missing) = of_workspace(&mut ws, a.warmup, &a.also)?;
    if a.json {
        let v = serde_json::json!({ "warmup": a.warmup, "points": obs, "not_run": missing });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", markdown(&obs, &missing, a.warmup));
    }
    Ok(())
}

/// Observables of every point whose run is done, and the ids of the others (not run).
fn of_workspace(
    ws: &mut Workspace,
    warmup: f64,
    also: &[String],
) -> anyhow::Result<(Vec<PointObservables>, Vec<String>)> {
    let mut done = Vec::new();
    let mut missing = Vec::new();
    for p in ws.points.clone() {
        if ws.state(Some(&p), Stage::Run).is_done() {
            done.push(of_point(&ws.point_dir(&p), &p, warmup, also)?);
        } else {
            missing.push(p.id.clone());
        }
    }
    Ok((done, missing))
}

//! `shaker status`: points x stages from stamps and markers alone (never re-hashing outputs).

use super::plan::{Stage, TargetState, Workspace};
use serde::Serialize;
use std::fmt::Write;

/// One point's row.
#[derive(Debug, Clone, Serialize)]
pub struct StatusRow {
    pub point: String,
    pub gamma: f64,
    /// Stage name -> state label (`done`, `stale`, `missing`, `running`, `interrupted`, `failed`).
    pub stages: Vec<(String, String)>,
    /// First error line of a failed stage, why a stage is stale, or who runs it.
    pub detail: String,
}

fn detail(stage: Stage, s: &TargetState) -> Option<String> {
    let n = stage.name();
    match s {
        TargetState::Failed(e) => Some(format!("{n}: {e}")),
        TargetState::Stale(why) => Some(format!("{n}: {}", why.join(", "))),
        TargetState::Running(o) => Some(format!("{n}: pid {} on {}", o.pid, o.host)),
        TargetState::Interrupted(o) => Some(format!(
            "{n}: interrupted (pid {} on {} started {})",
            o.pid, o.host, o.started
        )),
        _ => None,
    }
}

/// Where a running or interrupted run is, from its progress record (written by the engine at
/// every checkpoint and every few seconds): simulated time / target, rate and ETA, or where an
/// interrupted run resumes.
fn run_progress(point_dir: &std::path::Path, s: &TargetState) -> Option<String> {
    let rec = crate::engine::progress::read(&point_dir.join("run"))?;
    match s {
        TargetState::Running(_) => Some(format!("run: {}", rec.describe())),
        TargetState::Interrupted(_) => Some(format!("run: {}", rec.describe_interrupted())),
        _ => None,
    }
}

/// Rows for every point.
pub fn rows(ws: &mut Workspace) -> Vec<StatusRow> {
    let points = ws.points.clone();
    let jobs = super::slurm::job_states(ws);
    points
        .iter()
        .map(|p| {
            let mut stages = Vec::new();
            let mut details = Vec::new();
            for st in Stage::POINT {
                let s = ws.state(Some(p), st);
                stages.push((st.name().to_string(), s.label().to_string()));
                details.extend(detail(st, &s));
                if st == Stage::Run {
                    details.extend(run_progress(&ws.point_dir(p), &s));
                }
            }
            details.extend(jobs.get(&p.id).cloned());
            StatusRow {
                point: p.id.clone(),
                gamma: p.gamma,
                stages,
                detail: details.join("; "),
            }
        })
        .collect()
}

/// Human table.
pub fn status_table(ws: &mut Workspace) -> String {
    let rows = rows(ws);
    let w = rows.iter().map(|r| r.point.len()).max().unwrap_or(5).max(5);
    let mut out = String::new();
    let _ = write!(out, "{:<w$}", "point");
    for st in Stage::POINT {
        let _ = write!(out, "  {:<11}", st.name());
    }
    let _ = writeln!(out, "  detail");
    for r in &rows {
        let _ = write!(out, "{:<w$}", r.point);
        for (_, s) in &r.stages {
            let _ = write!(out, "  {s:<11}");
        }
        let _ = writeln!(out, "  {}", r.detail);
    }
    let report = ws.state(None, Stage::Report);
    let _ = writeln!(out, "report: {}", report.label());
    out
}

/// JSON: {"workspace", "points": [rows], "report"}.
pub fn status_json(ws: &mut Workspace) -> serde_json::Value {
    let rows = rows(ws);
    let report = ws.state(None, Stage::Report);
    serde_json::json!({
        "workspace": ws.dir.display().to_string(),
        "points": rows.iter().map(|r| serde_json::json!({
            "point": r.point,
            "gamma": r.gamma,
            "stages": r.stages.iter().map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone()))).collect::<serde_json::Map<_, _>>(),
            "detail": r.detail,
        })).collect::<Vec<_>>(),
        "report": report.label(),
    })
}

//! `shaker status`: points x stages from stamps and markers alone (never re-hashing outputs).

use super::plan::{Stage, TargetState, Workspace};
use super::slurm::Job;
use serde::Serialize;
use std::collections::BTreeMap;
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
    /// The point's Slurm job, `ID STATE` (`pending`, `running`, `done`, `failed`, `cancelled`,
    /// `timed out`, ...), when one was submitted.
    pub job: Option<String>,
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

/// Rows for every point, with their Slurm jobs.
fn rows_of(ws: &mut Workspace, jobs: &BTreeMap<Option<String>, Job>) -> Vec<StatusRow> {
    let points = ws.points.clone();
    points
        .iter()
        .map(|p| {
            let job = jobs.get(&Some(p.id.clone()));
            let mut stages = Vec::new();
            let mut details = Vec::new();
            for st in Stage::POINT {
                let s = ws.state(Some(p), st);
                let label = super::slurm::stage_label(ws, p, &s, job);
                if label == s.label() {
                    details.extend(detail(st, &s));
                }
                if st == Stage::Run {
                    details.extend(run_progress(&ws.point_dir(p), &s));
                }
                stages.push((st.name().to_string(), label));
            }
            // the job's state is in its own column; here what more is known of it
            details.extend(
                job.filter(|j| !j.detail.is_empty())
                    .map(|j| format!("slurm job {}: {}", j.id, j.detail)),
            );
            StatusRow {
                point: p.id.clone(),
                gamma: p.gamma,
                stages,
                detail: details.join("; "),
                job: job.map(|j| format!("{} {}", j.id, j.state.label())),
            }
        })
        .collect()
}

/// The report's state label, with its Slurm job when one was submitted.
fn report_line(
    ws: &mut Workspace,
    jobs: &BTreeMap<Option<String>, Job>,
) -> (String, Option<String>) {
    let label = ws.state(None, Stage::Report).label().to_string();
    (label, jobs.get(&None).map(|j| j.describe()))
}

/// Human table.
pub fn status_table(ws: &mut Workspace) -> String {
    let jobs = super::slurm::jobs(ws);
    let rows = rows_of(ws, &jobs);
    let w = rows.iter().map(|r| r.point.len()).max().unwrap_or(5).max(5);
    let mut out = String::new();
    let jw = rows
        .iter()
        .filter_map(|r| r.job.as_ref())
        .map(|j| j.len())
        .max();
    let _ = write!(out, "{:<w$}", "point");
    for st in Stage::POINT {
        let _ = write!(out, "  {:<11}", st.name());
    }
    if let Some(jw) = jw {
        let _ = write!(out, "  {:<jw$}", "job");
    }
    let _ = writeln!(out, "  detail");
    for r in &rows {
        let _ = write!(out, "{:<w$}", r.point);
        for (_, s) in &r.stages {
            let _ = write!(out, "  {s:<11}");
        }
        if let Some(jw) = jw {
            let _ = write!(out, "  {:<jw$}", r.job.as_deref().unwrap_or("-"));
        }
        let _ = writeln!(out, "  {}", r.detail);
    }
    let (report, job) = report_line(ws, &jobs);
    match job {
        Some(j) => {
            let _ = writeln!(out, "report: {report} ({j})");
        }
        None => {
            let _ = writeln!(out, "report: {report}");
        }
    }
    out
}

/// JSON: {"workspace", "points": [rows], "report"}.
pub fn status_json(ws: &mut Workspace) -> serde_json::Value {
    let jobs = super::slurm::jobs(ws);
    let rows = rows_of(ws, &jobs);
    let (report, report_job) = report_line(ws, &jobs);
    serde_json::json!({
        "workspace": ws.dir.display().to_string(),
        "points": rows.iter().map(|r| serde_json::json!({
            "point": r.point,
            "gamma": r.gamma,
            "stages": r.stages.iter().map(|(k, v)| (k.clone(), serde_json::Value::String(v.clone()))).collect::<serde_json::Map<_, _>>(),
            "detail": r.detail,
            "job": r.job,
        })).collect::<Vec<_>>(),
        "report": report,
        "report_job": report_job,
    })
}

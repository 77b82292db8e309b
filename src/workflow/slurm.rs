//! The Slurm back end: one sbatch script per point, submitted with `sbatch` (or only written),
//! and job states read back with `sacct`. Every value placed in a script is typed or checked:
//! names by the config validator, paths shell-quoted, point ids sanitised.

use super::plan::{Stage, Workspace};
use super::stamp::write_atomic;
use crate::config::Point;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Options of the Slurm back end.
#[derive(Debug, Clone)]
pub struct SlurmOptions {
    /// Write the scripts, do not call sbatch.
    pub no_submit: bool,
    /// The shaker binary the jobs run (this executable by default).
    pub shaker_exe: PathBuf,
}

/// Quote a string for a POSIX shell: 'text', with ' written as '\''.
pub fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn absolute(p: &Path) -> PathBuf {
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The sbatch script of one point.
pub fn sbatch_script(ws: &Workspace, p: &Point, exe: &Path) -> String {
    let wf = &ws.workflow.workflow;
    let sch = &p.config.scheduler;
    let dir = absolute(&ws.point_dir(p));
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# shaker {} job: point {} of workflow {}\n",
        env!("CARGO_PKG_VERSION"),
        p.id,
        wf.workflow.name
    ));
    s.push_str(&format!(
        "#SBATCH --job-name=shaker-{}-{}\n",
        wf.workflow.name, p.id
    ));
    s.push_str(&format!("#SBATCH --ntasks={}\n", p.config.run.mpi_ranks));
    s.push_str("#SBATCH --cpus-per-task=1\n");
    s.push_str(&format!("#SBATCH --time={}\n", sch.time_limit));
    if let Some(part) = &sch.partition {
        s.push_str(&format!("#SBATCH --partition={part}\n"));
    }
    if let Some(acc) = &sch.account {
        s.push_str(&format!("#SBATCH --account={acc}\n"));
    }
    // #SBATCH lines are not shell-parsed: a path with spaces cannot be quoted there, so the log
    // goes to the submission directory (the point directory, set by sbatch --chdir below).
    s.push_str("#SBATCH --output=slurm-%j.out\n");
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("cd {}\n", shell_quote(&dir.display().to_string())));
    s.push_str(&format!("export SHAKER_MPIRUN={}\n", sch.launcher));
    s.push_str(&format!(
        "exec {} make --point-lock {} {}\n",
        shell_quote(&absolute(exe).display().to_string()),
        shell_quote(&absolute(&ws.workflow.path).display().to_string()),
        p.id
    ));
    s
}

/// Write (and unless `no_submit`, submit) the scripts of every point not yet fitted.
/// Returns (point id, script path, job id when submitted).
pub fn submit_all(
    ws: &mut Workspace,
    opts: &SlurmOptions,
) -> anyhow::Result<Vec<(String, PathBuf, Option<String>)>> {
    let points = ws.points.clone();
    let mut out = Vec::new();
    for p in &points {
        if ws.state(Some(p), Stage::Fit).is_done() {
            continue;
        }
        let dir = ws.point_dir(p);
        let script = dir.join("job.sbatch");
        write_atomic(&script, sbatch_script(ws, p, &opts.shaker_exe).as_bytes())?;
        let job = if opts.no_submit {
            None
        } else {
            let o = Command::new("sbatch").arg("--chdir").arg(&dir).arg(&script).output().map_err(|e| {
                anyhow::anyhow!("cannot run sbatch ({e}); is Slurm installed? use --no-submit to only write the scripts")
            })?;
            if !o.status.success() {
                anyhow::bail!(
                    "sbatch refused {}: {}",
                    script.display(),
                    String::from_utf8_lossy(&o.stderr).trim()
                );
            }
            let text = String::from_utf8_lossy(&o.stdout);
            let id = text
                .split_whitespace()
                .last()
                .filter(|w| w.chars().all(|c| c.is_ascii_digit()))
                .ok_or_else(|| anyhow::anyhow!("unexpected sbatch output: {}", text.trim()))?
                .to_string();
            write_atomic(&ws.state_path(Some(p), Stage::Run, "slurm"), id.as_bytes())?;
            Some(id)
        };
        out.push((p.id.clone(), script, job));
    }
    Ok(out)
}

/// Slurm job states of the points that were submitted (point id -> "JOBID STATE"), via sacct;
/// empty when nothing was submitted or sacct is not on PATH.
pub fn job_states(ws: &Workspace) -> BTreeMap<String, String> {
    let mut jobs: BTreeMap<String, String> = BTreeMap::new();
    for p in &ws.points {
        if let Ok(id) = std::fs::read_to_string(ws.state_path(Some(p), Stage::Run, "slurm")) {
            jobs.insert(id.trim().to_string(), p.id.clone());
        }
    }
    if jobs.is_empty() {
        return BTreeMap::new();
    }
    let ids: Vec<&str> = jobs.keys().map(|s| s.as_str()).collect();
    let Ok(o) = Command::new("sacct")
        .args(["-n", "-P", "-X", "-o", "JobID,State", "-j"])
        .arg(ids.join(","))
        .output()
    else {
        return BTreeMap::new();
    };
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| {
            let (id, state) = l.split_once('|')?;
            let point = jobs.get(id.trim())?;
            Some((
                point.clone(),
                format!("slurm job {} {}", id.trim(), state.trim()),
            ))
        })
        .collect()
}

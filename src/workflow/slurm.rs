//! The Slurm back end: one sbatch script per point (`points/ID/job.sbatch`) and one for the
//! report (`report.sbatch`, submitted with `--dependency=afterok:` on the point jobs), and the
//! jobs' states read back from `sacct`, or where accounting is disabled from `squeue` and the
//! workspace's own records (the job id in `.state/run.slurm`, the node and pid the job ran on in
//! `.state/run.slurm-node`, the job's log `slurm-JOBID.out` beside its script).
//!
//! Every value placed in a script is typed or checked: names and sizes by the config validator,
//! paths shell-quoted, point ids sanitised, resources from typed fields.

use super::lock::{hostname, Owner};
use super::plan::{Stage, TargetState, Workspace};
use super::stamp::write_atomic;
use crate::config::{EngineKind, Point, Scheduler};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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

fn quoted(p: &Path) -> String {
    shell_quote(&absolute(p).display().to_string())
}

/// The `#SBATCH` lines every job shares: name, tasks and cpus, time, partition, account,
/// memory, and the log in the submission directory (`#SBATCH` lines are not shell-parsed, so a
/// path with spaces cannot be quoted there; sbatch's `--chdir` sets that directory).
fn header(s: &mut String, name: &str, ntasks: u32, cpus: u32, sch: &Scheduler) {
    s.push_str(&format!("#SBATCH --job-name={name}\n"));
    s.push_str(&format!("#SBATCH --ntasks={ntasks}\n"));
    s.push_str(&format!("#SBATCH --cpus-per-task={cpus}\n"));
    s.push_str(&format!("#SBATCH --time={}\n", sch.time_limit));
    if let Some(part) = &sch.partition {
        s.push_str(&format!("#SBATCH --partition={part}\n"));
    }
    if let Some(acc) = &sch.account {
        s.push_str(&format!("#SBATCH --account={acc}\n"));
    }
    if let Some(mem) = &sch.memory {
        s.push_str(&format!("#SBATCH --mem={mem}\n"));
    }
    s.push_str("#SBATCH --output=slurm-%j.out\n");
}

/// The sbatch script of one point. LAMMPS and LIGGGHTS points ask for one task per MPI rank,
/// native points for one task with a cpu per thread (`run.mpi_ranks`).
pub fn sbatch_script(ws: &Workspace, p: &Point, exe: &Path) -> String {
    let wf = &ws.workflow.workflow;
    let sch = &p.config.scheduler;
    let ranks = p.config.run.mpi_ranks.max(1);
    let (ntasks, cpus) = match p.config.run.engine {
        EngineKind::Native => (1, ranks),
        _ => (ranks, 1),
    };
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# shaker {} job: point {} of workflow {}\n",
        env!("CARGO_PKG_VERSION"),
        p.id,
        wf.workflow.name
    ));
    header(
        &mut s,
        &format!("shaker-{}-{}", wf.workflow.name, p.id),
        ntasks,
        cpus,
        sch,
    );
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("cd {}\n", quoted(&ws.point_dir(p))));
    // which node and pid run this job (exec keeps the pid): tells `status` and a resubmission
    // that this job's running marker is stale once Slurm says the job ended
    s.push_str("mkdir -p .state\n");
    s.push_str(
        "echo \"$SLURM_JOB_ID $(cat /proc/sys/kernel/hostname) $$\" > .state/run.slurm-node\n",
    );
    s.push_str(&format!("export SHAKER_MPIRUN={}\n", sch.launcher));
    s.push_str(&format!(
        "exec {} make --point-lock {} {}\n",
        quoted(exe),
        quoted(&ws.workflow.path),
        shell_quote(&p.id)
    ));
    s
}

/// The sbatch script of the report: `shaker make WORKFLOW report` once every point job it
/// depends on has finished successfully (`after` is empty when none is pending).
pub fn report_script(ws: &Workspace, exe: &Path, after: &[String]) -> String {
    let wf = &ws.workflow.workflow;
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# shaker {} job: report of workflow {}\n",
        env!("CARGO_PKG_VERSION"),
        wf.workflow.name
    ));
    header(
        &mut s,
        &format!("shaker-{}-report", wf.workflow.name),
        1,
        1,
        &wf.scheduler,
    );
    if !after.is_empty() {
        // a failed point cancels the report job instead of leaving it pending for ever
        s.push_str(&format!(
            "#SBATCH --dependency=afterok:{}\n#SBATCH --kill-on-invalid-dep=yes\n",
            after.join(":")
        ));
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!("cd {}\n", quoted(&ws.dir)));
    s.push_str(&format!(
        "exec {} make --wait {} report\n",
        quoted(exe),
        quoted(&ws.workflow.path)
    ));
    s
}

/// A job's state, normalised from Slurm's names (or inferred from the workspace's records).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum JobState {
    Pending,
    Running,
    Done,
    Failed,
    Cancelled,
    TimedOut,
    /// Any other Slurm state (OUT_OF_MEMORY, NODE_FAIL, PREEMPTED, ...), as Slurm names it.
    Other(String),
}

impl JobState {
    /// From a Slurm state name (`CANCELLED by 0` counts as CANCELLED).
    pub fn from_slurm(s: &str) -> Self {
        match s.split_whitespace().next().unwrap_or("") {
            "PENDING" | "REQUEUED" | "REQUEUE_HOLD" | "REQUEUE_FED" | "RESV_DEL_HOLD" => {
                JobState::Pending
            }
            "RUNNING" | "CONFIGURING" | "COMPLETING" | "SUSPENDED" | "STAGE_OUT" | "SIGNALING"
            | "RESIZING" => JobState::Running,
            "COMPLETED" => JobState::Done,
            "FAILED" => JobState::Failed,
            "CANCELLED" => JobState::Cancelled,
            "TIMEOUT" | "DEADLINE" => JobState::TimedOut,
            other => JobState::Other(other.to_string()),
        }
    }

    pub fn label(&self) -> String {
        match self {
            JobState::Pending => "pending".into(),
            JobState::Running => "running".into(),
            JobState::Done => "done".into(),
            JobState::Failed => "failed".into(),
            JobState::Cancelled => "cancelled".into(),
            JobState::TimedOut => "timed out".into(),
            JobState::Other(s) => s.to_lowercase().replace('_', " "),
        }
    }

    /// Still in the queue or running: not to be submitted again.
    pub fn alive(&self) -> bool {
        matches!(self, JobState::Pending | JobState::Running)
    }
}

/// A submitted job of a point (or of the report) and what is known of it.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub id: String,
    pub state: JobState,
    /// Where the state comes from (`sacct`, `squeue`, `records`), Slurm's reason, the first
    /// error line of the job's log, or what a resubmission will do.
    pub detail: String,
}

impl Job {
    /// `slurm job ID STATE: detail`.
    pub fn describe(&self) -> String {
        let mut s = format!("slurm job {} {}", self.id, self.state.label());
        if !self.detail.is_empty() {
            s.push_str(": ");
            s.push_str(&self.detail);
        }
        s
    }
}

/// Whose job: a point id, or `None` for the report.
type Whose = Option<String>;

fn job_file(ws: &Workspace, p: Option<&Point>) -> PathBuf {
    match p {
        Some(p) => ws.state_path(Some(p), Stage::Run, "slurm"),
        None => ws.state_path(None, Stage::Report, "slurm"),
    }
}

fn log_file(ws: &Workspace, p: Option<&Point>, id: &str) -> PathBuf {
    p.map(|p| ws.point_dir(p))
        .unwrap_or_else(|| ws.dir.clone())
        .join(format!("slurm-{id}.out"))
}

/// The recorded job ids: (whose, id).
fn recorded(ws: &Workspace) -> Vec<(Whose, String)> {
    let read = |path: PathBuf| {
        std::fs::read_to_string(path)
            .ok()
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit()))
    };
    let mut v: Vec<(Whose, String)> = ws
        .points
        .iter()
        .filter_map(|p| read(job_file(ws, Some(p))).map(|id| (Some(p.id.clone()), id)))
        .collect();
    if let Some(id) = read(job_file(ws, None)) {
        v.push((None, id));
    }
    v
}

/// Slurm's answer for some job ids: id -> (state, Slurm's reason or ""). `None` when the
/// command cannot run or refuses (sacct: "Slurm accounting storage is disabled").
fn query(cmd: &str, ids: &[&str]) -> Option<BTreeMap<String, (String, String)>> {
    let list = ids.join(",");
    let mut c = crate::spawn::command(cmd);
    match cmd {
        "sacct" => c.args(["-n", "-P", "-X", "-o", "JobID,State", "-j", &list]),
        _ => c.args(["-h", "-t", "all", "-o", "%i|%T|%r", "-j", &list]),
    };
    let o = c.output().ok()?;
    let text = String::from_utf8_lossy(&o.stdout);
    // squeue refuses a list of only forgotten jobs; that is an answer (none of them is queued)
    let forgotten = String::from_utf8_lossy(&o.stderr).contains("Invalid job id");
    if !o.status.success() && text.trim().is_empty() && !forgotten {
        return None;
    }
    Some(
        text.lines()
            .filter_map(|l| {
                let mut f = l.split('|').map(str::trim);
                let id = f.next()?.to_string();
                let state = f.next()?.to_string();
                let reason = f.next().filter(|r| *r != "None").unwrap_or("").to_string();
                Some((id, (state, reason)))
            })
            .collect(),
    )
}

/// First line of a job's log that reports an error: shaker's `FAILED POINT STAGE: ...`, an
/// `error: ...`, slurmstepd's `...: error: ...` (or the log's last line when none does, e.g. the
/// shell's own complaint about a missing binary).
fn first_error_line(log: &str) -> Option<String> {
    let lines: Vec<&str> = log
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    lines
        .iter()
        .find(|l| {
            l.contains("FAILED") || l.to_lowercase().starts_with("error") || l.contains(": error:")
        })
        .or(lines.last())
        .map(|l| l.to_string())
}

/// The line slurmstepd writes into a job's log when it kills the job:
/// `*** JOB 12 ON node CANCELLED AT 2026-01-01T00:00:00 [DUE TO TIME LIMIT] ***`.
fn kill_line(log: &str, id: &str) -> Option<JobState> {
    let tag = format!("*** JOB {id} ON ");
    let l = log.lines().find(|l| l.contains(&tag))?;
    Some(if l.contains("DUE TO TIME LIMIT") {
        JobState::TimedOut
    } else if l.contains("DUE TO PREEMPTION") {
        JobState::Other("PREEMPTED".into())
    } else if l.contains("DUE TO NODE FAILURE") {
        JobState::Other("NODE_FAIL".into())
    } else {
        JobState::Cancelled
    })
}

/// Every recorded job of the workspace with its state: from sacct where accounting exists,
/// from squeue while slurmctld still knows the job, else from the workspace's records (the
/// kill line slurmstepd wrote into the job's log, the stamps and failure records).
pub fn jobs(ws: &mut Workspace) -> BTreeMap<Whose, Job> {
    let rec = recorded(ws);
    if rec.is_empty() {
        return BTreeMap::new();
    }
    let ids: Vec<&str> = rec.iter().map(|(_, id)| id.as_str()).collect();
    let sacct = query("sacct", &ids);
    let squeue = query("squeue", &ids);
    let points: BTreeMap<String, Point> = ws
        .points
        .iter()
        .map(|p| (p.id.clone(), p.clone()))
        .collect();
    let mut out = BTreeMap::new();
    for (whose, id) in rec {
        let p = whose.as_ref().and_then(|w| points.get(w));
        let log = std::fs::read_to_string(log_file(ws, p, &id)).unwrap_or_default();
        let from = |m: &Option<BTreeMap<String, (String, String)>>| {
            m.as_ref().and_then(|m| m.get(&id)).cloned()
        };
        let last = if p.is_some() {
            Stage::Fit
        } else {
            Stage::Report
        };
        let target_done = ws.state(p, last).is_done();
        // squeue's reason (Dependency, Resources, ...) while slurmctld knows the job
        let reason = from(&squeue).map(|(_, r)| r).unwrap_or_default();
        let (mut state, mut detail) = if let Some((s, _)) = from(&sacct).or(from(&squeue)) {
            (JobState::from_slurm(&s), reason)
        } else {
            let unknown = |why: &str| (JobState::Other("UNKNOWN".into()), why.to_string());
            match kill_line(&log, &id) {
                Some(s) => (s, String::new()),
                None if target_done => (JobState::Done, String::new()),
                None if squeue.is_none() => unknown("squeue cannot reach Slurm"),
                None if log.is_empty() => {
                    unknown("not known to Slurm any more; it never started (no log)")
                }
                None => (JobState::Failed, String::new()),
            }
        };
        // a job that did its work may still be listed as running while it exits
        if state == JobState::Running && target_done {
            state = JobState::Done;
        }
        if state == JobState::TimedOut {
            let limit = match p {
                Some(p) => &p.config.scheduler.time_limit,
                None => &ws.workflow.workflow.scheduler.time_limit,
            };
            // Slurm reads a bare number as minutes
            let unit = if limit.contains(':') { "" } else { " min" };
            detail = format!("past its time limit {limit}{unit}");
        }
        match &state {
            JobState::Failed => {
                if let Some(l) = first_error_line(&log) {
                    detail = l;
                }
            }
            JobState::TimedOut | JobState::Cancelled | JobState::Other(_) if p.is_some() => {
                let p = p.expect("a point");
                let ck = ws
                    .point_dir(p)
                    .join("run")
                    .join(crate::engine::native::CHECKPOINT_FILE);
                let how = if ws.state(Some(p), Stage::Run).is_done() {
                    "its run is done; a resubmission goes on from there"
                } else if ck.exists() {
                    "a resubmission resumes the run from run/checkpoint.dem"
                } else {
                    "a resubmission starts the run again (no checkpoint: set run.restart_interval)"
                };
                if !detail.is_empty() {
                    detail.push_str("; ");
                }
                detail.push_str(how);
            }
            _ => {}
        }
        out.insert(whose, Job { id, state, detail });
    }
    out
}

/// The node and pid a point's last job ran on, from `.state/run.slurm-node`: (job id, owner).
fn job_node(ws: &Workspace, p: &Point) -> Option<(String, String, u32)> {
    let s = std::fs::read_to_string(ws.state_path(Some(p), Stage::Run, "slurm-node")).ok()?;
    let mut f = s.split_whitespace();
    Some((f.next()?.into(), f.next()?.into(), f.next()?.parse().ok()?))
}

/// Whether a `running` marker (or lock) of `p` was left by its job `job`, which Slurm says has
/// ended: the marker's host and pid are those the job ran with. On another node the marker
/// cannot be checked against the process table, so this is how it is known to be stale.
pub fn left_by_ended_job(ws: &Workspace, p: &Point, job: &Job, owner: &Owner) -> bool {
    !job.state.alive()
        && job_node(ws, p)
            .is_some_and(|(id, host, pid)| id == job.id && host == owner.host && pid == owner.pid)
}

/// Remove the running markers and the point lock that an ended job left on another node.
fn clear_stale(ws: &Workspace, p: &Point, job: &Job) -> anyhow::Result<()> {
    let dir = ws.point_dir(p);
    let mut paths: Vec<PathBuf> = Stage::POINT
        .iter()
        .map(|&st| ws.state_path(Some(p), st, "running"))
        .collect();
    paths.push(dir.join(".shaker.lock"));
    for path in paths {
        if let Some(o) = Owner::read(&path) {
            if o.host != hostname() && left_by_ended_job(ws, p, job, &o) {
                std::fs::remove_file(&path)?;
            }
        }
    }
    Ok(())
}

/// What a submission did for one point or the report.
#[derive(Debug, Clone, PartialEq)]
pub enum Submitted {
    /// Script written and submitted: the new job id.
    Job(String),
    /// Script written only (`--no-submit`).
    Written,
    /// Its job is still pending or running: left alone.
    Queued(Job),
    /// Nothing to do: the target is done.
    Done,
}

/// One line of `submit_all`'s answer.
#[derive(Debug, Clone)]
pub struct Submission {
    /// Point id, or `None` for the report.
    pub point: Option<String>,
    pub script: PathBuf,
    pub what: Submitted,
    /// The jobs the report job waits for.
    pub after: Vec<String>,
}

fn sbatch(dir: &Path, script: &Path) -> anyhow::Result<String> {
    let o = crate::spawn::command("sbatch")
        .arg("--chdir")
        .arg(dir)
        .arg(script)
        .output()
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot run sbatch ({e}); is Slurm installed? use --no-submit to only write the scripts"
            )
        })?;
    if !o.status.success() {
        anyhow::bail!(
            "sbatch refused {}: {}",
            script.display(),
            String::from_utf8_lossy(&o.stderr).trim()
        );
    }
    let text = String::from_utf8_lossy(&o.stdout);
    Ok(text
        .split_whitespace()
        .last()
        .filter(|w| w.chars().all(|c| c.is_ascii_digit()))
        .ok_or_else(|| anyhow::anyhow!("unexpected sbatch output: {}", text.trim()))?
        .to_string())
}

/// Write (and unless `no_submit`, submit) the scripts of every point not yet fitted whose job
/// is not still queued or running, then the report's, depending on the point jobs in the queue
/// (`afterok`). A report job still waiting for other jobs than those is cancelled and replaced.
pub fn submit_all(ws: &mut Workspace, opts: &SlurmOptions) -> anyhow::Result<Vec<Submission>> {
    let points = ws.points.clone();
    let known = if opts.no_submit {
        BTreeMap::new()
    } else {
        jobs(ws)
    };
    let mut out = Vec::new();
    let mut after = Vec::new();
    let mut submitted_any = false;
    for p in &points {
        let dir = ws.point_dir(p);
        let script = dir.join("job.sbatch");
        let job = known.get(&Some(p.id.clone()));
        let what = if ws.state(Some(p), Stage::Fit).is_done() {
            Submitted::Done
        } else if let Some(j) = job.filter(|j| j.state.alive()) {
            after.push(j.id.clone());
            Submitted::Queued(j.clone())
        } else {
            if let Some(j) = job {
                clear_stale(ws, p, j)?;
            }
            write_atomic(&script, sbatch_script(ws, p, &opts.shaker_exe).as_bytes())?;
            if opts.no_submit {
                Submitted::Written
            } else {
                let id = sbatch(&dir, &script)?;
                write_atomic(&job_file(ws, Some(p)), id.as_bytes())?;
                after.push(id.clone());
                submitted_any = true;
                Submitted::Job(id)
            }
        };
        out.push(Submission {
            point: Some(p.id.clone()),
            script,
            what,
            after: vec![],
        });
    }
    let script = ws.dir.join("report.sbatch");
    let report_done = ws.state(None, Stage::Report).is_done();
    let what = match known.get(&None) {
        _ if report_done && !submitted_any => Submitted::Done,
        Some(j) if j.state.alive() && !submitted_any => Submitted::Queued(j.clone()),
        old => {
            if let Some(j) = old.filter(|j| j.state.alive()) {
                // it waits for jobs that were replaced: cancel it (our own recorded job)
                let _ = crate::spawn::command("scancel").arg(&j.id).status();
            }
            write_atomic(
                &script,
                report_script(ws, &opts.shaker_exe, &after).as_bytes(),
            )?;
            if opts.no_submit {
                Submitted::Written
            } else {
                let id = sbatch(&ws.dir, &script)?;
                write_atomic(&job_file(ws, None), id.as_bytes())?;
                Submitted::Job(id)
            }
        }
    };
    out.push(Submission {
        point: None,
        script,
        what,
        after,
    });
    Ok(out)
}

/// The state label a point's stage shows with its job known: a `running` marker left by a job
/// that Slurm says has ended reads `interrupted` (on another node it cannot be checked).
pub fn stage_label(ws: &Workspace, p: &Point, state: &TargetState, job: Option<&Job>) -> String {
    match (state, job) {
        (TargetState::Running(o), Some(j)) if left_by_ended_job(ws, p, j, o) => {
            "interrupted".into()
        }
        _ => state.label().into(),
    }
}

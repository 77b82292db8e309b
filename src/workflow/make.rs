//! `shaker make`: plan the stale targets, run them (points in parallel within a core budget),
//! stamp what finished, record what failed.

use super::lock::{Owner, WorkspaceLock};
use super::plan::{Stage, TargetState, Workspace};
use super::stages;
use super::stamp::{add_made, list_files, record_failure, write_atomic, Stamp};
use crate::config::Point;
use anyhow::Context;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::collections::{BTreeMap, VecDeque};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex};

/// Options of `shaker make`.
#[derive(Debug, Clone, Default)]
pub struct MakeOptions {
    /// Targets: a stage name (`run`: every point up to its run), a point id (all its stages), or
    /// `ID:STAGE`. Empty: everything including the report.
    pub targets: Vec<String>,
    /// Core budget: points run in parallel while the sum of their ranks fits in it.
    pub jobs: usize,
    /// Print what would run and why; run nothing.
    pub dry_run: bool,
    /// Keep going past a failed point.
    pub keep_going: bool,
    /// Wait for the workspace lock instead of refusing.
    pub wait: bool,
    /// Lock only the points being made (scheduler jobs of one point each), not the workspace.
    pub point_lock: bool,
}

/// What a make did (or, dry, would do).
#[derive(Debug, Clone, Default)]
pub struct MakeSummary {
    /// (point id or `-` for the report, stage, reason) of every target run or to run.
    pub planned: Vec<(String, Stage, String)>,
    /// Targets that finished.
    pub ran: Vec<(String, Stage)>,
    /// Targets that failed, with their error.
    pub failed: Vec<(String, Stage, String)>,
}

/// A planned target with its precomputed inputs.
struct Job {
    stage: Stage,
    inputs: BTreeMap<String, String>,
}

fn reason(state: &TargetState) -> String {
    match state {
        TargetState::Missing => "never built".into(),
        TargetState::Stale(why) => format!("changed: {}", why.join(", ")),
        TargetState::Interrupted(o) => format!(
            "interrupted (pid {} on {} since {})",
            o.pid, o.host, o.started
        ),
        TargetState::Failed(e) => format!("failed before: {e}"),
        TargetState::Running(o) => format!("running in pid {} on {}", o.pid, o.host),
        TargetState::Done => "up to date".into(),
    }
}

/// Which (point, last stage) pairs the targets ask for, and whether the report is wanted.
fn select(ws: &Workspace, targets: &[String]) -> anyhow::Result<(Vec<(usize, Stage)>, bool)> {
    if targets.is_empty() {
        return Ok((
            (0..ws.points.len()).map(|i| (i, Stage::Fit)).collect(),
            true,
        ));
    }
    let mut goal: BTreeMap<usize, Stage> = BTreeMap::new();
    let mut report = false;
    let mut want = |i: usize, s: Stage| {
        let e = goal.entry(i).or_insert(s);
        *e = (*e).max(s);
    };
    for t in targets {
        let (id, stage) = match t.split_once(':') {
            Some((id, st)) => (Some(id), Some(st)),
            None if Stage::parse(t).is_some() => (None, Some(t.as_str())),
            None => (Some(t.as_str()), None),
        };
        let stage = match stage {
            Some(s) => Some(Stage::parse(s).ok_or_else(|| {
                anyhow::anyhow!(
                    "unknown stage `{s}` in target `{t}` (stages: deck, run, spectra, fit, report)"
                )
            })?),
            None => None,
        };
        if stage == Some(Stage::Report) {
            report = true;
        }
        let last = stage.unwrap_or(Stage::Fit).min(Stage::Fit);
        match id {
            None => (0..ws.points.len()).for_each(|i| want(i, last)),
            Some(id) => {
                let i = ws.points.iter().position(|p| p.id == id).ok_or_else(|| {
                    let ids: Vec<&str> = ws.points.iter().map(|p| p.id.as_str()).take(20).collect();
                    anyhow::anyhow!(
                        "no point `{id}` in this workflow (points: {})",
                        ids.join(", ")
                    )
                })?;
                want(i, last);
            }
        }
    }
    Ok((goal.into_iter().collect(), report))
}

/// Slots of a core budget, shared by the worker threads.
struct Slots {
    free: Mutex<usize>,
    cv: Condvar,
}

impl Slots {
    fn take(&self, n: usize) {
        let mut free = self.free.lock().expect("slots lock");
        while *free < n {
            free = self.cv.wait(free).expect("slots lock");
        }
        *free -= n;
    }
    fn give(&self, n: usize) {
        *self.free.lock().expect("slots lock") += n;
        self.cv.notify_all();
    }
}

/// Run one target: running marker, the stage, then the stamp (or the failure record).
fn execute(
    ws: &Workspace,
    p: Option<&Point>,
    job: &Job,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<()> {
    let running = ws.state_path(p, job.stage, "running");
    let failed = ws.state_path(p, job.stage, "failed");
    let base = p.map(|p| ws.point_dir(p)).unwrap_or_else(|| ws.dir.clone());
    // what the stage makes is recorded, so `clean` removes that and nothing else
    let scope = PathBuf::from(if p.is_some() { "" } else { "report" });
    let before = list_files(&base, &scope);
    let result = write_atomic(&running, serde_json::to_string(&Owner::me())?.as_bytes())
        .with_context(|| format!("writing {}", running.display()))
        .and_then(|()| {
            let _ = std::fs::remove_file(&failed);
            stages::run(ws, p, job.stage, &base, bar)
        })
        .and_then(|()| {
            let stamp = Stamp::new(job.inputs.clone(), &base, &job.stage.outputs())?;
            stamp.write(&ws.stamp_path(p, job.stage))?;
            Ok(())
        });
    let made = list_files(&base, &scope)
        .difference(&before)
        .cloned()
        .collect();
    add_made(&ws.state_path(p, job.stage, "made"), &base, &made);
    if let Err(e) = &result {
        record_failure(&running, &failed, &format!("{e:#}\n"));
    }
    let _ = std::fs::remove_file(&running);
    result
}

/// Make the targets of a workspace.
pub fn make(ws: &mut Workspace, opts: &MakeOptions) -> anyhow::Result<MakeSummary> {
    let _lock = workspace_lock(ws, opts)?;
    let (goals, want_report) = select(ws, &opts.targets)?;
    let mut summary = MakeSummary::default();
    let queue = plan_points(ws, &goals, &mut summary)?;
    let report_state = want_report.then(|| ws.state(None, Stage::Report));
    if let Some(st) = report_state.as_ref().filter(|st| !st.is_done()) {
        summary
            .planned
            .push(("-".into(), Stage::Report, reason(st)));
    }
    if opts.dry_run {
        return Ok(summary);
    }
    let _point_locks: Vec<WorkspaceLock> = if opts.point_lock {
        queue
            .iter()
            .map(|(i, _)| WorkspaceLock::acquire(&ws.point_dir(&ws.points[*i])))
            .collect::<Result<_, _>>()?
    } else {
        vec![]
    };
    let (ran, failed) = run_points(ws, queue, opts);
    summary.ran = ran;
    summary.failed = failed;
    if let Some(st) = report_state {
        make_report(ws, &st, &mut summary);
    }
    Ok(summary)
}

/// The workspace lock of a make (none for a dry run, or with per-point locks).
fn workspace_lock(ws: &Workspace, opts: &MakeOptions) -> anyhow::Result<Option<WorkspaceLock>> {
    Ok(if opts.dry_run || opts.point_lock {
        None
    } else if opts.wait {
        Some(WorkspaceLock::acquire_wait(&ws.dir)?)
    } else {
        Some(WorkspaceLock::acquire(&ws.dir)?)
    })
}

/// Per goal point, every target of its chain up to the goal that is not done (recorded in
/// `summary.planned`); a target another process is building is an error.
fn plan_points(
    ws: &mut Workspace,
    goals: &[(usize, Stage)],
    summary: &mut MakeSummary,
) -> anyhow::Result<VecDeque<(usize, Vec<Job>)>> {
    let mut queue = VecDeque::new();
    for &(i, last) in goals {
        let p = ws.points[i].clone();
        let mut jobs = Vec::new();
        for stage in Stage::POINT.into_iter().filter(|s| *s <= last) {
            let state = ws.state(Some(&p), stage);
            if let TargetState::Running(o) = &state {
                anyhow::bail!(
                    "point {} stage {} is being built by pid {} on {}",
                    p.id,
                    stage.name(),
                    o.pid,
                    o.host
                );
            }
            if !state.is_done() {
                summary.planned.push((p.id.clone(), stage, reason(&state)));
                jobs.push(Job {
                    stage,
                    inputs: ws.inputs(&p, stage),
                });
            }
        }
        if !jobs.is_empty() {
            queue.push_back((i, jobs));
        }
    }
    Ok(queue)
}

/// Targets built, and targets failed with their error.
type Outcome = (Vec<(String, Stage)>, Vec<(String, Stage, String)>);

/// The overall progress bar of a sweep (drawn on a terminal only).
fn sweep_bars(n_jobs: usize) -> (MultiProgress, ProgressBar) {
    let multi = MultiProgress::with_draw_target(if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let overall = multi.add(ProgressBar::new(n_jobs as u64));
    overall.set_style(
        ProgressStyle::with_template(
            "{prefix:>8} [{bar:30}] {pos}/{len} targets {elapsed_precise}",
        )
        .expect("template")
        .progress_chars("=> "),
    );
    overall.set_prefix("sweep");
    (multi, overall)
}

/// Build the queued points' targets on `opts.jobs` cores: each worker takes the next point,
/// waits for the cores of its MPI ranks, and builds its targets in order; a failure stops the
/// point (and, without `keep_going`, the sweep).
fn run_points(ws: &Workspace, queue: VecDeque<(usize, Vec<Job>)>, opts: &MakeOptions) -> Outcome {
    let budget = opts.jobs.max(1);
    let n_jobs: usize = queue.iter().map(|(_, j)| j.len()).sum();
    let (multi, overall) = sweep_bars(n_jobs);
    let slots = Slots {
        free: Mutex::new(budget),
        cv: Condvar::new(),
    };
    let queue = Mutex::new(queue);
    let stop = AtomicBool::new(false);
    let outcome = Mutex::new((Vec::new(), Vec::new()));
    std::thread::scope(|scope| {
        for _ in 0..budget.min(n_jobs.max(1)) {
            scope.spawn(|| loop {
                if stop.load(Ordering::SeqCst) {
                    return;
                }
                let Some((i, jobs)) = queue.lock().expect("queue").pop_front() else {
                    return;
                };
                let p = &ws.points[i];
                let need = (p.config.run.mpi_ranks as usize).clamp(1, budget);
                slots.take(need);
                let ok = run_point(ws, p, &jobs, &multi, &overall, &outcome);
                if !ok && !opts.keep_going {
                    stop.store(true, Ordering::SeqCst);
                }
                slots.give(need);
            });
        }
    });
    overall.finish_and_clear();
    outcome.into_inner().expect("outcome")
}

/// Build the targets `jobs` of point `p` in order under a spinner; false at the first failure.
fn run_point(
    ws: &Workspace,
    p: &Point,
    jobs: &[Job],
    multi: &MultiProgress,
    overall: &ProgressBar,
    outcome: &Mutex<Outcome>,
) -> bool {
    let quiet_log = !std::io::stderr().is_terminal();
    let bar = multi.add(ProgressBar::new_spinner());
    bar.set_style(ProgressStyle::with_template("{prefix:>8} {spinner} {msg}").expect("template"));
    bar.set_prefix(p.id.chars().take(24).collect::<String>());
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    let mut ok = true;
    for job in jobs {
        bar.set_message(job.stage.name());
        let t0 = std::time::Instant::now();
        match execute(ws, Some(p), job, Some(&bar)) {
            Ok(()) => {
                outcome
                    .lock()
                    .expect("outcome")
                    .0
                    .push((p.id.clone(), job.stage));
                if quiet_log {
                    eprintln!(
                        "shaker: {} {} done ({:.1} s)",
                        p.id,
                        job.stage.name(),
                        t0.elapsed().as_secs_f64()
                    );
                }
                overall.inc(1);
            }
            Err(e) => {
                let msg = format!("{e:#}");
                let _ = multi.println(format!(
                    "shaker: {} {} FAILED: {}",
                    p.id,
                    job.stage.name(),
                    msg.lines().next().unwrap_or("")
                ));
                outcome
                    .lock()
                    .expect("outcome")
                    .1
                    .push((p.id.clone(), job.stage, msg));
                ok = false;
                break;
            }
        }
    }
    bar.finish_and_clear();
    ok
}

/// The report, when it is out of date, nothing failed and every point's fit is done.
fn make_report(ws: &mut Workspace, state: &TargetState, summary: &mut MakeSummary) {
    let all_fit = ws
        .points
        .clone()
        .iter()
        .all(|p| ws.state(Some(p), Stage::Fit).is_done());
    if state.is_done() || !summary.failed.is_empty() || !all_fit {
        return;
    }
    let job = Job {
        stage: Stage::Report,
        inputs: ws.report_inputs(),
    };
    match execute(ws, None, &job, None) {
        Ok(()) => summary.ran.push(("-".into(), Stage::Report)),
        Err(e) => summary
            .failed
            .push(("-".into(), Stage::Report, format!("{e:#}"))),
    }
}

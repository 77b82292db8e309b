use crate::workflow::{self, MakeOptions, SlurmOptions, Stage, Submitted, Workspace};
use std::path::PathBuf;

/// `shaker make`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workflow TOML file.
    pub workflow: PathBuf,
    /// Targets: a stage (deck, run, spectra, fit, report), a point id, or ID:STAGE. Default: all.
    pub targets: Vec<String>,
    /// Core budget: points run in parallel while their MPI ranks fit in it.
    #[arg(short = 'j', long, default_value_t = 1)]
    pub jobs: usize,
    /// Print what would run and why.
    #[arg(short = 'n', long)]
    pub dry_run: bool,
    /// Keep going past a failed point.
    #[arg(short = 'k', long)]
    pub keep_going: bool,
    /// Wait for another shaker on the same workspace instead of refusing.
    #[arg(long)]
    pub wait: bool,
    /// Lock only the points being made (used by scheduler jobs).
    #[arg(long)]
    pub point_lock: bool,
    /// Run the points as cluster jobs instead of locally.
    #[arg(long, value_parser = ["slurm"])]
    pub scheduler: Option<String>,
    /// With --scheduler: write the job scripts without submitting them (the report's script
    /// then has no dependency: submit it after the points' jobs succeed).
    #[arg(long)]
    pub no_submit: bool,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let mut ws = Workspace::open(&a.workflow)?;
    if a.scheduler.is_some() {
        let opts = SlurmOptions {
            no_submit: a.no_submit,
            shaker_exe: std::env::current_exe()?,
        };
        for s in workflow::submit_all(&mut ws, &opts)? {
            let who = s.point.as_deref().unwrap_or("report");
            let after = match s.after.as_slice() {
                [] => String::new(),
                ids => format!(", after {} succeed", ids.join(", ")),
            };
            let script = s.script.display();
            match (&s.what, s.point.is_some()) {
                (Submitted::Job(j), true) => println!("{who}: submitted job {j} ({script})"),
                (Submitted::Job(j), false) => {
                    println!("{who}: submitted job {j} ({script}{after})")
                }
                (Submitted::Written, _) => println!("{who}: wrote {script}"),
                (Submitted::Queued(j), _) => {
                    println!("{who}: {}, not submitted again", j.describe())
                }
                (Submitted::Done, _) => println!("{who}: done, nothing to submit"),
            }
        }
        return Ok(());
    }
    let opts = MakeOptions {
        targets: a.targets,
        jobs: a.jobs,
        dry_run: a.dry_run,
        keep_going: a.keep_going,
        wait: a.wait,
        point_lock: a.point_lock,
    };
    let s = workflow::make(&mut ws, &opts)?;
    if a.dry_run {
        if s.planned.is_empty() {
            println!("nothing to do: every target is up to date");
        }
        for (id, st, why) in &s.planned {
            println!("would run {id} {}: {why}", st.name());
        }
        return Ok(());
    }
    if s.planned.is_empty() {
        println!("nothing to do: every target is up to date");
    } else {
        println!("ran {} target(s), {} failed", s.ran.len(), s.failed.len());
    }
    for (id, st, e) in &s.failed {
        eprintln!("FAILED {id} {}: {e}", st.name());
    }
    if !s.failed.is_empty() {
        anyhow::bail!("{} target(s) failed", s.failed.len());
    }
    Ok(())
}

/// `shaker status`.
#[derive(Debug, clap::Args)]
pub struct StatusArgs {
    /// Workflow TOML file.
    pub workflow: PathBuf,
    /// One JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

pub fn status(a: StatusArgs) -> anyhow::Result<()> {
    let mut ws = Workspace::open(&a.workflow)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&workflow::status_json(&mut ws))?
        );
    } else {
        print!("{}", workflow::status_table(&mut ws));
    }
    Ok(())
}

/// `shaker clean`.
#[derive(Debug, clap::Args)]
pub struct CleanArgs {
    /// Workflow TOML file.
    pub workflow: PathBuf,
    /// Remove this stage and everything after it (default: everything).
    #[arg(long)]
    pub stage: Option<String>,
}

pub fn clean(a: CleanArgs) -> anyhow::Result<()> {
    let ws = Workspace::open(&a.workflow)?;
    let stage = match a.stage.as_deref() {
        Some(s) => Some(Stage::parse(s).ok_or_else(|| {
            anyhow::anyhow!("unknown stage `{s}` (deck, run, spectra, fit, report)")
        })?),
        None => None,
    };
    let _lock = workflow::WorkspaceLock::acquire(&ws.dir)?;
    let removed = workflow::clean(&ws, stage)?;
    println!("removed {} path(s)", removed.len());
    Ok(())
}

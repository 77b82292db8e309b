//! The make-style driver: per sweep point a chain of file targets
//! `deck -> run -> spectra -> fit`, then one `report` over the sweep. Each target has a stamp
//! holding the content hash of its inputs (config sections, upstream hashes, tool and engine
//! identity); a target reruns only when that hash changes or an output went missing.
//! A workspace lock keeps two `shaker make` apart; `running` markers with pid and host tell a
//! live run from an interrupted one. The engine's `run` includes turning its raw output into
//! `/series` (the engine contract, see `engine`), so the architecture's `series` step is part of
//! the `run` target.

mod clean;
mod lock;
mod make;
mod plan;
mod slurm;
pub mod stages;
mod stamp;
mod status;

pub use clean::clean;
pub use lock::{hostname, LockError, Owner, WorkspaceLock};
pub use make::{make, MakeOptions, MakeSummary};
pub use plan::{Stage, TargetState, Workspace};
pub use slurm::{
    jobs, report_script, sbatch_script, shell_quote, submit_all, Job, JobState, SlurmOptions,
    Submission, Submitted,
};
pub use stamp::{combine, hash_of, write_atomic, Stamp};
pub use status::{status_json, status_table, StatusRow};

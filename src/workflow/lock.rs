//! Exclusive workspace lock and per-target "running" markers, both recording the process's
//! identity (host, pid, and the pid's start time and boot from /proc) so that a marker or lock
//! left by a dead process is recognised as stale (interrupted), also when its pid has since
//! been reused by another process (a lock naming pid 1 does not block `make`).
//!
//! The lock is written whole under a temporary name and hard-linked to `.shaker.lock`: the
//! link fails when the lock exists (O_EXCL semantics), so creating and writing it are one
//! atomic step and no process ever sees an empty or partial lock.

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Who holds a lock or runs a target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Owner {
    pub pid: u32,
    pub host: String,
    pub started: String,
    /// Start time of the pid in clock ticks since boot (field 22 of /proc/PID/stat); absent in
    /// records of shaker 0.2.1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_ticks: Option<u64>,
    /// The kernel's boot id (/proc/sys/kernel/random/boot_id): ticks count from this boot.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boot_id: Option<String>,
}

/// Fields of /proc/PID/stat after the command name: (state, start time in ticks).
fn proc_stat(pid: u32) -> Option<(char, Option<u64>)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // the command name (field 2) is in parentheses and may hold spaces or parentheses
    let rest = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let state = fields.first()?.chars().next()?;
    // field 3 is the state; field 22 is starttime
    Some((state, fields.get(19).and_then(|f| f.parse().ok())))
}

fn boot_id() -> Option<String> {
    std::fs::read_to_string("/proc/sys/kernel/random/boot_id")
        .ok()
        .map(|s| s.trim().to_string())
}

/// This machine's host name.
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_else(|_| "unknown".into())
}

impl Owner {
    pub fn me() -> Self {
        let pid = std::process::id();
        Self {
            pid,
            host: hostname(),
            started: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
            start_ticks: proc_stat(pid).and_then(|(_, t)| t),
            boot_id: boot_id(),
        }
    }

    /// Whether the owner process still runs: on this host, the pid exists, is no zombie and is
    /// the same process (its start time and the boot are the recorded ones; a record without
    /// them, from 0.2.1, must name a process called `shaker...`). On another host this cannot
    /// be known: assume it does.
    pub fn alive(&self) -> bool {
        if self.host != hostname() {
            return true;
        }
        let Some((state, ticks)) = proc_stat(self.pid) else {
            return false;
        };
        if state == 'Z' || state == 'X' {
            return false;
        }
        if self.boot_id.is_some() && self.boot_id != boot_id() {
            return false;
        }
        match self.start_ticks {
            Some(t) => ticks == Some(t),
            None => std::fs::read_to_string(format!("/proc/{}/comm", self.pid))
                .is_ok_and(|c| c.trim_start().starts_with("shaker")),
        }
    }

    pub fn read(path: &Path) -> Option<Self> {
        serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
    }
}

/// An exclusive lock on a workspace, released on drop.
#[derive(Debug)]
pub struct WorkspaceLock {
    path: PathBuf,
}

/// Why the lock could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    #[error("workspace {dir} is in use by shaker pid {} on {} since {}; wait for it, or use --wait", .owner.pid, .owner.host, .owner.started)]
    Busy { dir: String, owner: Owner },
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
}

impl WorkspaceLock {
    /// Take the lock of `workspace`; a lock left by a dead process on this host (or by a pid now
    /// reused by another process) is taken over.
    pub fn acquire(workspace: &Path) -> Result<Self, LockError> {
        std::fs::create_dir_all(workspace)
            .map_err(|e| LockError::Io(workspace.display().to_string(), e))?;
        let path = workspace.join(".shaker.lock");
        let tmp = workspace.join(format!(".shaker.lock.tmp-{}", std::process::id()));
        let io = |p: &Path, e| LockError::Io(p.display().to_string(), e);
        let me = serde_json::to_string(&Owner::me()).expect("serialisable");
        std::fs::File::create(&tmp)
            .and_then(|mut f| f.write_all(me.as_bytes()).and_then(|()| f.sync_all()))
            .map_err(|e| {
                let _ = std::fs::remove_file(&tmp);
                io(&tmp, e)
            })?;
        let result = (|| {
            for _ in 0..3 {
                match std::fs::hard_link(&tmp, &path) {
                    Ok(()) => return Ok(Self { path: path.clone() }),
                    Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                        match Owner::read(&path) {
                            Some(owner) if owner.alive() => {
                                return Err(LockError::Busy {
                                    dir: workspace.display().to_string(),
                                    owner,
                                })
                            }
                            // stale (dead owner, reused pid) or not a lock: set aside, retry
                            _ => remove_stale(&path),
                        }
                    }
                    Err(e) => return Err(io(&path, e)),
                }
            }
            Err(io(&path, std::io::Error::other("could not take the lock")))
        })();
        let _ = std::fs::remove_file(&tmp);
        result
    }

    /// Take the lock, waiting (polling every 0.5 s) while another live process holds it.
    pub fn acquire_wait(workspace: &Path) -> Result<Self, LockError> {
        loop {
            match Self::acquire(workspace) {
                Err(LockError::Busy { .. }) => {
                    std::thread::sleep(std::time::Duration::from_millis(500))
                }
                other => return other,
            }
        }
    }
}

/// Remove a stale lock without removing a live one that another process may have created
/// since it was judged stale: rename it aside (atomic), and put it back if it is alive.
fn remove_stale(path: &Path) {
    let aside = path.with_file_name(format!(".shaker.lock.stale-{}", std::process::id()));
    if std::fs::rename(path, &aside).is_ok() {
        if Owner::read(&aside).is_some_and(|o| o.alive()) {
            let _ = std::fs::hard_link(&aside, path);
        }
        let _ = std::fs::remove_file(&aside);
    }
}

impl Drop for WorkspaceLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

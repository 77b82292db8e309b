//! Exclusive workspace lock and per-target "running" markers, both recording pid and host so
//! that a marker or lock left by a dead process is recognised as stale (interrupted).

use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Who holds a lock or runs a target.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Owner {
    pub pid: u32,
    pub host: String,
    pub started: String,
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
        Self {
            pid: std::process::id(),
            host: hostname(),
            started: humantime::format_rfc3339_seconds(std::time::SystemTime::now()).to_string(),
        }
    }

    /// Whether the owner process still runs. On another host this cannot be known: assume it does.
    pub fn alive(&self) -> bool {
        if self.host != hostname() {
            return true;
        }
        match std::fs::read_to_string(format!("/proc/{}/stat", self.pid)) {
            // a zombie (state Z) has exited
            Ok(stat) => !stat
                .rsplit(')')
                .next()
                .unwrap_or("")
                .trim_start()
                .starts_with('Z'),
            Err(_) => false,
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
    /// Take the lock of `workspace`; a lock left by a dead process on this host is taken over.
    pub fn acquire(workspace: &Path) -> Result<Self, LockError> {
        std::fs::create_dir_all(workspace)
            .map_err(|e| LockError::Io(workspace.display().to_string(), e))?;
        let path = workspace.join(".shaker.lock");
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let me = serde_json::to_string(&Owner::me()).expect("serialisable");
                    f.write_all(me.as_bytes())
                        .map_err(|e| LockError::Io(path.display().to_string(), e))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => match Owner::read(&path)
                {
                    Some(owner) if owner.alive() => {
                        return Err(LockError::Busy {
                            dir: workspace.display().to_string(),
                            owner,
                        })
                    }
                    // stale (dead owner) or unreadable (crashed while writing): remove and retry
                    _ => {
                        let _ = std::fs::remove_file(&path);
                    }
                },
                Err(e) => return Err(LockError::Io(path.display().to_string(), e)),
            }
        }
        Err(LockError::Io(
            path.display().to_string(),
            std::io::Error::other("could not take the lock"),
        ))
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

impl Drop for WorkspaceLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

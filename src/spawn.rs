//! Child processes that inherit standard input, output and error only.
//!
//! HDF5 opens its files without close-on-exec and holds a `flock` on each open file. A child
//! forked while any thread of shaker has an HDF5 file open (`shaker make -j 2`: one point writes
//! its `series.h5` while the other starts `lmp`; `report --validate`: the native engine writes
//! while LAMMPS starts) inherits that descriptor, and with it the lock, for its whole life: the
//! next open of the file fails with "unable to lock file, errno = 11" for as long as the child
//! runs, hours for a LAMMPS run. Every command shaker starts is built here, and marks every
//! descriptor above 2 close-on-exec in the child before `exec`.

use std::ffi::OsStr;
use std::os::unix::process::CommandExt;
use std::process::Command;

/// `Command::new(program)` whose child inherits no descriptor but 0, 1 and 2.
pub fn command(program: impl AsRef<OsStr>) -> Command {
    let mut c = Command::new(program);
    // SAFETY: the closure runs in the child between fork and exec and makes only
    // async-signal-safe system calls (close_range, getrlimit, fcntl); it allocates nothing.
    unsafe {
        c.pre_exec(|| {
            mark_inherited_descriptors_cloexec();
            Ok(())
        });
    }
    c
}

/// Sets FD_CLOEXEC on every descriptor from 3 up: one `close_range(3, ~0, CLOSE_RANGE_CLOEXEC)`
/// (Linux 5.11), else `fcntl` on each descriptor below the soft limit (capped at 2^16).
/// The pipe std uses to report a failed `exec` is close-on-exec already, so it keeps working.
fn mark_inherited_descriptors_cloexec() {
    // SAFETY: plain system calls on integers; failures are handled by the fallback.
    unsafe {
        let r = libc::syscall(
            libc::SYS_close_range,
            3 as libc::c_uint,
            libc::c_uint::MAX,
            libc::CLOSE_RANGE_CLOEXEC,
        );
        if r == 0 {
            return;
        }
        let mut lim = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        let top = if libc::getrlimit(libc::RLIMIT_NOFILE, &mut lim) == 0 {
            lim.rlim_cur.min(1 << 16) as libc::c_int
        } else {
            1024
        };
        for fd in 3..top {
            let flags = libc::fcntl(fd, libc::F_GETFD);
            if flags >= 0 {
                libc::fcntl(fd, libc::F_SETFD, flags | libc::FD_CLOEXEC);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::process::Stdio;

    /// An HDF5 file open while a child starts: with a plain `Command` the child keeps the file's
    /// lock after the parent closed it (the premise: reopening fails), with `command` it does not.
    #[test]
    fn a_child_does_not_keep_an_hdf5_file_locked() {
        let dir = tempfile::tempdir().unwrap();
        let reopen_while_child_runs = |make: fn(&str) -> Command| {
            let path = dir.path().join("f.h5");
            let _ = std::fs::remove_file(&path);
            let file = hdf5::File::create(&path).unwrap();
            let mut child = make("sleep")
                .arg("5")
                .stdout(Stdio::null())
                .spawn()
                .unwrap();
            drop(file);
            let reopened = hdf5::File::open_rw(&path).map(drop);
            child.kill().unwrap();
            child.wait().unwrap();
            reopened
        };
        let plain = reopen_while_child_runs(|p| Command::new(p));
        assert!(
            plain
                .as_ref()
                .is_err_and(|e| e.to_string().contains("lock")),
            "the premise: a plain child keeps the lock ({plain:?})"
        );
        let ours = reopen_while_child_runs(|p| command(p));
        assert!(
            ours.is_ok(),
            "a child of spawn::command kept the lock: {ours:?}"
        );
    }
}

//! Atomic HDF5 files: write under `.<name>.tmp-<pid>`, rename on `commit`. A dropped, uncommitted
//! file is removed, so an interrupted stage never leaves a file under the final name; the
//! temporary files of killed commands (their pid gone) are removed by the next writer of the
//! same target ([`remove_orphans`]). An update (add groups to an existing file) holds an
//! exclusive lock on the file from the copy to the rename, so two commands updating one file
//! at once (`spectra F` and `fit F`) run one after the other and neither drops the other's
//! groups.

use super::{Ctx, Provenance, Result, StoreError};
use std::path::{Path, PathBuf};

/// An HDF5 file being written; visible under its final name only after [`AtomicFile::commit`].
pub struct AtomicFile {
    file: Option<hdf5::File>,
    tmp: PathBuf,
    target: PathBuf,
    /// The update lock, held until commit or drop.
    _lock: Option<std::fs::File>,
}

/// Whether process `pid` is running here (exists and is no zombie).
fn pid_alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit_once(')')
            .is_some_and(|(_, r)| r.trim_start().starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

/// Remove the temporary files `.<name>.tmp-<pid>` of `target` left by killed processes: those whose pid no longer runs. Returns what was removed.
pub fn remove_orphans(target: &Path) -> Vec<PathBuf> {
    let (Some(dir), Some(name)) = (target.parent(), target.file_name()) else {
        return vec![];
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let prefix = format!(".{}.tmp-", name.to_string_lossy());
    let mut removed = vec![];
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let n = e.file_name().to_string_lossy().to_string();
        let Some(pid) = n.strip_prefix(&prefix).and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !pid_alive(pid) && std::fs::remove_file(e.path()).is_ok() {
            removed.push(e.path());
        }
    }
    removed
}

/// Take the exclusive update lock of `target`, waiting for it: an open-file-description
/// record lock (`F_OFD_SETLKW`) on the target itself, independent of the `flock` locks HDF5
/// takes, so no file is left behind. An updater replaces the target by a rename while holding
/// the lock on the old file; a waiter that then gets the old file's lock sees another file under
/// the name and locks that one instead.
fn lock_for_update(target: &Path) -> Result<std::fs::File> {
    use std::os::fd::AsRawFd;
    use std::os::unix::fs::MetadataExt;
    let io = |source| StoreError::Io {
        file: target.display().to_string(),
        source,
    };
    loop {
        let f = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(target)
            .map_err(io)?;
        // SAFETY: a zeroed flock is a valid value; the lock is on a descriptor owned by `f`
        let mut fl: libc::flock = unsafe { std::mem::zeroed() };
        fl.l_type = libc::F_WRLCK as _;
        fl.l_whence = libc::SEEK_SET as _;
        while unsafe { libc::fcntl(f.as_raw_fd(), libc::F_OFD_SETLKW, &mut fl) } != 0 {
            let e = std::io::Error::last_os_error();
            if e.kind() != std::io::ErrorKind::Interrupted {
                return Err(io(e));
            }
        }
        let (held, now) = (
            f.metadata().map_err(io)?,
            std::fs::metadata(target).map_err(io)?,
        );
        if held.dev() == now.dev() && held.ino() == now.ino() {
            return Ok(f);
        }
    }
}

fn tmp_name(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Write `bytes` to `path` atomically: under `.<name>.tmp-<pid>` in the same directory, then
/// renamed, so a reader sees the old file or the whole new one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d)?;
    }
    remove_orphans(path);
    let tmp = tmp_name(path);
    let r = std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

impl AtomicFile {
    /// Start a new file that will replace `target`, stamped with `prov`.
    pub fn create(target: &Path, prov: &Provenance) -> Result<Self> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| StoreError::Io {
                file: dir.display().to_string(),
                source,
            })?;
        }
        remove_orphans(target);
        let tmp = tmp_name(target);
        let file = hdf5::File::create(&tmp).ctx(target, || "create".into())?;
        Self::stamped(file, tmp, target, prov, None)
    }

    /// Start from a copy of an existing file (to add groups to it), with provenance updated:
    /// the original stays untouched until commit.
    pub fn update(target: &Path, prov: &Provenance) -> Result<Self> {
        let lock = lock_for_update(target)?;
        remove_orphans(target);
        let tmp = tmp_name(target);
        std::fs::copy(target, &tmp).map_err(|source| StoreError::Io {
            file: target.display().to_string(),
            source,
        })?;
        let file = hdf5::File::open_rw(&tmp).ctx(target, || "open for update".into())?;
        Self::stamped(file, tmp, target, prov, Some(lock))
    }

    /// Write the provenance into an open temporary file and wrap it.
    fn stamped(
        file: hdf5::File,
        tmp: PathBuf,
        target: &Path,
        prov: &Provenance,
        lock: Option<std::fs::File>,
    ) -> Result<Self> {
        prov.write(&file)
            .ctx(target, || "provenance attributes".into())?;
        Ok(Self {
            file: Some(file),
            tmp,
            target: target.to_path_buf(),
            _lock: lock,
        })
    }

    /// The open file.
    pub fn file(&self) -> &hdf5::File {
        self.file.as_ref().expect("open until commit")
    }

    /// Final path.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Flush, close and rename into place.
    pub fn commit(mut self) -> Result<PathBuf> {
        let file = self.file.take().expect("open until commit");
        file.flush().ctx(&self.target, || "flush".into())?;
        file.close().ctx(&self.target, || "close".into())?;
        std::fs::rename(&self.tmp, &self.target).map_err(|source| StoreError::Io {
            file: self.target.display().to_string(),
            source,
        })?;
        Ok(self.target.clone())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(f) = self.file.take() {
            drop(f);
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

//! Atomic HDF5 files: write under `.<name>.tmp-<pid>`, rename on `commit`. A dropped, uncommitted
//! file is removed, so an interrupted stage never leaves a file under the final name.

use super::{Ctx, Provenance, Result, StoreError};
use std::path::{Path, PathBuf};

/// An HDF5 file being written; visible under its final name only after [`AtomicFile::commit`].
pub struct AtomicFile {
    file: Option<hdf5::File>,
    tmp: PathBuf,
    target: PathBuf,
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
    let tmp = tmp_name(path);
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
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
        let tmp = tmp_name(target);
        let file = hdf5::File::create(&tmp).ctx(target, || "create".into())?;
        Self::stamped(file, tmp, target, prov)
    }

    /// Start from a copy of an existing file (to add groups to it), with provenance updated:
    /// the original stays untouched until commit.
    pub fn update(target: &Path, prov: &Provenance) -> Result<Self> {
        let tmp = tmp_name(target);
        std::fs::copy(target, &tmp).map_err(|source| StoreError::Io {
            file: target.display().to_string(),
            source,
        })?;
        let file = hdf5::File::open_rw(&tmp).ctx(target, || "open for update".into())?;
        Self::stamped(file, tmp, target, prov)
    }

    /// Write the provenance into an open temporary file and wrap it.
    fn stamped(file: hdf5::File, tmp: PathBuf, target: &Path, prov: &Provenance) -> Result<Self> {
        prov.write(&file)
            .ctx(target, || "provenance attributes".into())?;
        Ok(Self {
            file: Some(file),
            tmp,
            target: target.to_path_buf(),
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

//! `/series/<name>` grown incrementally, for long runs: every named series is a chunked,
//! resizable 1-d f64 dataset (attributes as [`write_series`](super::write_series)) in a file
//! kept under an in-progress name (`.<name>.partial` beside the target) until
//! [`SeriesAppender::finish`] renames it into place, so a partial file is never mistaken for a
//! finished one. A resumed run reopens the partial file and cuts every series back to the
//! number of samples its checkpoint knew of ([`SeriesAppender::resume`]), so the finished file
//! equals that of an uninterrupted run. Memory does not depend on the run length: samples are
//! written as they come and HDF5's chunk cache holds one chunk per series.

use super::series::{ensure_group, write_series_attrs};
use super::{Ctx, Provenance, Result, SeriesMeta, StoreError};
use std::path::{Path, PathBuf};

/// Chunk length of appended datasets [samples] (128 KiB per chunk of f64).
pub const APPEND_CHUNK: usize = 16384;

/// One named series of an appendable file.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesSpec {
    pub name: String,
    pub meta: SeriesMeta,
}

/// A series file being written sample by sample.
pub struct SeriesAppender {
    file: Option<hdf5::File>,
    datasets: Vec<hdf5::Dataset>,
    specs: Vec<SeriesSpec>,
    partial: PathBuf,
    target: PathBuf,
    len: usize,
}

/// In-progress name of `target`: `.<file name>.partial` in the same directory.
pub fn partial_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    target.with_file_name(format!(".{name}.partial"))
}

/// A file builder whose chunk cache holds one chunk per dataset (appends touch only the last
/// chunk), so the library's memory does not grow with the file.
fn builder() -> hdf5::FileBuilder {
    let mut b = hdf5::File::with_options();
    b.with_fapl(|p| p.chunk_cache(521, APPEND_CHUNK * 8, 1.0));
    b
}

fn io(path: &Path, source: std::io::Error) -> StoreError {
    StoreError::Io {
        file: path.display().to_string(),
        source,
    }
}

impl SeriesAppender {
    /// Start a new in-progress file for `target` (replacing an old partial one) with empty
    /// series `specs`, stamped with `prov`.
    pub fn create(target: &Path, specs: &[SeriesSpec], prov: &Provenance) -> Result<Self> {
        if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        }
        let partial = partial_path(target);
        let file = builder()
            .create(&partial)
            .ctx(&partial, || "create".into())?;
        prov.write(&file)
            .ctx(&partial, || "provenance attributes".into())?;
        let g = ensure_group(&file, "series").ctx(&partial, || "/series".into())?;
        let mut datasets = Vec::with_capacity(specs.len());
        for s in specs {
            let ds = g
                .new_dataset::<f64>()
                .chunk(APPEND_CHUNK)
                .shape(0..)
                .create(s.name.as_str())
                .ctx(&partial, || format!("/series/{}", s.name))?;
            write_series_attrs(&ds, &s.meta)
                .ctx(&partial, || format!("/series/{} attributes", s.name))?;
            datasets.push(ds);
        }
        // on disk complete from the start: a crash before the first samples leaves a readable file
        file.flush().ctx(&partial, || "flush".into())?;
        Ok(Self {
            file: Some(file),
            datasets,
            specs: specs.to_vec(),
            partial,
            target: target.to_path_buf(),
            len: 0,
        })
    }

    /// Continue the in-progress file of `target` (or, when the run had already finished, a
    /// copy of `target` itself) holding at least `persisted` samples of each of `specs`:
    /// every series is cut back to `persisted` samples. With none persisted nothing of the old
    /// file is kept, so a new one is started, stamped with `prov` (the old one may have been
    /// killed in the middle of a write: HDF5's metadata is then torn, and cutting it back fails
    /// with "addr overflow", seen here in a run killed right after its first checkpoint).
    /// Errors name the file and what differs.
    pub fn resume(
        target: &Path,
        specs: &[SeriesSpec],
        persisted: usize,
        prov: &Provenance,
    ) -> Result<Self> {
        if persisted == 0 {
            return Self::create(target, specs, prov);
        }
        let partial = partial_path(target);
        if !partial.is_file() {
            if !target.is_file() {
                return Err(StoreError::Layout(
                    format!(
                        "the checkpoint counts {persisted} persisted samples but neither this file nor {} exists",
                        target.display()
                    ),
                    partial.display().to_string(),
                ));
            }
            std::fs::copy(target, &partial).map_err(|e| io(target, e))?;
        }
        let file = match builder().open_rw(&partial) {
            Ok(f) => f,
            Err(e) => {
                return Err(StoreError::Hdf5 {
                    file: partial.display().to_string(),
                    what: format!(
                        "open for appending (damaged by a crash during a write? the checkpoint counts {persisted} samples)"
                    ),
                    source: e,
                })
            }
        };
        let mut datasets = Vec::with_capacity(specs.len());
        for s in specs {
            let ds = file
                .dataset(&format!("series/{}", s.name))
                .ctx(&partial, || {
                    format!("/series/{} (expected by the run)", s.name)
                })?;
            let n = ds.size();
            if n < persisted || !ds.is_resizable() {
                return Err(StoreError::Layout(
                    format!(
                        "/series/{} holds {n} samples{}, the checkpoint counts {persisted}",
                        s.name,
                        if ds.is_resizable() {
                            ""
                        } else {
                            " (not resizable)"
                        }
                    ),
                    partial.display().to_string(),
                ));
            }
            ds.resize(persisted).ctx(&partial, || {
                format!(
                    "/series/{}: cutting back to {persisted} (damaged by a crash during a write?)",
                    s.name
                )
            })?;
            datasets.push(ds);
        }
        Ok(Self {
            file: Some(file),
            datasets,
            specs: specs.to_vec(),
            partial,
            target: target.to_path_buf(),
            len: persisted,
        })
    }

    /// Samples written per series.
    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The open in-progress file (to add groups and attributes before [`Self::finish`]).
    pub fn file(&self) -> &hdf5::File {
        self.file.as_ref().expect("open until finish")
    }

    /// The in-progress path.
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Append one slice per series (in the order of the specs, all of one length) and flush
    /// the file to disk (also with no samples: the file on disk is then complete, so a crash
    /// while the caller runs on leaves it readable).
    pub fn append(&mut self, columns: &[Vec<f64>]) -> Result<()> {
        let n = columns.first().map_or(0, Vec::len);
        if columns.len() != self.datasets.len() || columns.iter().any(|c| c.len() != n) {
            return Err(StoreError::Layout(
                format!(
                    "append of {} columns of lengths {:?} to {} series",
                    columns.len(),
                    columns.iter().map(Vec::len).collect::<Vec<_>>(),
                    self.datasets.len()
                ),
                self.partial.display().to_string(),
            ));
        }
        for (c, s) in columns.iter().zip(&self.specs) {
            super::series::check_finite(&format!("/series/{}", s.name), c)
                .ctx(&self.partial, || format!("/series/{}", s.name))?;
        }
        let (a, b) = (self.len, self.len + n);
        for ((ds, c), s) in self.datasets.iter().zip(columns).zip(&self.specs) {
            if n == 0 {
                break;
            }
            ds.resize(b).ctx(&self.partial, || {
                format!("/series/{}: growing to {b}", s.name)
            })?;
            ds.write_slice(c.as_slice(), a..b).ctx(&self.partial, || {
                format!("/series/{} samples {a}..{b}", s.name)
            })?;
        }
        self.len = b;
        if let Some(f) = &self.file {
            f.flush().ctx(&self.partial, || "flush".into())?;
        }
        Ok(())
    }

    /// Stamp the final provenance, close and rename the file to its target name.
    pub fn finish(mut self, prov: &Provenance) -> Result<PathBuf> {
        let file = self.file.take().expect("open until finish");
        prov.write(&file)
            .ctx(&self.partial, || "provenance attributes".into())?;
        self.datasets.clear();
        file.flush().ctx(&self.partial, || "flush".into())?;
        file.close().ctx(&self.partial, || "close".into())?;
        std::fs::rename(&self.partial, &self.target).map_err(|e| io(&self.target, e))?;
        Ok(self.target.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn specs() -> Vec<SeriesSpec> {
        ["omega", "tracer"]
            .iter()
            .map(|n| SeriesSpec {
                name: n.to_string(),
                meta: SeriesMeta {
                    dt: 1e-4,
                    units: "rad/s".into(),
                    ..Default::default()
                },
            })
            .collect()
    }

    fn column(k: usize, n: usize) -> Vec<f64> {
        (0..n).map(|i| (k * 1000 + i) as f64).collect()
    }

    /// A resumed file keeps the persisted samples and continues after them; with none
    /// persisted a file whose metadata a crash tore (a superblock older than the rest) is
    /// started afresh, stamped with the run's provenance; with samples persisted the torn file
    /// is an error naming it.
    #[test]
    fn resume_cuts_back_and_starts_afresh_when_nothing_was_persisted() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("series.h5");
        let prov = Provenance::now().with_seed(17);
        let mut a = SeriesAppender::create(&target, &specs(), &prov).unwrap();
        a.append(&[column(0, 10), column(1, 10)]).unwrap();
        drop(a);
        let mut a = SeriesAppender::resume(&target, &specs(), 6, &prov).unwrap();
        assert_eq!(a.len(), 6);
        a.append(&[column(2, 3), column(3, 3)]).unwrap();
        a.finish(&prov).unwrap();
        let omega = super::super::read_series(&target, "omega").unwrap().values;
        assert_eq!(omega, [&column(0, 10)[..6], &column(2, 3)[..]].concat());

        // a partial file torn by a kill in a write: the superblock (its end of allocation) of
        // the file as created, the rest as after an append
        let mut a = SeriesAppender::create(&target, &specs(), &prov).unwrap();
        let partial = partial_path(&target);
        let created = std::fs::read(&partial).unwrap();
        a.append(&[column(0, 10), column(1, 10)]).unwrap();
        drop(a);
        let mut bytes = std::fs::read(&partial).unwrap();
        assert!(bytes.len() > created.len());
        bytes[..96].copy_from_slice(&created[..96]);
        std::fs::write(&partial, &bytes).unwrap();
        let err = SeriesAppender::resume(&target, &specs(), 4, &prov)
            .err()
            .expect("a torn file with samples to keep");
        assert!(err.to_string().contains(".series.h5.partial"), "{err}");
        let mut a = SeriesAppender::resume(&target, &specs(), 0, &prov).unwrap();
        assert_eq!(a.len(), 0);
        // the new file's provenance is the run's before `finish` stamps it again
        assert_eq!(Provenance::read(a.file()).unwrap().seed, 17);
        a.append(&[column(4, 2), column(5, 2)]).unwrap();
        a.finish(&Provenance::now()).unwrap();
        assert_eq!(
            super::super::read_series(&target, "tracer").unwrap().values,
            column(5, 2)
        );
    }
}

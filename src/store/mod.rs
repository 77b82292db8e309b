//! The HDF5 layout every stage reads and writes (architecture.md), with provenance attributes
//! on every file and atomic writes: a file is built under a temporary name in the same
//! directory and renamed into place only when complete, so no partial file ever carries the
//! final name.
//!
//! ```text
//! /series/<name>          f64[n]   attrs: dt [s], t0 [s], units, source, n_grains
//! /spectra/<name>/{f,S}   f64[m]   attrs: convention, method, window, nperseg, n_segments
//! /msd/<name>/{lag,msd}   f64[k]
//! /fits/<name>/<model>    params, stderr, covariance, objective, frequency range, aic, bic
//! /                       attrs: shaker_version, workflow_hash, engine, engine_version, seed, command, created
//! ```

mod append;
mod atomic;
mod attrs;
mod inspect;
mod provenance;
mod series;

pub use append::{partial_path, SeriesAppender, SeriesSpec, APPEND_CHUNK};
pub use atomic::{remove_orphans, write_atomic, AtomicFile};
pub use attrs::{
    read_attr_f64, read_attr_str, read_attr_u64, write_attr_f64, write_attr_str, write_attr_u64,
};
pub use inspect::inspect;
pub use provenance::Provenance;
pub use series::{
    check_finite, ensure_group, read_series, series_names, write_f64_dataset, write_finite_dataset,
    write_series, Series, SeriesChunks, SeriesMeta, CHUNK,
};

/// Errors of the store, naming the file and the object.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("{file}: {what}: {source}")]
    Hdf5 {
        file: String,
        what: String,
        source: hdf5::Error,
    },
    #[error("{file}: {0}", file = .1)]
    Layout(String, String),
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
}

pub type Result<T> = std::result::Result<T, StoreError>;

/// Attach file and object names to an hdf5 error.
pub(crate) trait Ctx<T> {
    fn ctx(self, file: &std::path::Path, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T> Ctx<T> for hdf5::Result<T> {
    fn ctx(self, file: &std::path::Path, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|source| StoreError::Hdf5 {
            file: file.display().to_string(),
            what: what(),
            source,
        })
    }
}

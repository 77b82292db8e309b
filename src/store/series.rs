//! `/series/<name>`: f64 time series sampled at a constant step, with attributes dt [s], t0 [s],
//! units, source and n_grains. Large series are chunked on write and can be read back in
//! chunks ([`SeriesChunks`]) so that a 10^8-sample series never has to sit in memory whole.

use super::attrs::{
    read_attr_f64, read_attr_str, read_attr_u64, write_attr_f64, write_attr_str, write_attr_u64,
};
use super::{Ctx, Result, StoreError};
use hdf5::Group;
use std::path::Path;

/// Chunk length of datasets written by the tool [samples].
pub const CHUNK: usize = 1 << 16;

/// Attributes of a series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SeriesMeta {
    /// Sampling step [s].
    pub dt: f64,
    /// Time of the first sample [s].
    pub t0: f64,
    /// Units of the values, e.g. `rad/s`.
    pub units: String,
    /// Where the values came from (engine output file, model name...).
    pub source: String,
    /// Number of grains averaged over (0 when not applicable).
    pub n_grains: u64,
}

/// A series in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub values: Vec<f64>,
    pub meta: SeriesMeta,
}

/// The first non-finite value of `data` as an error naming the dataset and the index: no
/// result that overflowed (a spectrum of a series of 1e300) or is undefined is ever written.
pub fn check_finite(name: &str, data: &[f64]) -> hdf5::Result<()> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(format!(
            "refusing to write `{name}`: value {i} of {} is {} (an overflow or an undefined result)",
            data.len(),
            data[i]
        )
        .into()),
    }
}

/// [`write_f64_dataset`] of results that must be finite (series, spectra, MSDs): refused,
/// nothing written, when a value is not ([`check_finite`]).
pub fn write_finite_dataset(
    group: &Group,
    name: &str,
    data: &[f64],
) -> hdf5::Result<hdf5::Dataset> {
    check_finite(name, data)?;
    write_f64_dataset(group, name, data)
}

/// Write a 1-d f64 dataset (chunked when long) under `group`, replacing one of the same name.
pub fn write_f64_dataset(group: &Group, name: &str, data: &[f64]) -> hdf5::Result<hdf5::Dataset> {
    if group.link_exists(name) {
        group.unlink(name)?;
    }
    let b = group.new_dataset_builder();
    if data.len() > CHUNK {
        b.chunk(CHUNK).with_data(data).create(name)
    } else {
        b.with_data(data).create(name)
    }
}

/// Get or create the group at a `/`-separated path.
pub fn ensure_group(file: &hdf5::File, path: &str) -> hdf5::Result<Group> {
    let mut g: Group = file.group("/")?;
    for part in path.split('/').filter(|p| !p.is_empty()) {
        g = if g.link_exists(part) {
            g.group(part)?
        } else {
            g.create_group(part)?
        };
    }
    Ok(g)
}

/// Write `/series/<name>` with its attributes.
pub fn write_series(
    file: &hdf5::File,
    name: &str,
    values: &[f64],
    meta: &SeriesMeta,
) -> hdf5::Result<()> {
    let g = ensure_group(file, "series")?;
    let ds = write_finite_dataset(&g, name, values)?;
    write_series_attrs(&ds, meta)
}

/// The attributes of a `/series/<name>` dataset: dt, t0, units, source, n_grains. A step that
/// is not a normal positive number (0, 1e-320, inf) or a non-finite t0 is refused.
pub fn write_series_attrs(ds: &hdf5::Dataset, meta: &SeriesMeta) -> hdf5::Result<()> {
    if !(meta.dt.is_normal() && meta.dt > 0.0 && meta.t0.is_finite()) {
        return Err(format!(
            "refusing to write {}: dt = {:e} s, t0 = {:e} s (the step must be a normal positive number, t0 finite)",
            ds.name(),
            meta.dt,
            meta.t0
        )
        .into());
    }
    write_attr_f64(ds, "dt", meta.dt)?;
    write_attr_f64(ds, "t0", meta.t0)?;
    write_attr_str(ds, "units", &meta.units)?;
    write_attr_str(ds, "source", &meta.source)?;
    write_attr_u64(ds, "n_grains", meta.n_grains)
}

/// Names of the datasets under /series of a file (sorted).
pub fn series_names(path: &Path) -> Result<Vec<String>> {
    let file = hdf5::File::open(path).ctx(path, || "open".into())?;
    let mut names = file
        .group("series")
        .and_then(|g| g.member_names())
        .ctx(path, || "/series".into())?;
    names.sort();
    Ok(names)
}

fn open_series(path: &Path, name: &str) -> Result<(hdf5::Dataset, SeriesMeta)> {
    if !path.is_file() {
        return Err(StoreError::Layout(
            "no such file".into(),
            path.display().to_string(),
        ));
    }
    let file = hdf5::File::open(path).ctx(path, || "open".into())?;
    let ds = file.dataset(&format!("series/{name}")).map_err(|_| {
        let known = file
            .group("series")
            .and_then(|g| g.member_names())
            .unwrap_or_default();
        StoreError::Layout(
            format!(
                "no dataset /series/{name} (series in this file: {})",
                if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                }
            ),
            path.display().to_string(),
        )
    })?;
    if ds.ndim() != 1 {
        return Err(StoreError::Layout(
            format!(
                "/series/{name} has shape {:?}: a series is a 1-d dataset (one value per sample)",
                ds.shape()
            ),
            path.display().to_string(),
        ));
    }
    let what = || format!("/series/{name} attributes");
    let dt = read_attr_f64(&ds, "dt").ctx(path, what)?.ok_or_else(|| {
        StoreError::Layout(
            format!("/series/{name} has no `dt` attribute (the sampling step in s)"),
            path.display().to_string(),
        )
    })?;
    if !(dt.is_normal() && dt > 0.0) {
        return Err(StoreError::Layout(
            format!("/series/{name} has dt = {dt:e} s, not a normal positive step"),
            path.display().to_string(),
        ));
    }
    let meta = SeriesMeta {
        dt,
        t0: read_attr_f64(&ds, "t0").ctx(path, what)?.unwrap_or(0.0),
        units: read_attr_str(&ds, "units")
            .ctx(path, what)?
            .unwrap_or_default(),
        source: read_attr_str(&ds, "source")
            .ctx(path, what)?
            .unwrap_or_default(),
        n_grains: read_attr_u64(&ds, "n_grains").ctx(path, what)?.unwrap_or(0),
    };
    Ok((ds, meta))
}

/// Read `/series/<name>` whole (any float type is converted to f64).
pub fn read_series(path: &Path, name: &str) -> Result<Series> {
    let (ds, meta) = open_series(path, name)?;
    let values = ds
        .read_raw::<f64>()
        .ctx(path, || format!("/series/{name}"))?;
    Ok(Series {
        name: name.to_string(),
        values,
        meta,
    })
}

/// Chunked reader of `/series/<name>`: yields consecutive slices of at most `chunk` samples.
pub struct SeriesChunks {
    ds: hdf5::Dataset,
    path: std::path::PathBuf,
    pub meta: SeriesMeta,
    pub len: usize,
    pos: usize,
    chunk: usize,
}

impl SeriesChunks {
    pub fn open(path: &Path, name: &str, chunk: usize) -> Result<Self> {
        let (ds, meta) = open_series(path, name)?;
        let len = ds.size();
        Ok(Self {
            ds,
            path: path.to_path_buf(),
            meta,
            len,
            pos: 0,
            chunk: chunk.max(1),
        })
    }

    /// Read samples [start, start + n) into a new vector.
    pub fn read_range(&self, start: usize, n: usize) -> Result<Vec<f64>> {
        let end = (start + n).min(self.len);
        let a = self
            .ds
            .read_slice_1d::<f64, _>(start..end)
            .ctx(&self.path, || format!("samples {start}..{end}"))?;
        Ok(a.to_vec())
    }
}

impl Iterator for SeriesChunks {
    type Item = Result<Vec<f64>>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.len {
            return None;
        }
        let r = self.read_range(self.pos, self.chunk);
        self.pos = (self.pos + self.chunk).min(self.len);
        Some(r)
    }
}

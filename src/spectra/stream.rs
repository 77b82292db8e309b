//! Streaming analysis of `/series/<name>` in an HDF5 file: one pass over the dataset in chunks
//! feeds a Welch estimate and, through Theta(t) (trapezoid rule, [`crate::series::theta`]),
//! the blocked FFT MSD. Memory: O(nperseg + chunk) for Welch, O(max_lag) for the MSD (see
//! [`super::lag`]), never O(n).

use super::{LagStream, Spectrum, WelchOpts, WelchStream};
use crate::series::ThetaIntegrator;
use crate::store::{SeriesChunks, SeriesMeta, CHUNK};
use std::path::Path;

/// What [`analyse_hdf5`] computes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOpts {
    pub welch: WelchOpts,
    /// MSD of Theta up to this lag [samples]; `None` skips the MSD.
    pub max_lag: Option<usize>,
    /// Samples read per HDF5 access.
    pub chunk: usize,
}

/// Result of [`analyse_hdf5`].
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    pub meta: SeriesMeta,
    /// Samples in the series.
    pub n: usize,
    /// Welch estimate (not log-binned).
    pub spectrum: Spectrum,
    /// Segments averaged.
    pub n_segments: usize,
    /// MSD of Theta at lags 0 ..= max_lag samples (empty when not asked for).
    pub msd: Vec<f64>,
}

/// One chunked pass over `/series/<name>` of `path`: Welch PSD of the series and the MSD of its
/// integral. `progress(done, total)` is called after each chunk. Errors name the file; invalid
/// Welch options for this series length are reported as such.
pub fn analyse_hdf5(
    path: &Path,
    name: &str,
    opts: &AnalysisOpts,
    mut progress: impl FnMut(usize, usize),
) -> anyhow::Result<Analysis> {
    let chunks = SeriesChunks::open(path, name, opts.chunk.max(1))?;
    let (n, meta) = (chunks.len, chunks.meta.clone());
    opts.welch
        .validate(n)
        .map_err(|e| anyhow::anyhow!("{}: /series/{name}: {e}", path.display()))?;
    let mut welch = WelchStream::new(meta.dt, opts.welch);
    let mut lag = opts.max_lag.map(|l| LagStream::msd(l, n));
    let mut integ = ThetaIntegrator::new(meta.dt);
    let mut theta = Vec::with_capacity(opts.chunk);
    let mut done = 0;
    for chunk in chunks {
        let x = chunk?;
        if let Some(bad) = x.iter().position(|v| !v.is_finite()) {
            anyhow::bail!(
                "{}: /series/{name}: sample {} is {} (not finite)",
                path.display(),
                done + bad,
                x[bad]
            );
        }
        welch.push(&x);
        if let Some(l) = lag.as_mut() {
            theta.clear();
            integ.push(&x, &mut theta);
            l.push(&theta);
        }
        done += x.len();
        progress(done, n);
    }
    Ok(Analysis {
        meta,
        n,
        n_segments: welch.segments(),
        spectrum: welch.spectrum(),
        msd: lag.map(LagStream::finish).unwrap_or_default(),
    })
}

/// Streaming Welch estimate of `/series/<name>` (memory O(nperseg + chunk)).
pub fn welch_hdf5(path: &Path, name: &str, opts: &WelchOpts) -> anyhow::Result<Spectrum> {
    Ok(analyse_hdf5(
        path,
        name,
        &AnalysisOpts {
            welch: *opts,
            max_lag: None,
            chunk: CHUNK,
        },
        |_, _| {},
    )?
    .spectrum)
}

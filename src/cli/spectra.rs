//! `shaker spectra FILE.h5`: Welch PSD (paper convention) and MSD of Theta of `/series/NAME`,
//! written back into the same file (atomically) as /spectra/NAME/{f,S,dof} and
//! /msd/NAME/{lag,msd}.

use crate::spectra::{self, Detrend, Request, WelchOpts, Window};
use crate::store::{self, AtomicFile, Provenance};
use anyhow::Context;
use std::io::IsTerminal;
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// HDF5 file holding /series/NAME (with its `dt` attribute [s]); results are added to it.
    pub file: PathBuf,
    /// Series to analyse.
    #[arg(long, default_value = "omega")]
    pub series: String,
    /// Welch segment length [samples] (default 65536, or the series length if shorter).
    #[arg(long)]
    pub nperseg: Option<usize>,
    /// Samples shared by consecutive segments (default nperseg / 2).
    #[arg(long)]
    pub overlap: Option<usize>,
    /// Segment taper: hann or boxcar.
    #[arg(long, default_value = "hann")]
    pub window: Window,
    /// Per-segment detrending: mean or none.
    #[arg(long, default_value = "mean")]
    pub detrend: Detrend,
    /// Merge the spectrum into K logarithmic frequency bins (0 keeps every ordinate).
    #[arg(long, default_value_t = 0)]
    pub log_bins: usize,
    /// Largest MSD lag [samples] (default min(n - 1, 2^20)); 0 skips the MSD. The MSD streams
    /// in blocks: memory ~ 250 bytes per lag (266 MB peak at 2^20, 19 MB with 0, for 10^8 samples).
    #[arg(long)]
    pub max_lag: Option<usize>,
}

/// Default segment length [samples].
pub const DEFAULT_NPERSEG: usize = 1 << 16;
/// Default largest MSD lag [samples].
pub const DEFAULT_MAX_LAG: usize = 1 << 20;

pub fn run(a: Args) -> anyhow::Result<()> {
    let path = &a.file;
    if !path.is_file() {
        anyhow::bail!("{}: no such file", path.display());
    }
    let n = store::SeriesChunks::open(path, &a.series, 1)?.len;
    let nperseg = a.nperseg.unwrap_or(DEFAULT_NPERSEG.min(n));
    let welch = WelchOpts {
        nperseg,
        noverlap: a.overlap.unwrap_or(nperseg / 2),
        window: a.window,
        detrend: a.detrend,
    };
    welch
        .validate(n)
        .map_err(|e| anyhow::anyhow!("{}: /series/{}: {e}", path.display(), a.series))?;
    let max_lag = match a.max_lag {
        Some(0) => None,
        Some(l) => Some(l.min(n.saturating_sub(1))),
        None => Some(DEFAULT_MAX_LAG.min(n.saturating_sub(1))),
    };
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(n as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg} {wide_bar} {pos}/{len} samples ({eta})")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message(format!("spectra {}", a.series));
        b
    });
    // Keep the provenance of the run that made the series; record this command and time.
    let prov = {
        let f = hdf5::File::open(path).with_context(|| format!("{}: open", path.display()))?;
        let old =
            Provenance::read(&f).with_context(|| format!("{}: root attributes", path.display()))?;
        let now = Provenance::now();
        Provenance {
            shaker_version: now.shaker_version,
            command: now.command,
            created: now.created,
            ..old
        }
    };
    let out = AtomicFile::update(path, &prov)?;
    let name = &a.series;
    let req = Request {
        welch,
        log_bins: a.log_bins,
        max_lag,
    };
    let w = spectra::analyse_into(path, name, &req, out.file(), |done, _| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    out.commit()?;
    eprintln!(
        "{}: /spectra/{name} ({} ordinates, {} segments of {nperseg}){}",
        path.display(),
        w.spectrum.len(),
        w.n_segments,
        if max_lag.is_some() {
            format!(", /msd/{name} ({} lags)", w.n_lags)
        } else {
            String::new()
        }
    );
    Ok(())
}

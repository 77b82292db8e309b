//! `shaker spectra FILE.h5`: Welch PSD (paper convention) and MSD of Theta of `/series/NAME`,
//! written back into the same file (atomically) as /spectra/NAME/{f,S,dof} and
//! /msd/NAME/{lag,msd}.

use crate::spectra::{self, log_bin_correlated, AnalysisOpts, Detrend, WelchOpts, Window};
use crate::store::{self, AtomicFile, Provenance, CHUNK};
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
    let opts = AnalysisOpts {
        welch,
        max_lag,
        chunk: CHUNK,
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
    let res = spectra::analyse_hdf5(path, &a.series, &opts, |done, _| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let spec = if a.log_bins > 0 {
        log_bin_correlated(
            &res.spectrum,
            a.log_bins,
            &welch.ordinate_correlation(res.n_segments),
        )
    } else {
        res.spectrum.clone()
    };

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
    let ctx = |what: &str| format!("{}: writing {what}", path.display());
    let name = &a.series;
    {
        let g = store::ensure_group(out.file(), &format!("spectra/{name}"))
            .with_context(|| ctx("/spectra"))?;
        store::write_f64_dataset(&g, "f", &spec.f).with_context(|| ctx("f"))?;
        store::write_f64_dataset(&g, "S", &spec.s).with_context(|| ctx("S"))?;
        store::write_f64_dataset(&g, "dof", &spec.dof).with_context(|| ctx("dof"))?;
        let attrs = || -> hdf5::Result<()> {
            store::write_attr_str(&g, "convention", "S(f) = |dt sum_n w_n x_n exp(-2 pi i f n dt)|^2 / (2 pi dt sum_n w_n^2) (paper Eq. 3); S = P_onesided / (4 pi) for 0 < f < f_Nyquist")?;
            store::write_attr_str(
                &g,
                "method",
                if a.log_bins > 0 {
                    "welch+log_bin"
                } else {
                    "welch"
                },
            )?;
            store::write_attr_str(&g, "window", a.window.name())?;
            store::write_attr_str(&g, "detrend", a.detrend.name())?;
            store::write_attr_u64(&g, "nperseg", nperseg as u64)?;
            store::write_attr_u64(&g, "noverlap", welch.noverlap as u64)?;
            store::write_attr_u64(&g, "n_segments", res.n_segments as u64)?;
            store::write_attr_u64(&g, "log_bins", a.log_bins as u64)?;
            store::write_attr_u64(&g, "n_samples", n as u64)?;
            store::write_attr_f64(&g, "dt", res.meta.dt)?;
            store::write_attr_str(&g, "units_f", "Hz")?;
            store::write_attr_str(
                &g,
                "units_S",
                &format!(
                    "({})^2 s",
                    if res.meta.units.is_empty() {
                        "x"
                    } else {
                        &res.meta.units
                    }
                ),
            )?;
            store::write_attr_str(&g, "dof_rule", "Welch equivalent dof 2K/(1 + 2 sum_j (1 - j/K) rho_j^2) per ordinate (half at 0 and Nyquist), summed over a log bin and divided by the neighbour-correlation inflation of the window")
        };
        attrs().with_context(|| ctx("/spectra attributes"))?;
    }
    if let Some(l) = max_lag {
        let g =
            store::ensure_group(out.file(), &format!("msd/{name}")).with_context(|| ctx("/msd"))?;
        let lag: Vec<f64> = (0..res.msd.len()).map(|m| m as f64 * res.meta.dt).collect();
        store::write_f64_dataset(&g, "lag", &lag).with_context(|| ctx("lag"))?;
        store::write_f64_dataset(&g, "msd", &res.msd).with_context(|| ctx("msd"))?;
        let attrs = || -> hdf5::Result<()> {
            store::write_attr_str(&g, "definition", "<[Theta(t'+t) - Theta(t')]^2>_t', time average over all n - m pairs; Theta by the trapezoid rule, Theta_0 = 0")?;
            store::write_attr_str(&g, "method", "blocked FFT (equal to the O(n^2) sum)")?;
            store::write_attr_u64(&g, "max_lag", l as u64)?;
            store::write_attr_f64(&g, "dt", res.meta.dt)?;
            store::write_attr_str(&g, "units_lag", "s")
        };
        attrs().with_context(|| ctx("/msd attributes"))?;
    }
    out.commit()?;
    eprintln!(
        "{}: /spectra/{name} ({} ordinates, {} segments of {nperseg}){}",
        path.display(),
        spec.len(),
        res.n_segments,
        if max_lag.is_some() {
            format!(", /msd/{name} ({} lags)", res.msd.len())
        } else {
            String::new()
        }
    );
    Ok(())
}

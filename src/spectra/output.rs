//! Writing an analysis into an HDF5 file: `/spectra/<name>/{f,S,dof}` and `/msd/<name>/{lag,msd}`
//! with the attributes of architecture.md. Shared by `shaker spectra` and the workflow's
//! spectra stage.

use super::{analyse_hdf5, log_bin_correlated, AnalysisOpts, Spectrum, WelchOpts};
use crate::store::{self, CHUNK};
use anyhow::Context;
use std::path::Path;

/// What to compute for one series.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// Welch options (segment, overlap, window, detrend).
    pub welch: WelchOpts,
    /// Merge the Welch spectrum into this many logarithmic bins (0 keeps every ordinate).
    pub log_bins: usize,
    /// MSD of Theta up to this lag [samples]; `None` skips it.
    pub max_lag: Option<usize>,
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// The spectrum as stored (log-binned when asked).
    pub spectrum: Spectrum,
    pub n_segments: usize,
    pub n_samples: usize,
    /// MSD lags written (0 when skipped).
    pub n_lags: usize,
}

/// Analyse `/series/<name>` of `input` in one chunked pass and write the results into `out`
/// (an open file, normally the temporary of an [`store::AtomicFile`]). `progress(done, total)`
/// is called per chunk.
pub fn analyse_into(
    input: &Path,
    name: &str,
    req: &Request,
    out: &hdf5::File,
    progress: impl FnMut(usize, usize),
) -> anyhow::Result<Written> {
    let welch = req.welch;
    let opts = AnalysisOpts {
        welch,
        max_lag: req.max_lag,
        chunk: CHUNK,
    };
    let res = analyse_hdf5(input, name, &opts, progress)?;
    let n = res.n;
    let nperseg = welch.nperseg;
    let spec = if req.log_bins > 0 {
        log_bin_correlated(
            &res.spectrum,
            req.log_bins,
            &welch.ordinate_correlation(res.n_segments),
        )
    } else {
        res.spectrum.clone()
    };
    let ctx = |what: &str| format!("{}: writing {what}", input.display());
    {
        let g = store::ensure_group(out, &format!("spectra/{name}"))
            .with_context(|| ctx("/spectra"))?;
        store::write_finite_dataset(&g, "f", &spec.f).with_context(|| ctx("f"))?;
        store::write_finite_dataset(&g, "S", &spec.s).with_context(|| ctx("S"))?;
        store::write_finite_dataset(&g, "dof", &spec.dof).with_context(|| ctx("dof"))?;
        let attrs = || -> hdf5::Result<()> {
            store::write_attr_str(&g, "convention", "S(f) = |dt sum_n w_n x_n exp(-2 pi i f n dt)|^2 / (2 pi dt sum_n w_n^2) (paper Eq. 3); S = P_onesided / (4 pi) for 0 < f < f_Nyquist")?;
            store::write_attr_str(
                &g,
                "method",
                if req.log_bins > 0 {
                    "welch+log_bin"
                } else {
                    "welch"
                },
            )?;
            store::write_attr_str(&g, "window", welch.window.name())?;
            store::write_attr_str(&g, "detrend", welch.detrend.name())?;
            store::write_attr_u64(&g, "nperseg", nperseg as u64)?;
            store::write_attr_u64(&g, "noverlap", welch.noverlap as u64)?;
            store::write_attr_u64(&g, "n_segments", res.n_segments as u64)?;
            store::write_attr_u64(&g, "log_bins", req.log_bins as u64)?;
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
    if let Some(l) = req.max_lag {
        let g = store::ensure_group(out, &format!("msd/{name}")).with_context(|| ctx("/msd"))?;
        let lag: Vec<f64> = (0..res.msd.len()).map(|m| m as f64 * res.meta.dt).collect();
        store::write_finite_dataset(&g, "lag", &lag).with_context(|| ctx("lag"))?;
        store::write_finite_dataset(&g, "msd", &res.msd).with_context(|| ctx("msd"))?;
        let attrs = || -> hdf5::Result<()> {
            store::write_attr_str(&g, "definition", "<[Theta(t'+t) - Theta(t')]^2>_t', time average over all n - m pairs; Theta by the trapezoid rule, Theta_0 = 0")?;
            store::write_attr_str(&g, "method", "blocked FFT (equal to the O(n^2) sum)")?;
            store::write_attr_u64(&g, "max_lag", l as u64)?;
            store::write_attr_f64(&g, "dt", res.meta.dt)?;
            store::write_attr_str(&g, "units_lag", "s")
        };
        attrs().with_context(|| ctx("/msd attributes"))?;
    }
    Ok(Written {
        n_lags: res.msd.len(),
        spectrum: spec,
        n_segments: res.n_segments,
        n_samples: n,
    })
}

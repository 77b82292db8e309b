//! Fit inputs from a series and fit outputs into HDF5 (`/fits/<series>/<model>`), shared by
//! `shaker fit` and the workflow's fit stage.

use super::{FitResult, Objective, SpectrumData};
use crate::spectra::{log_bin, periodogram, PeriodogramOpts};
use crate::store::{
    ensure_group, write_attr_f64, write_attr_str, write_attr_u64, write_f64_dataset,
};
use anyhow::Context;

/// The spectrum a fit of `objective` uses, from a series sampled at `dt`: the raw periodogram
/// (boxcar, mean removed, 2 dof per ordinate), compressed to 50 log bins per decade for
/// Whittle, or log-binned into `log_bins` bins for log least squares (the paper's practice).
/// Returns the data and the bins per decade to pass in [`super::FitOptions`].
pub fn spectrum_for(
    values: &[f64],
    dt: f64,
    objective: Objective,
    log_bins: usize,
) -> (SpectrumData, Option<f64>) {
    let raw = periodogram(values, dt, &PeriodogramOpts::raw());
    match objective {
        Objective::Whittle => ((&raw).into(), Some(50.0)),
        Objective::LogLsq => ((&log_bin(&raw, log_bins)).into(), None),
    }
}

/// Write /fits/SERIES/MODEL: datasets params, stderr, covariance (k x k, row-major, attribute
/// `shape`), frequency_range [fmin, fmax]; attributes names, fixed, objective, objective_kind,
/// aic, bic, fmin, fmax, n_points, n_effective, sampling_dt, excluded, converged. `out` is an open
/// file (normally an [`crate::store::AtomicFile`]'s temporary); `path` names it in errors.
pub fn write_fit(
    out: &hdf5::File,
    path: &std::path::Path,
    series: &str,
    r: &FitResult,
    exclude: &[(f64, f64)],
) -> anyhow::Result<()> {
    let ctx = || format!("{}: writing /fits/{series}/{}", path.display(), r.model);
    let g = ensure_group(out, &format!("fits/{series}/{}", r.model)).with_context(ctx)?;
    write_f64_dataset(&g, "params", &r.params).with_context(ctx)?;
    write_f64_dataset(&g, "stderr", &r.stderr).with_context(ctx)?;
    let cov: Vec<f64> = r.covariance.iter().flatten().copied().collect();
    let ds = write_f64_dataset(&g, "covariance", &cov).with_context(ctx)?;
    write_attr_str(&ds, "shape", &format!("{0}x{0}", r.params.len())).with_context(ctx)?;
    write_f64_dataset(&g, "frequency_range", &[r.fmin, r.fmax]).with_context(ctx)?;
    write_attr_str(&g, "names", &r.names.join(" ")).with_context(ctx)?;
    let fixed: Vec<&str> = r
        .names
        .iter()
        .zip(&r.fixed)
        .filter(|(_, f)| **f)
        .map(|(n, _)| n.as_str())
        .collect();
    write_attr_str(&g, "fixed", &fixed.join(" ")).with_context(ctx)?;
    write_attr_str(&g, "objective_kind", &r.objective_kind.to_string()).with_context(ctx)?;
    write_attr_f64(&g, "objective", r.objective).with_context(ctx)?;
    write_attr_f64(&g, "aic", r.aic).with_context(ctx)?;
    write_attr_f64(&g, "bic", r.bic).with_context(ctx)?;
    write_attr_f64(&g, "fmin", r.fmin).with_context(ctx)?;
    write_attr_f64(&g, "fmax", r.fmax).with_context(ctx)?;
    write_attr_u64(&g, "n_points", r.n_points as u64).with_context(ctx)?;
    write_attr_f64(&g, "n_effective", r.n_effective).with_context(ctx)?;
    write_attr_f64(&g, "sampling_dt", r.sampling.unwrap_or(0.0)).with_context(ctx)?;
    let ex: Vec<String> = exclude.iter().map(|(a, b)| format!("{a}:{b}")).collect();
    write_attr_str(&g, "excluded", &ex.join(" ")).with_context(ctx)?;
    write_attr_u64(&g, "converged", r.converged as u64).with_context(ctx)?;
    Ok(())
}

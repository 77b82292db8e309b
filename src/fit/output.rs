//! Fit inputs from a series and fit outputs into HDF5 (`/fits/<series>/<model>`), shared by
//! `shaker fit` and the workflow's fit stage.

use super::{Estimate, FitResult, Objective, SpectrumData};
use crate::spectra::{log_bin, periodogram, PeriodogramOpts};
use crate::store::{
    ensure_group, write_attr_f64, write_attr_str, write_attr_u64, write_f64_dataset,
};
use anyhow::Context;

/// The spectrum a fit of `objective` uses, from a series sampled at `dt`: the Hann-tapered
/// periodogram (mean removed, its record kept for the debiased likelihood,
/// [`SpectrumData::periodogram`]) for `whittle` and the exact likelihood's spectral start, the
/// raw one (boxcar, 2 dof per ordinate) for `whittle-plain`, both compressed to 50 log bins
/// per decade; or the raw one log-binned into `log_bins` bins for log least squares (the
/// paper's practice).
/// Returns the data and the bins per decade to pass in [`super::FitOptions`].
pub fn spectrum_for(
    values: &[f64],
    dt: f64,
    objective: Objective,
    log_bins: usize,
) -> (SpectrumData, Option<f64>) {
    match objective {
        Objective::LogLsq => {
            let raw = periodogram(values, dt, &PeriodogramOpts::raw());
            ((&log_bin(&raw, log_bins)).into(), None)
        }
        Objective::WhittlePlain => (SpectrumData::raw_periodogram(values, dt), Some(50.0)),
        Objective::Whittle | Objective::Exact => {
            (SpectrumData::periodogram(values, dt), Some(50.0))
        }
    }
}

/// Write /fits/SERIES/MODEL: datasets params, stderr, covariance (k x k, row-major, attribute
/// `shape`), frequency_range [fmin, fmax]; attributes names, fixed, objective, objective_kind,
/// aic, bic, fmin, fmax, n_points, n_effective, sampling_dt, excluded, converged, warnings (one
/// per line), record_time. Honest errors ([`super::Estimate`]): attribute `status` (per
/// parameter: fixed, stderr, interval, undetermined), datasets `lower`, `upper` (the 95 %
/// profile interval or one-sided bounds, NaN where none) and `trusted_stderr` (NaN where the
/// curvature error is not to be read); the [`super::Derived`] combinations as datasets
/// `derived_values`, `derived_stderr` with attribute `derived_names`. `out` is an open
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
    write_attr_str(&g, "warnings", &r.warnings.join("\n")).with_context(ctx)?;
    write_attr_f64(&g, "record_time", r.record_time.unwrap_or(f64::NAN)).with_context(ctx)?;
    let status: Vec<&str> = r
        .estimates
        .iter()
        .map(|e| match e {
            Estimate::Fixed => "fixed",
            Estimate::Stderr { .. } => "stderr",
            Estimate::Interval { .. } => "interval",
            Estimate::Undetermined { .. } => "undetermined",
        })
        .collect();
    write_attr_str(&g, "status", &status.join(" ")).with_context(ctx)?;
    let (lower, upper): (Vec<f64>, Vec<f64>) = r
        .estimates
        .iter()
        .map(|e| match e {
            Estimate::Interval { lo, hi } => (*lo, *hi),
            Estimate::Undetermined { lower, upper, .. } => {
                (lower.unwrap_or(f64::NAN), upper.unwrap_or(f64::NAN))
            }
            _ => (f64::NAN, f64::NAN),
        })
        .unzip();
    write_f64_dataset(&g, "lower", &lower).with_context(ctx)?;
    write_f64_dataset(&g, "upper", &upper).with_context(ctx)?;
    let trusted: Vec<f64> = r
        .estimates
        .iter()
        .map(|e| e.stderr().unwrap_or(f64::NAN))
        .collect();
    write_f64_dataset(&g, "trusted_stderr", &trusted).with_context(ctx)?;
    if r.derived.is_empty() {
        return Ok(());
    }
    let names: Vec<&str> = r.derived.iter().map(|d| d.name.as_str()).collect();
    let vals: Vec<f64> = r.derived.iter().map(|d| d.value).collect();
    let errs: Vec<f64> = r
        .derived
        .iter()
        .map(|d| d.stderr.unwrap_or(f64::NAN))
        .collect();
    let ds = write_f64_dataset(&g, "derived_values", &vals).with_context(ctx)?;
    write_attr_str(&ds, "derived_names", &names.join(" ")).with_context(ctx)?;
    write_f64_dataset(&g, "derived_stderr", &errs).with_context(ctx)?;
    Ok(())
}

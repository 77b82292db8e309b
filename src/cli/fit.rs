//! `shaker fit FILE.h5 --model NAME`: fit a named Langevin model to the spectrum of
//! /series/NAME and write /fits/NAME/MODEL into the same file (atomically).
//!
//! Spectrum: the raw periodogram ([`crate::spectra::periodogram`], boxcar, mean removed,
//! 2 dof per ordinate) fitted by the debiased Whittle likelihood against its expectation for
//! the record (the SAMPLED process, aliasing included, seen through the record's Fejer
//! kernel); `--objective whittle-plain` compares it with the infinite-record sampled spectrum
//! (and `--continuous` with the continuous one), `--objective exact` maximises the exact
//! likelihood of the series (Kalman filter) from the debiased fit, and `--objective log-lsq`
//! log-bins the periodogram first ([`crate::spectra::log_bin`], the paper's practice).
//!
//! A parameter is printed `value +- stderr` only where the curvature error is trustworthy;
//! otherwise with its 95 % profile interval, or as undetermined with its one-sided bound. A
//! series of kurtosis above [`crate::fit::NON_GAUSSIAN_KURTOSIS`] gets the fit stage's warning
//! and its errors are printed as what they are, lower bounds (`s.e. >= e`).

use super::simulate::{model_by_name, parse_assignments};
use crate::fit::{fit, spectrum_for, write_fit, FitOptions, FitResult, Objective};
use crate::store::{read_series, AtomicFile, Provenance};
use anyhow::{bail, Context};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// HDF5 file holding /series/NAME (with its `dt` attribute [s]); the fit is added to it.
    pub file: PathBuf,
    /// Model: ou, two-ou, tracer3, itinerant, baldovin.
    #[arg(long)]
    pub model: String,
    /// Series to fit.
    #[arg(long, default_value = "omega")]
    pub series: String,
    /// Lowest frequency fitted [Hz].
    #[arg(long, value_parser = super::finite)]
    pub fmin: Option<f64>,
    /// Highest frequency fitted [Hz].
    #[arg(long, value_parser = super::finite)]
    pub fmax: Option<f64>,
    /// Exclude a band LO:HI [Hz] (repeat), e.g. the driving peak.
    #[arg(long, value_name = "LO:HI")]
    pub exclude: Vec<String>,
    /// Hold a parameter fixed, NAME=VALUE (repeat), e.g. q=0.62; `q=var` holds it at the
    /// measured variance of the series (the paper's practice for the tracer model).
    #[arg(long, value_name = "NAME=VALUE")]
    pub fix: Vec<String>,
    /// Objective: whittle (debiased, periodogram), whittle-plain (the infinite-record
    /// spectrum), exact (Kalman likelihood of the series) or log-lsq (log-binned periodogram).
    #[arg(long, default_value = "whittle")]
    pub objective: Objective,
    /// Log bins of the spectrum for log-lsq [bins in all], at least 1.
    #[arg(long, default_value_t = 200, value_parser = super::at_least_one)]
    pub log_bins: usize,
    /// Fit the continuous-time spectrum S(f) instead of the sampled one (no aliasing).
    #[arg(long)]
    pub continuous: bool,
    /// Print one JSON object (params, stderr, objective, aic, bic, ...) instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn parse_band(s: &str) -> anyhow::Result<(f64, f64)> {
    let (lo, hi) = s
        .split_once(':')
        .ok_or_else(|| anyhow::anyhow!("--exclude `{s}`: expected LO:HI in Hz"))?;
    let lo: f64 = lo
        .trim()
        .parse()
        .with_context(|| format!("--exclude `{s}`: `{lo}` is not a number"))?;
    let hi: f64 = hi
        .trim()
        .parse()
        .with_context(|| format!("--exclude `{s}`: `{hi}` is not a number"))?;
    if lo.is_nan() || hi.is_nan() || lo >= hi {
        bail!("--exclude `{s}`: LO must be below HI");
    }
    Ok((lo, hi))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let path = &a.file;
    if !path.is_file() {
        bail!("{}: no such file", path.display());
    }
    let model = model_by_name(&a.model)?;
    let exclude = a
        .exclude
        .iter()
        .map(|s| parse_band(s))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let series = read_series(path, &a.series)?;
    let dt = series.meta.dt;
    if series.values.len() < 16 {
        bail!(
            "{}: /series/{} has {} samples, too few to fit",
            path.display(),
            a.series,
            series.values.len()
        );
    }
    if let Some(i) = series.values.iter().position(|v| !v.is_finite()) {
        bail!(
            "{}: /series/{} sample {i} is {}",
            path.display(),
            a.series,
            series.values[i]
        );
    }
    let n = series.values.len() as f64;
    let mean = series.values.iter().sum::<f64>() / n;
    let variance = series
        .values
        .iter()
        .map(|v| (v - mean).powi(2))
        .sum::<f64>()
        / n;
    let fixed = parse_assignments(model.as_ref(), &a.fix, "--fix", Some(variance))?;
    let (data, bins) = spectrum_for(&series.values, dt, a.objective, a.log_bins);
    let opts = FitOptions {
        objective: a.objective,
        fmin: a.fmin,
        fmax: a.fmax,
        exclude: exclude.clone(),
        fixed,
        sampling: (!a.continuous).then_some(dt),
        bins_per_decade: bins,
        series: (a.objective == Objective::Exact).then(|| series.values.clone().into()),
        ..Default::default()
    };
    let mut r = fit(model.as_ref(), &data, &opts)
        .with_context(|| format!("{}: /series/{}", path.display(), a.series))?;
    // as the workflow's fit stage: a series far from Gaussian has lower-bound errors
    r.warnings
        .extend(crate::fit::non_gaussian_warning(crate::series::kurtosis(
            &series.values,
        )));
    // keep the file's provenance (engine, seed, hashes); record this command and time
    let old = hdf5::File::open(path)
        .and_then(|f| Provenance::read(&f))
        .with_context(|| format!("{}: reading provenance", path.display()))?;
    let now = Provenance::now();
    let prov = Provenance {
        command: now.command,
        created: now.created,
        shaker_version: now.shaker_version,
        ..old
    };
    let out = AtomicFile::update(path, &prov)?;
    write_fit(out.file(), path, &a.series, &r, &exclude)?;
    out.commit()?;
    if a.json {
        println!("{}", serde_json::to_string(&json(&r, &a.series))?);
    } else {
        print!("{}", table(&r, &a.series, model.params()));
    }
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    Ok(())
}

fn json(r: &FitResult, series: &str) -> serde_json::Value {
    let map = |v: &[f64]| -> serde_json::Map<String, serde_json::Value> {
        r.names
            .iter()
            .zip(v)
            .map(|(n, x)| (n.clone(), serde_json::json!(x)))
            .collect()
    };
    serde_json::json!({
        "model": r.model,
        "series": series,
        "params": map(&r.params),
        "stderr": map(&r.stderr),
        "fixed": r.names.iter().zip(&r.fixed).filter(|(_, f)| **f).map(|(n, _)| n.clone()).collect::<Vec<_>>(),
        "objective": r.objective,
        "objective_kind": r.objective_kind,
        "aic": r.aic,
        "bic": r.bic,
        "fmin": r.fmin,
        "fmax": r.fmax,
        "n_points": r.n_points,
        "n_effective": r.n_effective,
        "sampling_dt": r.sampling,
        "converged": r.converged,
        "warnings": r.warnings,
        "estimates": r.names.iter().cloned().zip(r.estimates.iter().cloned()).collect::<std::collections::BTreeMap<_, _>>(),
        "derived": r.derived,
        "record_time": r.record_time,
    })
}

fn table(r: &FitResult, series: &str, info: &[crate::langevin::ParamInfo]) -> String {
    let mut s = format!(
        "model {} fitted to /series/{series} ({} objective)\n",
        r.model, r.objective_kind
    );
    s += &format!(
        "{:<8} {:>13}  {:<10} {}\n",
        "param", "value", "units", "error"
    );
    let non_gaussian = crate::fit::is_non_gaussian(&r.warnings);
    for (i, p) in info.iter().enumerate() {
        s += &format!(
            "{:<8} {:>13.5e}  {:<10} {}\n",
            p.name,
            r.params[i],
            p.units,
            r.estimates[i].describe_for(non_gaussian)
        );
    }
    for d in &r.derived {
        let e = d.stderr.map_or("no error".to_string(), |e| {
            crate::fit::Estimate::Stderr { stderr: e }.describe_for(non_gaussian)
        });
        s += &format!("{:<8} {:>13.5e}  {:<10} {e}\n", d.name, d.value, d.units);
    }
    s += &format!(
        "band {:.4e} .. {:.4e} Hz, {} points ({:.0} ordinates), {} free parameters, {}\n",
        r.fmin,
        r.fmax,
        r.n_points,
        r.n_effective,
        r.n_free,
        match r.sampling {
            Some(dt) => format!("sampled-process spectrum (dt = {dt} s)"),
            None => "continuous spectrum".into(),
        }
    );
    s += &format!(
        "objective {:.6e}  AIC {:.6e}  BIC {:.6e}  {}\n",
        r.objective,
        r.aic,
        r.bic,
        if r.converged {
            "converged"
        } else {
            "NOT converged"
        }
    );
    s
}

//! The records of the fits of a point as `fits.json` stores them (written by the workflow's fit
//! stage, read by the report): per series and model the parameters, their estimates and
//! errors, the objective and the information criteria.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One fitted model of one series at one point, as stored in `fits.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitRecord {
    pub series: String,
    pub model: String,
    /// Parameter name -> value (names as in physics.md: tau1, q1, tau2, q2, tau, q, alpha...).
    pub params: BTreeMap<String, f64>,
    /// Parameter name -> standard error, only where it is trustworthy (absent for a held
    /// parameter; `null` where the curvature error is not to be read: see `estimates`).
    pub stderr: BTreeMap<String, Option<f64>>,
    /// Parameter name -> what the data say about it: `stderr`, a 95 % profile `interval`, or
    /// `undetermined` with its one-sided 95 % bounds and the reason.
    #[serde(default)]
    pub estimates: BTreeMap<String, super::Estimate>,
    /// Combinations reported beside the parameters (`q2/tau2`, `alpha_17c`).
    #[serde(default)]
    pub derived: Vec<super::Derived>,
    /// Objective name (`whittle`, `whittle-plain`, `log-lsq`, `exact`) and its value at the
    /// optimum.
    pub objective: String,
    pub objective_value: f64,
    pub aic: f64,
    pub bic: f64,
    /// Fitted band [Hz].
    pub fmin: f64,
    pub fmax: f64,
    /// Whether the optimiser met its tolerance, and every warning of the fit.
    #[serde(default)]
    pub converged: bool,
    #[serde(default)]
    pub warnings: Vec<String>,
    /// Duration of the fitted record [s].
    #[serde(default)]
    pub record_time: Option<f64>,
}

impl FitRecord {
    /// The record of fit `r` of `series`.
    pub fn of(series: &str, r: &super::FitResult) -> Self {
        let free = |i: &usize| !r.fixed[*i];
        let idx = 0..r.names.len();
        Self {
            series: series.into(),
            model: r.model.clone(),
            params: r
                .names
                .iter()
                .cloned()
                .zip(r.params.iter().copied())
                .collect(),
            stderr: idx
                .clone()
                .filter(free)
                .map(|i| (r.names[i].clone(), r.estimates[i].stderr()))
                .collect(),
            estimates: idx
                .filter(free)
                .map(|i| (r.names[i].clone(), r.estimates[i].clone()))
                .collect(),
            derived: r.derived.clone(),
            objective: r.objective_kind.to_string(),
            objective_value: r.objective,
            aic: r.aic,
            bic: r.bic,
            fmin: r.fmin,
            fmax: r.fmax,
            converged: r.converged,
            warnings: r.warnings.clone(),
            record_time: r.record_time,
        }
    }
}

/// A model that could not be fitted to a series, and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FailedFit {
    pub series: String,
    pub model: String,
    pub reason: String,
}

/// `fits.json` of a point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointFits {
    pub point: String,
    pub gamma: f64,
    pub seed: u64,
    pub fits: Vec<FitRecord>,
    /// Models whose fit failed, with the reason (the others were fitted).
    #[serde(default)]
    pub failed: Vec<FailedFit>,
}

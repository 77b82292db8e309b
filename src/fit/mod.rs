//! Fitting the named Langevin models to a power spectrum (and optionally jointly to an MSD).
//!
//! Pipeline of [`fit`]: select the band (`fmin..fmax`, minus excluded bands such as the
//! driving peak) -> compress into log bins summing the degrees of freedom ([`data`]) ->
//! data-driven starting points ([`start`]) -> Nelder-Mead from the best few -> L-BFGS polish
//! ([`optimize`]) -> standard errors from the Fisher information at the optimum ([`uncertainty`]).
//! All free parameters are searched in log space (so they must be > 0; hold a parameter of
//! either sign, such as `alpha`, fixed with `fixed` if it must be <= 0).
//!
//! Objectives ([`objective`]): Whittle `-ln L = sum (nu/2)[ln S_model + S_hat/S_model]` for
//! periodogram/Welch data (default), or bias-corrected weighted log least squares for
//! log-binned spectra (the paper's practice). With `sampling = Some(dt)` the model is the
//! spectrum of the process sampled at step `dt` (aliasing, physics.md section 3), which is
//! what a periodogram estimates up to the Nyquist frequency.
//!
//! Model comparison: `AIC = 2 NLL + 2k`, `BIC = 2 NLL + k ln n` with `n = sum nu / 2` for Whittle;
//! `n ln(RSS/n) + 2k` and `n ln(RSS/n) + k ln n` (n = points) for log least squares; `k` is the
//! number of free parameters.

pub mod data;
pub mod objective;
pub mod optimize;
mod output;
mod special;
pub mod start;
pub mod uncertainty;

pub use data::SpectrumData;
pub use output::{spectrum_for, write_fit};

use crate::langevin::Model;
use objective::Problem;
use serde::Serialize;

/// Errors of the fitter.
#[derive(Debug, thiserror::Error)]
pub enum FitError {
    #[error("fit data: {0}")]
    Data(String),
    #[error("model {model}: {msg}")]
    Param { model: String, msg: String },
    #[error(
        "model {model}: no valid starting point for these data (band {fmin:.3e}..{fmax:.3e} Hz)"
    )]
    NoStart { model: String, fmin: f64, fmax: f64 },
}

/// Which objective to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Whittle likelihood (periodogram or Welch data).
    #[default]
    Whittle,
    /// Log least squares (log-binned spectra).
    LogLsq,
}

impl std::str::FromStr for Objective {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "whittle" => Ok(Self::Whittle),
            "log-lsq" => Ok(Self::LogLsq),
            _ => Err(format!("unknown objective `{s}` (whittle or log-lsq)")),
        }
    }
}

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Whittle => "whittle",
            Self::LogLsq => "log-lsq",
        })
    }
}

/// A measured MSD for a joint fit: lags [s], values, and the weight of its log-squares term.
#[derive(Debug, Clone)]
pub struct MsdData {
    pub lag: Vec<f64>,
    pub msd: Vec<f64>,
    pub weight: f64,
}

/// Options of [`fit`].
#[derive(Debug, Clone)]
pub struct FitOptions {
    pub objective: Objective,
    pub fmin: Option<f64>,
    pub fmax: Option<f64>,
    /// Excluded bands `[lo, hi]` [Hz].
    pub exclude: Vec<(f64, f64)>,
    /// Parameters held fixed, by name (added to the model's default fixed ones).
    pub fixed: Vec<(String, f64)>,
    /// Fit the sampled-process spectrum of step `dt` (aliasing) instead of `S(f)`.
    pub sampling: Option<f64>,
    /// Log bins per decade for compression; `None` fits every ordinate.
    pub bins_per_decade: Option<f64>,
    /// Number of starting points for Nelder-Mead.
    pub n_starts: usize,
    pub msd: Option<MsdData>,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            objective: Objective::Whittle,
            fmin: None,
            fmax: None,
            exclude: vec![],
            fixed: vec![],
            sampling: None,
            bins_per_decade: Some(50.0),
            n_starts: 10,
            msd: None,
        }
    }
}

/// A fitted model.
#[derive(Debug, Clone, Serialize)]
pub struct FitResult {
    pub model: String,
    pub names: Vec<String>,
    pub params: Vec<f64>,
    /// Standard errors (from the Fisher information, [`uncertainty`]; 0 for fixed parameters,
    /// infinite for a parameter the data do not determine).
    pub stderr: Vec<f64>,
    /// Standard errors of `ln p` (`stderr / p`).
    pub log_stderr: Vec<f64>,
    pub fixed: Vec<bool>,
    /// Covariance of the parameters (all of them; rows/columns of fixed ones are 0).
    pub covariance: Vec<Vec<f64>>,
    pub objective_kind: Objective,
    pub objective: f64,
    pub aic: f64,
    pub bic: f64,
    /// Band actually fitted [Hz].
    pub fmin: f64,
    pub fmax: f64,
    /// Fitted points (after compression) and `sum dof / 2`.
    pub n_points: usize,
    pub n_effective: f64,
    pub n_free: usize,
    pub sampling: Option<f64>,
    pub n_evals: u64,
    pub converged: bool,
    pub warnings: Vec<String>,
}

impl FitResult {
    /// A parameter by name.
    pub fn get(&self, name: &str) -> Option<(f64, f64)> {
        let i = self.names.iter().position(|n| n == name)?;
        Some((self.params[i], self.stderr[i]))
    }
}

/// Number of coarse optima refined on the fitted data.
const REFINED: usize = 3;

/// Fit `model` to the spectrum `data`.
pub fn fit(
    model: &dyn Model,
    data: &SpectrumData,
    opts: &FitOptions,
) -> Result<FitResult, FitError> {
    data.validate()?;
    let info = model.params();
    let names: Vec<String> = info.iter().map(|i| i.name.to_string()).collect();
    let mut base = vec![f64::NAN; info.len()];
    let mut fixed = vec![false; info.len()];
    let defaults = model
        .default_fixed()
        .iter()
        .map(|(n, v)| (n.to_string(), *v));
    for (name, v) in defaults.chain(opts.fixed.iter().cloned()) {
        let i = model.param_index(&name).ok_or_else(|| FitError::Param {
            model: model.name().into(),
            msg: format!(
                "no parameter `{name}` to fix (parameters: {})",
                names.join(" ")
            ),
        })?;
        base[i] = v;
        fixed[i] = true;
    }
    let free: Vec<usize> = (0..info.len()).filter(|&i| !fixed[i]).collect();

    let sel = data.select(opts.fmin, opts.fmax, &opts.exclude);
    if sel.f.len() < free.len() + 2 {
        return Err(FitError::Data(format!(
            "{} usable ordinates in the band for {} free parameters",
            sel.f.len(),
            free.len()
        )));
    }
    let fitted = match opts.bins_per_decade {
        Some(b) => sel.compress(b),
        None => sel.clone(),
    };
    let scales = fitted.scales();
    let problem = Problem::new(
        model,
        &fitted,
        base.clone(),
        free.clone(),
        opts.objective,
        opts.sampling,
        opts.msd.as_ref(),
    );
    // exploration on a coarser compression (10 bins per decade: the same optimum to within
    // the binning bias, a few times cheaper), refinement on the fitted data
    let coarse_data = sel.compress(10.0);
    let k = free.len();
    let mut explore_evals = 0;
    let mut explore = |free: Vec<usize>| -> Vec<(f64, Vec<f64>)> {
        let coarse = Problem::new(
            model,
            &coarse_data,
            base.clone(),
            free,
            opts.objective,
            opts.sampling,
            opts.msd.as_ref(),
        );
        let starts = start::starts(&coarse, &scales, opts.n_starts.max(1));
        // Nelder-Mead from every start on the coarse data
        let out = starts
            .iter()
            .map(|s| {
                let l = optimize::nelder_mead(
                    &coarse,
                    &coarse.to_x(s),
                    0.5,
                    300 * coarse.free.len() as u64,
                );
                (l.cost, coarse.full(&l.x))
            })
            .collect();
        explore_evals += coarse.evals.load(std::sync::atomic::Ordering::Relaxed);
        out
    };
    // A held redundant parameter (the paper's q of tracer3): explore with it free, where the
    // intensities' least squares set the spectrum's level and the search is well posed up
    // to the flat direction, then move each candidate along that direction onto the held
    // value (Model::along_flat). With q held a start's tau must match the high-frequency
    // level q / tau by itself, and a grid of starts misses that often enough to send every
    // search into the basin of a spurious slow mode (alpha -> 0).
    let mut local: Vec<(f64, Vec<f64>)> = vec![];
    if let Some(i) = model
        .redundant()
        .and_then(|n| model.param_index(n))
        .filter(|&i| fixed[i])
    {
        let mut wider = free.clone();
        wider.push(i);
        wider.sort_unstable();
        local = explore(wider)
            .into_iter()
            .filter_map(|(c, p)| model.along_flat(&p, base[i]).map(|q| (c, q)))
            .collect();
    }
    if local.is_empty() {
        local = explore(free.clone());
    }
    if local.is_empty() {
        return Err(FitError::NoStart {
            model: model.name().into(),
            fmin: scales.fmin,
            fmax: scales.fmax,
        });
    }
    local.sort_by(|a, b| a.0.total_cmp(&b.0));
    // the best few are refined on the fitted data (a coarse optimum can sit in the wrong
    // basin of the fine objective), each restarted once with a fresh, smaller simplex
    let mut nm: Option<optimize::Local> = None;
    for (_, lp) in local.iter().take(REFINED) {
        let x = problem.to_x(lp);
        let mut r = optimize::Local {
            cost: problem.cost(&x),
            x,
            converged: false,
        };
        for step in [0.2, 0.05] {
            let t = optimize::nelder_mead(&problem, &r.x, step, 300 * k as u64);
            if t.cost <= r.cost {
                r = t;
            }
        }
        if nm.as_ref().is_none_or(|b| r.cost < b.cost) {
            nm = Some(r);
        }
    }
    let nm = nm.expect("at least one start");
    let polished = optimize::lbfgs(&problem, &nm.x, 200);
    let (x, cost) = if polished.cost < nm.cost {
        (polished.x, polished.cost)
    } else {
        (nm.x.clone(), nm.cost)
    };
    let converged = nm.converged || polished.converged;

    let mut params = problem.full(&x);
    model.canonical(&mut params, &fixed);
    let x = problem.to_x(&params);
    let unc = uncertainty::from_fisher(&problem, &x, cost);
    // the reported objective is the full one (the optimisers saw it centred)
    let cost = cost + problem.offset;
    let mut warnings = unc.warnings.clone();
    if !converged {
        warnings.push("the optimiser stopped at its iteration limit".into());
    }
    if let Some(name) = model
        .redundant()
        .filter(|n| model.param_index(n).is_some_and(|i| !fixed[i]))
    {
        warnings.push(format!(
            "with every parameter free the spectrum of model {} does not determine all of them (one \
             flat direction): hold {name} fixed (the paper holds q at the measured variance of omega)",
            model.name()
        ));
    }
    let n_eff = fitted.n_effective();
    let n_pts = fitted.f.len();
    let (aic, bic) = match opts.objective {
        Objective::Whittle => (
            2.0 * cost + 2.0 * k as f64,
            2.0 * cost + k as f64 * n_eff.ln(),
        ),
        Objective::LogLsq => {
            let n = n_pts as f64;
            (
                n * (cost / n).ln() + 2.0 * k as f64,
                n * (cost / n).ln() + k as f64 * n.ln(),
            )
        }
    };
    let nfull = info.len();
    let mut stderr = vec![0.0; nfull];
    let mut log_stderr = vec![0.0; nfull];
    let mut covariance = vec![vec![0.0; nfull]; nfull];
    for (a, &i) in free.iter().enumerate() {
        stderr[i] = unc.cov[(a, a)].sqrt();
        log_stderr[i] = stderr[i] / params[i];
        for (b, &j) in free.iter().enumerate() {
            covariance[i][j] = unc.cov[(a, b)];
        }
    }
    Ok(FitResult {
        model: model.name().into(),
        names,
        params,
        stderr,
        log_stderr,
        fixed,
        covariance,
        objective_kind: opts.objective,
        objective: cost,
        aic,
        bic,
        fmin: scales.fmin,
        fmax: scales.fmax,
        n_points: n_pts,
        n_effective: n_eff,
        n_free: k,
        sampling: opts.sampling,
        n_evals: problem.evals.load(std::sync::atomic::Ordering::Relaxed) + explore_evals,
        converged,
        warnings,
    })
}

//! Fitting the named Langevin models to a power spectrum (and optionally jointly to an MSD).
//!
//! Pipeline of [`fit`]: select the band (`fmin..fmax`, minus excluded bands such as the
//! driving peak) -> compress into log bins summing the degrees of freedom ([`data`]) ->
//! data-driven starting points ([`start`]) -> Nelder-Mead from the best few -> L-BFGS polish
//! ([`optimize`]) -> standard errors from the Fisher information at the optimum ([`uncertainty`]).
//! All free parameters are searched in log space (so they must be > 0; hold a parameter of
//! either sign, such as `alpha`, fixed with `fixed` if it must be <= 0).
//!
//! Objectives ([`objective`]): the debiased Whittle likelihood
//! `-ln L = sum (nu/2)[ln E[I] + S_hat/E[I]]` of the Hann-tapered periodogram against its
//! expectation `E[I]` for the record (default, `whittle`; the taper keeps a slow mode's
//! ordinates from sharing one leakage factor of the record's end points, which biased the
//! boxcar version's slow amplitude by 1.2-1.5x at tau2 >= T), the raw periodogram against the
//! infinite-record sampled spectrum (`whittle-plain`, the estimator before issue 17, biased
//! when a model time is not << the record), the exact likelihood of the series by a Kalman filter (`exact`), or bias-corrected
//! weighted log least squares for log-binned spectra (`log-lsq`, the paper's practice). With
//! `sampling = Some(dt)` the model is the spectrum of the process sampled at step `dt`
//! (aliasing, physics.md section 3), which is what a periodogram estimates up to the Nyquist
//! frequency.
//!
//! Honest errors: every free parameter gets an [`Estimate`]: the curvature (Fisher) standard
//! error where it is trustworthy, else a profile-likelihood interval or, for a parameter the
//! data do not determine, its one-sided 95 % bound ([`profile`]); the combinations a
//! record does determine (the slow part's `f^-2` amplitude `q2/tau2`) and the tracer's
//! `alpha_17c = alpha tau1` are reported beside them ([`Derived`]).
//!
//! Model comparison: `AIC = 2 NLL + 2k`, `BIC = 2 NLL + k ln n` with `n = sum nu / 2` for Whittle;
//! `n ln(RSS/n) + 2k` and `n ln(RSS/n) + k ln n` (n = points) for log least squares; `k` is the
//! number of free parameters.

pub mod data;
pub mod objective;
pub mod optimize;
mod output;
pub mod profile;
mod record;
mod special;
pub mod start;
pub mod uncertainty;

pub use data::SpectrumData;
pub use output::{spectrum_for, write_fit};

use crate::langevin::Model;
use objective::Problem;
pub use record::{FailedFit, FitRecord, PointFits};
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

/// Largest relative curvature error `stderr / p` read as `p +- stderr`; above it the
/// likelihood is too far from quadratic in `ln p` (a 1-sigma step changes `p` by more than
/// a third) and the profile gives the interval or bound instead.
pub const TRUSTED_RELATIVE_ERROR: f64 = 0.3;

/// How many times a fit restarts from a higher likelihood its profiles met.
const PROFILE_RESTARTS: usize = 2;

/// Which objective to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Debiased Whittle likelihood: the Hann-tapered periodogram against its expectation for
    /// the record (the boxcar one's for boxcar data).
    #[default]
    Whittle,
    /// Whittle likelihood of the raw (boxcar) periodogram against the infinite-record sampled
    /// spectrum (the estimator of 0.2; biased for slow modes).
    WhittlePlain,
    /// Log least squares (log-binned spectra).
    LogLsq,
    /// Exact Gaussian likelihood of the series (Kalman filter).
    Exact,
}

impl std::str::FromStr for Objective {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "whittle" => Ok(Self::Whittle),
            "whittle-plain" => Ok(Self::WhittlePlain),
            "log-lsq" => Ok(Self::LogLsq),
            "exact" => Ok(Self::Exact),
            _ => Err(format!(
                "unknown objective `{s}` (whittle, whittle-plain, log-lsq or exact)"
            )),
        }
    }
}

impl std::fmt::Display for Objective {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Whittle => "whittle",
            Self::WhittlePlain => "whittle-plain",
            Self::LogLsq => "log-lsq",
            Self::Exact => "exact",
        })
    }
}

/// Kurtosis above which a fitted series counts as far from Gaussian (3): the Whittle
/// likelihood, its curvature errors and its profiles all assume a Gaussian process.
pub const NON_GAUSSIAN_KURTOSIS: f64 = 10.0;

/// The warning a fit of a series of kurtosis `k` carries when `k` exceeds
/// [`NON_GAUSSIAN_KURTOSIS`]: its errors and intervals understate the scatter between records
/// (measured on the paper-scale Omega, kurtosis 100-5000: fits of its first 5, 10 and 20 s
/// differ by many of their own standard errors, results/plati2020/run_length.md).
pub fn non_gaussian_warning(k: f64) -> Option<String> {
    (k > NON_GAUSSIAN_KURTOSIS).then(|| {
        format!(
            "{NON_GAUSSIAN} (kurtosis {k:.0}, Gaussian 3): the errors and intervals assume a Gaussian process and understate the scatter between records; read them as lower bounds"
        )
    })
}

/// How [`non_gaussian_warning`] begins.
pub const NON_GAUSSIAN: &str = "the series is far from Gaussian";

/// Whether a fit's warnings say its series is far from Gaussian ([`non_gaussian_warning`]):
/// then its errors are lower bounds and its intervals too narrow, and no `x +- e` is printed.
pub fn is_non_gaussian(warnings: &[String]) -> bool {
    warnings.iter().any(|w| w.starts_with(NON_GAUSSIAN))
}

/// What the data say about one parameter.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
#[serde(tag = "status", rename_all = "kebab-case")]
pub enum Estimate {
    /// Held by the user or the model.
    Fixed,
    /// The curvature standard error is trustworthy: `value +- stderr`.
    Stderr { stderr: f64 },
    /// Determined, but the curvature error is not trustworthy: the 95 % profile-likelihood
    /// interval.
    Interval { lo: f64, hi: f64 },
    /// Not determined by these data: the one-sided 95 % bounds that exist, and why.
    Undetermined {
        lower: Option<f64>,
        upper: Option<f64>,
        reason: String,
    },
}

impl Estimate {
    /// A trustworthy standard error, if there is one.
    pub fn stderr(&self) -> Option<f64> {
        match self {
            Self::Stderr { stderr } => Some(*stderr),
            _ => None,
        }
    }

    /// [`Self::describe`] for the fit of a series far from Gaussian ([`is_non_gaussian`]):
    /// the error is a lower bound (`s.e. >= 1.2e-3 (non-Gaussian)`), the interval too narrow.
    pub fn describe_for(&self, non_gaussian: bool) -> String {
        match self {
            Self::Stderr { stderr } if non_gaussian => {
                format!("s.e. >= {stderr:.3e} (non-Gaussian)")
            }
            Self::Interval { .. } if non_gaussian => {
                format!("{}, too narrow (non-Gaussian)", self.describe())
            }
            _ => self.describe(),
        }
    }

    /// One line for tables: `+- 1.2e-3`, `95%: 1e2 .. 3e3`, `undetermined, > 8e2 (95%)`.
    pub fn describe(&self) -> String {
        let b = |v: Option<f64>, op: &str| v.map(|v| format!("{op} {v:.3e}"));
        match self {
            Self::Fixed => "fixed".into(),
            Self::Stderr { stderr } => format!("+- {stderr:.3e}"),
            Self::Interval { lo, hi } => format!("95%: {lo:.3e} .. {hi:.3e}"),
            Self::Undetermined { lower, upper, .. } => {
                let parts: Vec<String> = [b(*lower, ">"), b(*upper, "<")]
                    .into_iter()
                    .flatten()
                    .collect();
                if parts.is_empty() {
                    "undetermined, no bound".into()
                } else {
                    format!("undetermined, {} (95%)", parts.join(" and "))
                }
            }
        }
    }
}

/// A combination of parameters reported beside them: the slow part's `f^-2` amplitude
/// `q2/tau2` (determined even when `tau2` is not: `S_2(f) -> q2 / (4 pi^3 f^2 tau2)` for
/// `f >> 1/tau2`), or the tracer's `alpha_17c = alpha tau1` (the coupling in the reading of
/// the paper's Eq. 17c, physics.md section 3).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Derived {
    pub name: String,
    pub units: String,
    pub value: f64,
    /// Delta-method standard error from the covariance (`None` where it is not finite).
    pub stderr: Option<f64>,
    pub doc: String,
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
    /// The series itself (for [`Objective::Exact`]; its mean is removed there).
    pub series: Option<std::sync::Arc<[f64]>>,
    /// Compute profile-likelihood intervals where the curvature error is not trustworthy.
    pub profile: bool,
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
            series: None,
            profile: true,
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
    /// Per parameter: what the data say about it (trustworthy error, interval, or bound).
    pub estimates: Vec<Estimate>,
    /// Combinations reported beside the parameters.
    pub derived: Vec<Derived>,
    /// Duration of the record fitted [s] (`N dt`), where known.
    pub record_time: Option<f64>,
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

/// Fit `model` to the spectrum `data` (and, for [`Objective::Exact`], to the series
/// `opts.series` itself, starting from the debiased Whittle fit of `data`).
pub fn fit(
    model: &dyn Model,
    data: &SpectrumData,
    opts: &FitOptions,
) -> Result<FitResult, FitError> {
    if opts.objective == Objective::Exact {
        return fit_exact(model, data, opts);
    }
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
    let optimize::Local { x, cost, converged } =
        optimize::polish(&problem, nm.expect("at least one start"), 200);

    let mut params = problem.full(&x);
    model.canonical(&mut params, &fixed);
    let x = problem.to_x(&params);
    let unc = uncertainty::from_fisher(&problem, &x, cost);
    let mut warnings = vec![];
    if opts.objective == Objective::Whittle && problem.record.is_none() {
        warnings.push(
            "the data carry no record length (or the fit is of the continuous spectrum): \
             compared with the infinite-record spectrum, as whittle-plain (biased where a model \
             time is not much shorter than the record)"
                .into(),
        );
    }
    let record_time = data
        .record
        .zip(opts.sampling)
        .map(|(r, dt)| r.n as f64 * dt);
    let n_eff = fitted.n_effective();
    let n_pts = fitted.f.len();
    Ok(finish_or_restart(
        &problem,
        Fitted {
            x,
            cost,
            converged,
            unc,
            n_points: n_pts,
            n_effective: n_eff,
            record_time,
            warnings,
            n_evals: explore_evals,
        },
        opts,
    ))
}

/// An optimum before its report: free log-parameters, centred objective, covariance.
#[derive(Clone)]
struct Fitted {
    x: Vec<f64>,
    cost: f64,
    converged: bool,
    unc: uncertainty::Uncertainty,
    n_points: usize,
    n_effective: f64,
    record_time: Option<f64>,
    warnings: Vec<String>,
    /// Evaluations outside `problem` (exploration).
    n_evals: u64,
}

/// The exact likelihood of the series `opts.series` (mean removed) by a Kalman filter,
/// maximised from the debiased Whittle fit of `data`; errors from the observed information.
fn fit_exact(
    model: &dyn Model,
    data: &SpectrumData,
    opts: &FitOptions,
) -> Result<FitResult, FitError> {
    let series = opts.series.as_ref().ok_or_else(|| {
        FitError::Data("the exact likelihood needs the series itself (FitOptions::series)".into())
    })?;
    let dt = opts.sampling.ok_or_else(|| {
        FitError::Data("the exact likelihood needs the sampling step (not --continuous)".into())
    })?;
    let start = fit(
        model,
        data,
        &FitOptions {
            objective: Objective::Whittle,
            profile: false,
            ..opts.clone()
        },
    )?;
    let mean = series.iter().sum::<f64>() / series.len() as f64;
    let y: Vec<f64> = series.iter().map(|v| v - mean).collect();
    let free: Vec<usize> = (0..start.params.len())
        .filter(|&i| !start.fixed[i])
        .collect();
    let problem = objective::Problem::new(
        model,
        data,
        start.params.clone(),
        free.clone(),
        Objective::Exact,
        Some(dt),
        None,
    )
    .with_series(&y);
    let x0 = problem.to_x(&start.params);
    let nm = optimize::nelder_mead(&problem, &x0, 0.05, 300 * free.len() as u64);
    let optimize::Local { x, cost, converged } = optimize::polish(&problem, nm, 100);
    let unc = uncertainty::from_hessian(&problem, &x, cost);
    let mut warnings = vec![];
    if opts.fmin.is_some() || opts.fmax.is_some() || !opts.exclude.is_empty() {
        warnings.push(
            "the exact likelihood uses the whole series: the band limits and excluded bands \
             (e.g. a driving peak) apply only to its Whittle start"
                .into(),
        );
    }
    if opts.msd.is_some() {
        warnings.push("the exact likelihood ignores the joint MSD term".into());
    }
    Ok(finish_or_restart(
        &problem,
        Fitted {
            x,
            cost,
            converged,
            unc,
            n_points: y.len(),
            n_effective: y.len() as f64,
            record_time: Some(y.len() as f64 * dt),
            warnings,
            n_evals: start.n_evals,
        },
        opts,
    ))
}

/// The report of an optimum: information criteria, covariance, an [`Estimate`] per parameter
/// (profiles where the curvature error is not trustworthy) and the [`Derived`] combinations.
/// Also returns the free log-parameters of a higher likelihood a profile met, if any.
fn finish(problem: &Problem, r: Fitted, opts: &FitOptions) -> (FitResult, Option<Vec<f64>>) {
    let model = problem.model;
    let info = model.params();
    let free = &problem.free;
    let k = free.len();
    let params = problem.full(&r.x);
    let fixed: Vec<bool> = (0..info.len()).map(|i| !free.contains(&i)).collect();
    let mut warnings = r.unc.warnings.clone();
    warnings.extend(r.warnings);
    if !r.converged {
        warnings.push("the optimiser stopped at its iteration limit".into());
    }
    let redundant_free = model
        .redundant()
        .filter(|n| model.param_index(n).is_some_and(|i| !fixed[i]));
    if let Some(name) = redundant_free {
        warnings.push(format!(
            "with every parameter free the spectrum of model {} does not determine all of them (one \
             flat direction): hold {name} fixed (the paper holds q at the measured variance of omega)",
            model.name()
        ));
    }
    // the reported objective is the full one (the optimisers saw it centred)
    let cost = r.cost + problem.offset;
    let (n_eff, n_pts) = (r.n_effective, r.n_points);
    let (aic, bic) = match problem.objective {
        Objective::Whittle | Objective::WhittlePlain => (
            2.0 * cost + 2.0 * k as f64,
            2.0 * cost + k as f64 * n_eff.ln(),
        ),
        Objective::Exact => (
            2.0 * cost + 2.0 * k as f64,
            2.0 * cost + k as f64 * (n_pts as f64).ln(),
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
        stderr[i] = r.unc.cov[(a, a)].sqrt();
        log_stderr[i] = stderr[i] / params[i];
        for (b, &j) in free.iter().enumerate() {
            covariance[i][j] = r.unc.cov[(a, b)];
        }
    }
    // -ln L differences per objective difference (log least squares: residual variance
    // estimated at the optimum)
    let scale = match problem.objective {
        Objective::LogLsq => (n_pts as f64 - k as f64).max(1.0) / (2.0 * r.cost.max(1e-300)),
        _ => 1.0,
    };
    let c0 = problem.cost(&r.x);
    // a point of higher likelihood met by a profile: (Delta, free log-parameters)
    let mut better: Option<(f64, Vec<f64>)> = None;
    let mut estimates = vec![Estimate::Fixed; nfull];
    // why the curvature error of parameter i is not to be read (None: it is)
    let untrusted = |i: usize| -> Option<String> {
        let pi = &info[i];
        if fixed[i] {
            None
        } else if pi.units == "s"
            && pi.kind == crate::langevin::ParamKind::Positive
            && r.record_time.is_some_and(|t| params[i] > t / 3.0)
        {
            Some(format!(
                "{} = {:.3e} s is longer than a third of the record ({:.3e} s)",
                pi.name,
                params[i],
                r.record_time.unwrap_or(f64::NAN)
            ))
        } else if pi.units == "s"
            && pi.kind == crate::langevin::ParamKind::Positive
            && problem
                .sampling
                .is_some_and(|dt| params[i] <= dt * (1.0 + 1e-6))
        {
            Some(format!(
                "{} = {:.3e} s is at the sampling step ({:.3e} s), the shortest time searched: the \
                 samples see a time that short only as white noise",
                pi.name,
                params[i],
                problem.sampling.unwrap_or(f64::NAN)
            ))
        } else if !stderr[i].is_finite() {
            Some("the likelihood is flat at the optimum".into())
        } else if log_stderr[i].is_nan() || log_stderr[i] > TRUSTED_RELATIVE_ERROR {
            Some(format!(
                "relative curvature error {:.2} > {TRUSTED_RELATIVE_ERROR}",
                log_stderr[i]
            ))
        } else {
            None
        }
    };
    // the time tau_k of the mode whose variance is parameter i (q_k)
    let time_of = |i: usize| {
        info[i]
            .name
            .strip_prefix('q')
            .filter(|k| !k.is_empty())
            .and_then(|k| model.param_index(&format!("tau{k}")))
    };
    for (a, &i) in free.iter().enumerate() {
        let pi = &info[i];
        // the variance q_k of a mode goes with its time tau_k: when the time is not
        // determined its variance is not either (only q_k / tau_k is)
        let partner = time_of(i)
            .and_then(&untrusted)
            .map(|w| format!("its time: {w}"));
        let why = untrusted(i).or(partner);
        let se = stderr[i];
        let flat = !se.is_finite();
        estimates[i] = if flat && redundant_free.is_some() {
            Estimate::Undetermined {
                lower: None,
                upper: None,
                reason: format!(
                    "on the flat direction of model {} (hold {} fixed)",
                    model.name(),
                    redundant_free.unwrap_or_default()
                ),
            }
        } else if why.is_none() {
            Estimate::Stderr { stderr: se }
        } else if !opts.profile {
            Estimate::Undetermined {
                lower: None,
                upper: None,
                reason: "curvature error not trustworthy and no profile computed".into(),
            }
        } else {
            let step0 = if log_stderr[i].is_finite() {
                log_stderr[i].clamp(0.05, 0.5)
            } else {
                0.3
            };
            let pr = profile::profile(problem, &r.x, c0, a, scale, step0);
            if pr.min_delta < better.as_ref().map_or(-0.05, |b| b.0) {
                better = Some((pr.min_delta, pr.best_x.clone()));
            }
            if pr.min_delta < -0.05 {
                warnings.push(format!(
                    "the profile of {} found a likelihood higher by {:.3} than at the reported optimum \
                     (the optimiser stopped in a local optimum)",
                    pi.name, -pr.min_delta
                ));
            }
            let why = why.unwrap_or_default();
            match (pr.lower, pr.upper) {
                (Some(lo), Some(hi)) => Estimate::Interval { lo, hi },
                (lo, hi) => Estimate::Undetermined {
                    lower: lo.and(pr.lower_one_sided),
                    upper: hi.and(pr.upper_one_sided),
                    reason: format!(
                        "{why}; the profile likelihood stays within the 95% level {}",
                        match (lo, hi) {
                            (None, None) => "on both sides (factor 1e6)".to_string(),
                            (None, _) => "towards 0".to_string(),
                            _ => "towards infinity".to_string(),
                        }
                    ),
                },
            }
        };
        if let Estimate::Undetermined { .. } = &estimates[i] {
            if !flat {
                // the curvature error is not to be read
                warnings.push(format!(
                    "{} is not determined by these data: {}",
                    pi.name,
                    estimates[i].describe()
                ));
            }
        }
    }
    // a variance whose time is not bounded above is not either: q_k ~ tau_k along the
    // direction the data do not see, so an upper end of its profile is where the held
    // time (or the search's cap) stopped it, not the data
    for &i in free {
        let Some(t) = time_of(i) else {
            continue;
        };
        if !matches!(estimates[t], Estimate::Undetermined { upper: None, .. }) {
            continue;
        }
        let lower = match &estimates[i] {
            Estimate::Interval { lo, .. } => Some(*lo),
            Estimate::Undetermined { lower, upper, .. } if upper.is_some() => *lower,
            _ => continue,
        };
        estimates[i] = Estimate::Undetermined {
            lower,
            upper: None,
            reason: format!(
                "its time {} is not bounded above, and {} grows with it",
                info[t].name, info[i].name
            ),
        };
        let head = format!("{} is not determined by these data: ", info[i].name);
        warnings.retain(|w| !w.starts_with(&head));
        warnings.push(format!("{head}{}", estimates[i].describe()));
    }
    let derived = derived(model, &params, &fixed, &covariance);
    let result = FitResult {
        model: model.name().into(),
        names: info.iter().map(|i| i.name.to_string()).collect(),
        params,
        stderr,
        log_stderr,
        fixed,
        covariance,
        objective_kind: problem.objective,
        objective: cost,
        aic,
        bic,
        fmin: problem.data.f.first().copied().unwrap_or(f64::NAN),
        fmax: problem.data.f.last().copied().unwrap_or(f64::NAN),
        n_points: n_pts,
        n_effective: n_eff,
        n_free: k,
        sampling: problem.sampling,
        n_evals: problem.evals.load(std::sync::atomic::Ordering::Relaxed) + r.n_evals,
        converged: r.converged,
        warnings,
        estimates,
        derived,
        record_time: r.record_time,
    };
    (result, better.map(|b| b.1))
}

/// Report the optimum `r` ([`finish`]); where a profile met a higher likelihood, polish from
/// that point and report again (at most [`PROFILE_RESTARTS`] times), so a spurious optimum
/// the starts fell into is not what is reported, and the restart is said in the warnings.
fn finish_or_restart(problem: &Problem, mut r: Fitted, opts: &FitOptions) -> FitResult {
    for round in 0..=PROFILE_RESTARTS {
        let (result, better) = finish(problem, r.clone(), opts);
        let Some(xb) = better.filter(|_| round < PROFILE_RESTARTS) else {
            return result;
        };
        let nm = optimize::nelder_mead(problem, &xb, 0.05, 300 * xb.len() as u64);
        let optimize::Local { x, cost, converged } = optimize::polish(problem, nm, 200);
        if cost >= r.cost {
            return result;
        }
        let mut params = problem.full(&x);
        problem.model.canonical(&mut params, &result.fixed);
        let x = problem.to_x(&params);
        r.warnings.push(format!(
            "restarted from a higher likelihood a profile met (by {:.3}): the first optimum \
             was local",
            r.cost - cost
        ));
        r.unc = match problem.objective {
            Objective::Exact => uncertainty::from_hessian(problem, &x, cost),
            _ => uncertainty::from_fisher(problem, &x, cost),
        };
        r.x = x;
        r.cost = cost;
        r.converged = converged;
    }
    unreachable!("the last round returns")
}

/// The [`Derived`] combinations of a model's parameters, with delta-method errors in
/// `ln`; where one factor lies on a flat direction (infinite variance) the error is that of
/// the other factor conditional on it, as the covariance of the others is: for `q2/tau2`
/// with `tau2 -> infinity` the direction along which the data see nothing is `q2 ~ tau2`,
/// and `q2/tau2` is what the conditional error of `q2` measures.
fn derived(model: &dyn Model, p: &[f64], fixed: &[bool], cov: &[Vec<f64>]) -> Vec<Derived> {
    let idx = |n: &str| model.param_index(n);
    // relative variance of p_i^a p_j^b
    let rel_var = |i: usize, a: f64, j: usize, b: f64| -> f64 {
        let r = |u: usize, v: usize| cov[u][v] / (p[u] * p[v]);
        let (vi, vj, cij) = (r(i, i), r(j, j), r(i, j));
        if vi.is_finite() && vj.is_finite() && cij.is_finite() {
            a * a * vi + b * b * vj + 2.0 * a * b * cij
        } else if vi.is_finite() {
            a * a * vi
        } else {
            b * b * vj
        }
    };
    let mut out = vec![];
    let se = |v: f64, rv: f64| (rv.is_finite() && rv >= 0.0).then(|| v * rv.sqrt());
    if let (Some(t2), Some(q2)) = (idx("tau2"), idx("q2")) {
        if !(fixed[t2] && fixed[q2]) {
            let v = p[q2] / p[t2];
            let rv = rel_var(q2, 1.0, t2, -1.0);
            out.push(Derived {
                name: "q2/tau2".into(),
                units: "s^-3".into(),
                value: v,
                stderr: se(v, rv),
                doc: "the slow part's f^-2 amplitude: S_2(f) -> q2 / (4 pi^3 f^2 tau2) for f >> 1/tau2 \
                      (determined even where tau2 is not)"
                    .into(),
            });
        }
    }
    if model.name() == "tracer3" {
        if let (Some(a), Some(t1)) = (idx("alpha"), idx("tau1")) {
            let v = p[a] * p[t1];
            let rv = rel_var(a, 1.0, t1, 1.0);
            out.push(Derived {
                name: "alpha_17c".into(),
                units: "1".into(),
                value: v,
                stderr: se(v.abs(), rv),
                doc: "alpha tau1: the dimensionless coupling of the paper's Eq. 17c reading; \
                      alpha itself is the rate of Eq. A7 (physics.md section 3)"
                    .into(),
            });
        }
    }
    out
}

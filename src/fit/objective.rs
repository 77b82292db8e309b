//! Objectives over the free parameters in log space, `x = ln p_free`.
//!
//! - Whittle (default, periodogram data): `-ln L = sum (nu/2) [ln S_model + S_hat / S_model]`
//!   (the data-only constant dropped), exact for independent `S_hat ~ S chi^2_nu / nu` (a Gamma
//!   likelihood, so a bin of many ordinates costs one term). The optimisers see it centred,
//!   `sum (nu/2) [r - ln(1 + r)]`, `r = S_hat / S_model - 1` (half the Gamma deviance, >= 0,
//!   O(number of bins) at the optimum): the same minimiser, without the `O(n)` constant
//!   `sum (nu/2)(ln S_hat + 1)` that would swamp differences of order 1e-9 for a 10^7-sample
//!   series. `S_model` is, for the debiased Whittle likelihood (`whittle`, Sykulski et al.,
//!   Biometrika 2019), the expected periodogram of the record's `N` samples
//!   ([`crate::langevin::LinearSde::expected_periodogram`]: the sampled spectrum seen through the
//!   Fejer kernel of a finite record, with the mean removal), and for `whittle-plain` the
//!   infinite-record sampled spectrum `S_d` (biased by 1.6-2x at the slow part's frequencies
//!   when a time of the model is not much shorter than the record).
//! - Exact (`exact`): `-ln L` of the (mean-removed) series itself by a Kalman filter on the
//!   exact discretisation ([`crate::langevin::LinearSde::neg_log_likelihood`]).
//! - Log least squares (log-binned spectra, the paper's practice):
//!   `sum w (ln S_hat - b(nu) - ln S_model)^2` with the bias of the log of a chi-square
//!   `b(nu) = psi(nu/2) - ln(nu/2)` removed and weights `w = 1 / psi_1(nu/2)` (the inverse
//!   variance of `ln S_hat`, -> `nu/2` for large `nu`).
//! - Optional MSD term (joint fit): `weight * sum (ln MSD_hat - ln MSD_model)^2`.

use super::special::{digamma, trigamma};
use super::{MsdData, Objective, SpectrumData};
use crate::langevin::{Model, SpectrumEvaluator};
use std::sync::atomic::{AtomicU64, Ordering};

/// Cost of parameters the model rejects (unstable, out of domain) or that give S <= 0.
pub const PENALTY: f64 = 1e100;

/// The fitting problem: data, model, which parameters are free, and the objective.
pub struct Problem<'a> {
    pub model: &'a dyn Model,
    pub data: &'a SpectrumData,
    /// Full parameter vector; the free entries are overwritten from `x`.
    pub base: Vec<f64>,
    /// Indices of the free parameters.
    pub free: Vec<usize>,
    pub objective: Objective,
    /// Fit the spectrum of the process sampled at this step (aliasing) instead of `S(f)`.
    pub sampling: Option<f64>,
    pub msd: Option<&'a MsdData>,
    /// Log-lsq targets `ln S_hat - b(nu)` and weights (empty for Whittle).
    lsq_target: Vec<f64>,
    lsq_weight: Vec<f64>,
    /// `cost_full - cost`: `sum (nu/2)(ln S_hat + 1)` for Whittle, 0 for log least squares.
    pub offset: f64,
    /// Frequencies at which the model is evaluated ([`Problem::eval_bins`]).
    nodes: Vec<f64>,
    /// The periodogram's record (length and taper), for the debiased Whittle likelihood.
    pub record: Option<super::data::Record>,
    /// The mean-removed series, for the exact likelihood.
    pub series: Option<&'a [f64]>,
    /// Per full parameter, the range `[floor, cap]` a search may give it: for a time, the
    /// sampling step to [`TIME_CAP_RECORDS`] records; unbounded otherwise.
    caps: Vec<(f64, f64)>,
    pub evals: AtomicU64,
}

/// A model time is searched from the sampling step (a shorter one is white noise to the
/// samples: the sampled spectrum of an OU with `tau << dt` is flat to Nyquist, which no model
/// here means) up to this many record lengths `T` (`N dt`, or `1 / f_min` of
/// data without a record) and held there beyond: the data see a time longer than a few `T`
/// only through `q/tau` (the likelihood is flat out there), while the sampled spectrum of a
/// mode with `tau >> T` at fixed `q/tau` cancels digits as `q` grows (relative precision
/// ~ `1e-16 q / S`), so an unbounded search meets rounding noise dressed as structure near
/// `tau ~ 1e16 s`. A time at the cap is reported undetermined with its lower bound.
pub const TIME_CAP_RECORDS: f64 = 1e4;

impl<'a> Problem<'a> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: &'a dyn Model,
        data: &'a SpectrumData,
        base: Vec<f64>,
        free: Vec<usize>,
        objective: Objective,
        sampling: Option<f64>,
        msd: Option<&'a MsdData>,
    ) -> Self {
        let (lsq_target, lsq_weight) = match objective {
            Objective::Whittle | Objective::WhittlePlain | Objective::Exact => (vec![], vec![]),
            Objective::LogLsq => data
                .s
                .iter()
                .zip(&data.dof)
                .map(|(s, nu)| {
                    (
                        s.ln() - (digamma(nu / 2.0) - (nu / 2.0).ln()),
                        1.0 / trigamma(nu / 2.0),
                    )
                })
                .unzip(),
        };
        let offset = match objective {
            Objective::Whittle | Objective::WhittlePlain => data
                .s
                .iter()
                .zip(&data.dof)
                .map(|(s, nu)| 0.5 * nu * (s.ln() + 1.0))
                .sum(),
            Objective::LogLsq | Objective::Exact => 0.0,
        };
        let mut nodes = Vec::with_capacity(data.f.len());
        for (i, &f) in data.f.iter().enumerate() {
            match data.spread_at(i) {
                d if d > 0.0 => nodes.extend([f - d, f + d]),
                _ => nodes.push(f),
            }
        }
        let record = data
            .record
            .filter(|_| objective == Objective::Whittle && sampling.is_some());
        let t_record = match (data.record, sampling) {
            (Some(r), Some(dt)) => r.n as f64 * dt,
            _ => 1.0 / data.f.iter().copied().fold(f64::INFINITY, f64::min),
        };
        let caps = model
            .params()
            .iter()
            .map(|pi| {
                if pi.units == "s" && pi.kind == crate::langevin::ParamKind::Positive {
                    (sampling.unwrap_or(0.0), TIME_CAP_RECORDS * t_record)
                } else {
                    (0.0, f64::INFINITY)
                }
            })
            .collect();
        Self {
            nodes,
            record,
            series: None,
            caps,
            offset,
            model,
            data,
            base,
            free,
            objective,
            sampling,
            msd,
            lsq_target,
            lsq_weight,
            evals: AtomicU64::new(0),
        }
    }

    /// The same problem with other held values and free parameters (a profile's inner fit).
    pub fn restricted(&self, base: Vec<f64>, free: Vec<usize>) -> Self {
        let mut p = Problem::new(
            self.model,
            self.data,
            base,
            free,
            self.objective,
            self.sampling,
            self.msd,
        );
        p.series = self.series;
        p
    }

    /// The exact-likelihood problem on the mean-removed series `y` at step `dt` (the
    /// spectral data only name the problem's band in reports).
    pub fn with_series(mut self, y: &'a [f64]) -> Self {
        self.series = Some(y);
        self
    }

    /// The model's spectrum the data are compared with: the expected periodogram of the
    /// record (debiased Whittle), the sampled spectrum, or the continuous one.
    pub fn evaluator(&self, sde: &crate::langevin::LinearSde) -> SpectrumEvaluator {
        let obs = self.model.observable();
        match (self.record, self.sampling) {
            (Some(r), Some(dt)) => sde.expected_periodogram(obs, dt, r.n, r.window),
            _ => sde.evaluator(obs, self.sampling),
        }
    }

    /// Log-least-squares weights `1 / psi_1(nu/2)` (empty for Whittle).
    pub fn lsq_weights(&self) -> &[f64] {
        &self.lsq_weight
    }

    /// Full parameters from the free log-parameters.
    pub fn full(&self, x: &[f64]) -> Vec<f64> {
        let mut p = self.base.clone();
        for (k, &i) in self.free.iter().enumerate() {
            p[i] = self.clamp(i, x[k].exp());
        }
        p
    }

    /// Parameter `i` held to the range a search may give it (the sampling step to
    /// [`TIME_CAP_RECORDS`] records for a time).
    pub fn clamp(&self, i: usize, v: f64) -> f64 {
        v.clamp(self.caps[i].0, self.caps[i].1)
    }

    /// Free log-parameters from full parameters.
    pub fn to_x(&self, p: &[f64]) -> Vec<f64> {
        self.free.iter().map(|&i| p[i].ln()).collect()
    }

    /// Model spectrum at the data frequencies, `None` when the parameters are rejected.
    pub fn predict(&self, p: &[f64]) -> Option<Vec<f64>> {
        let sde = self.model.build(p).ok()?;
        let out = self.eval_bins(&self.evaluator(&sde));
        out.iter().all(|v| v.is_finite() && *v > 0.0).then_some(out)
    }

    /// An evaluator's spectrum for each data value: at `f` for a single ordinate, the mean of
    /// the two nodes `f +- spread` for a bin (exact for a spectrum quadratic across the bin,
    /// so the binned likelihood compares a bin with its expectation to `O(spread^4)`).
    pub fn eval_bins(&self, ev: &SpectrumEvaluator) -> Vec<f64> {
        let mut at = vec![0.0; self.nodes.len()];
        ev.eval_into(&self.nodes, &mut at);
        let mut out = Vec::with_capacity(self.data.f.len());
        let mut k = 0;
        for i in 0..self.data.f.len() {
            if self.data.spread_at(i) > 0.0 {
                out.push(0.5 * (at[k] + at[k + 1]));
                k += 2;
            } else {
                out.push(at[k]);
                k += 1;
            }
        }
        out
    }

    /// Objective at full parameters `p` (for Whittle the negative log-likelihood of the
    /// module doc, [`PENALTY`] for rejected parameters).
    pub fn cost_full(&self, p: &[f64]) -> f64 {
        match self.centred_full(p) {
            c if c >= PENALTY => PENALTY,
            c => c + self.offset,
        }
    }

    /// Objective minus its data-only constant [`Problem::offset`] (what the optimisers
    /// minimise).
    pub fn centred_full(&self, p: &[f64]) -> f64 {
        self.evals.fetch_add(1, Ordering::Relaxed);
        if let (Objective::Exact, Some(y), Some(dt)) = (self.objective, self.series, self.sampling)
        {
            return self
                .model
                .build(p)
                .ok()
                .and_then(|sde| sde.neg_log_likelihood(self.model.observable(), dt, y))
                .unwrap_or(PENALTY);
        }
        let Some(m) = self.predict(p) else {
            return PENALTY;
        };
        let d = self.data;
        let mut c = match self.objective {
            Objective::Whittle | Objective::WhittlePlain | Objective::Exact => (0..m.len())
                .map(|i| {
                    let r = (d.s[i] - m[i]) / m[i];
                    0.5 * d.dof[i] * (r - r.ln_1p())
                })
                .sum::<f64>(),
            Objective::LogLsq => (0..m.len())
                .map(|i| self.lsq_weight[i] * (self.lsq_target[i] - m[i].ln()).powi(2))
                .sum::<f64>(),
        };
        if let Some(msd) = self.msd {
            let Ok(sde) = self.model.build(p) else {
                return PENALTY;
            };
            let obs = self.model.observable();
            for (t, v) in msd.lag.iter().zip(&msd.msd) {
                let mm = sde.msd(obs, *t);
                if mm.is_nan() || mm <= 0.0 {
                    return PENALTY;
                }
                c += msd.weight * (v.ln() - mm.ln()).powi(2);
            }
        }
        if c.is_finite() {
            c
        } else {
            PENALTY
        }
    }

    /// Centred objective ([`Problem::centred_full`]) at free log-parameters `x`.
    pub fn cost(&self, x: &[f64]) -> f64 {
        self.centred_full(&self.full(x))
    }

    /// Central-difference gradient in log space.
    pub fn gradient(&self, x: &[f64]) -> Vec<f64> {
        let h = 1e-6;
        let mut g = vec![0.0; x.len()];
        let mut y = x.to_vec();
        for i in 0..x.len() {
            y[i] = x[i] + h;
            let fp = self.cost(&y);
            y[i] = x[i] - h;
            let fm = self.cost(&y);
            y[i] = x[i];
            g[i] = (fp - fm) / (2.0 * h);
        }
        g
    }
}

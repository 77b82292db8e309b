//! The fitted data: band selection, excluded bands, and compression of many periodogram
//! ordinates into log-spaced bins.
//!
//! Compression (the binned Whittle likelihood): the ordinates of one bin are replaced by their
//! dof-weighted mean `S_hat = sum nu_i s_i / sum nu_i` at the dof-weighted mean frequency,
//! with `nu = sum nu_i` degrees of freedom. When the model spectrum is nearly constant across
//! a bin this leaves the Whittle log-likelihood unchanged (`sum (nu_i/2)(ln S + s_i/S)`), and it
//! makes a 10^6-sample series cost a few hundred model evaluations instead of 5 10^5. Bins
//! narrower than the ordinate spacing keep single ordinates, so the low frequencies are
//! never merged.

use super::FitError;
use crate::langevin::SpectrumScales;
use crate::spectra::{periodogram, PeriodogramOpts, Window};

/// A spectrum to fit: frequencies [Hz], values (paper convention), chi-square degrees of
/// freedom of each value (2 for a raw periodogram ordinate, ~2K for a K-segment Welch
/// average, the sum over a log bin).
#[derive(Debug, Clone, Default)]
pub struct SpectrumData {
    pub f: Vec<f64>,
    pub s: Vec<f64>,
    pub dof: Vec<f64>,
    /// Dof-weighted standard deviation [Hz] of the ordinate frequencies merged into each
    /// value (set by [`SpectrumData::compress`]; empty for single ordinates). The fitter
    /// compares a bin with the model's mean over it (two nodes `f +- spread`), not with the
    /// model at the mean frequency: the latter is biased by `(S''/2) spread^2` (5e-4 relative
    /// for `S ~ f^-2` at 50 bins per decade, one standard error of tau at 10^7 samples).
    pub spread: Vec<f64>,
    /// The record these ordinates are the periodogram of (set by [`SpectrumData::periodogram`]
    /// and [`SpectrumData::raw_periodogram`]): with it the debiased Whittle likelihood compares
    /// them with the expected periodogram of `N` samples through that taper; `None` for data
    /// of other origin (the fit then uses the sampled spectrum and says so).
    pub record: Option<Record>,
}

/// A periodogram's record: its number of samples and its taper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    /// Samples `N` of the series.
    pub n: usize,
    pub window: Window,
}

impl SpectrumData {
    /// Check lengths and values; errors say which index is bad.
    pub fn validate(&self) -> Result<(), FitError> {
        if self.f.len() != self.s.len() || self.f.len() != self.dof.len() {
            return Err(FitError::Data(format!(
                "f, S and dof have different lengths ({}, {}, {})",
                self.f.len(),
                self.s.len(),
                self.dof.len()
            )));
        }
        if !(self.spread.is_empty() || self.spread.len() == self.f.len()) {
            return Err(FitError::Data(format!(
                "{} frequency spreads for {} ordinates",
                self.spread.len(),
                self.f.len()
            )));
        }
        for i in 0..self.f.len() {
            let ok = self.f[i].is_finite()
                && self.s[i].is_finite()
                && self.dof[i].is_finite()
                && self.dof[i] > 0.0;
            if !ok {
                return Err(FitError::Data(format!(
                    "ordinate {i}: f = {}, S = {}, dof = {} (finite values and dof > 0 needed)",
                    self.f[i], self.s[i], self.dof[i]
                )));
            }
        }
        Ok(())
    }

    /// Keep `fmin <= f <= fmax`, `f > 0`, `S > 0`, outside every `[lo, hi]` of `exclude`.
    pub fn select(
        &self,
        fmin: Option<f64>,
        fmax: Option<f64>,
        exclude: &[(f64, f64)],
    ) -> SpectrumData {
        let keep = |i: usize| {
            let f = self.f[i];
            f > 0.0
                && self.s[i] > 0.0
                && fmin.is_none_or(|lo| f >= lo)
                && fmax.is_none_or(|hi| f <= hi)
                && !exclude.iter().any(|(lo, hi)| f >= *lo && f <= *hi)
        };
        let idx: Vec<usize> = (0..self.f.len()).filter(|&i| keep(i)).collect();
        SpectrumData {
            f: idx.iter().map(|&i| self.f[i]).collect(),
            s: idx.iter().map(|&i| self.s[i]).collect(),
            dof: idx.iter().map(|&i| self.dof[i]).collect(),
            spread: if self.spread.is_empty() {
                vec![]
            } else {
                idx.iter().map(|&i| self.spread[i]).collect()
            },
            record: self.record,
        }
    }

    /// The spread of ordinate `i` (0 for a single ordinate).
    pub fn spread_at(&self, i: usize) -> f64 {
        self.spread.get(i).copied().unwrap_or(0.0)
    }

    /// Merge ordinates into log bins of `per_decade` bins per decade (see the module doc).
    /// Input must be sorted by frequency.
    pub fn compress(&self, per_decade: f64) -> SpectrumData {
        let mut out = SpectrumData {
            record: self.record,
            ..Default::default()
        };
        let mut i = 0;
        let n = self.f.len();
        while i < n {
            let bin = (self.f[i].log10() * per_decade).floor();
            let (mut nu, mut sf, mut sf2, mut ss) = (0.0, 0.0, 0.0, 0.0);
            while i < n && (self.f[i].log10() * per_decade).floor() == bin {
                nu += self.dof[i];
                sf += self.dof[i] * self.f[i];
                sf2 += self.dof[i] * (self.f[i] * self.f[i] + self.spread_at(i).powi(2));
                ss += self.dof[i] * self.s[i];
                i += 1;
            }
            let fm = sf / nu;
            out.f.push(fm);
            out.s.push(ss / nu);
            out.dof.push(nu);
            out.spread.push((sf2 / nu - fm * fm).max(0.0).sqrt());
        }
        out
    }

    /// Effective number of independent ordinates, `sum dof / 2`.
    pub fn n_effective(&self) -> f64 {
        self.dof.iter().sum::<f64>() / 2.0
    }

    /// Coarse features for starting values: band, `4 pi integral S df`, and a smoothed copy at
    /// five bins per decade.
    pub fn scales(&self) -> SpectrumScales {
        let n = self.f.len();
        let mut variance = 0.0;
        for i in 1..n {
            variance += 0.5 * (self.s[i] + self.s[i - 1]) * (self.f[i] - self.f[i - 1]);
        }
        variance *= 4.0 * std::f64::consts::PI;
        let coarse = self.compress(5.0);
        SpectrumScales {
            fmin: self.f[0],
            fmax: self.f[n - 1],
            variance,
            f: coarse.f,
            s: coarse.s,
        }
    }
}

impl From<&crate::spectra::Spectrum> for SpectrumData {
    fn from(s: &crate::spectra::Spectrum) -> Self {
        Self {
            f: s.f.clone(),
            s: s.s.clone(),
            dof: s.dof.clone(),
            spread: vec![],
            record: None,
        }
    }
}

impl SpectrumData {
    /// The Hann-tapered periodogram of a series at step `dt` (mean removed, paper convention,
    /// [`crate::spectra::periodogram`]): the default fit's data. Neighbouring tapered ordinates
    /// are correlated (squared correlations `rho_j^2` = 4/9 and 1/36 at one and two ordinates
    /// for white noise, Percival & Walden Eq. 231b), so each carries the information of
    /// `dof = 2 / (1 + 2 sum_j rho_j^2)` = 36/35 independent chi^2_2 halves: with it the
    /// Whittle likelihood's curvature and likelihood-ratio intervals are those of the
    /// correlated ordinates (the composite-likelihood sandwich for a score smooth on the scale
    /// of two ordinates), where 2 per ordinate would understate every error by sqrt(35/18).
    pub fn periodogram(x: &[f64], dt: f64) -> Self {
        Self::of_window(x, dt, Window::Hann)
    }

    /// The raw (boxcar) periodogram of a series at step `dt`, mean removed, 2 dof per ordinate:
    /// the data of `whittle-plain` and of the boxcar debiased likelihood.
    pub fn raw_periodogram(x: &[f64], dt: f64) -> Self {
        Self::of_window(x, dt, Window::Boxcar)
    }

    fn of_window(x: &[f64], dt: f64, window: Window) -> Self {
        let opts = PeriodogramOpts {
            window,
            ..PeriodogramOpts::raw()
        };
        let p = periodogram(x, dt, &opts);
        let info = 1.0 + 2.0 * window.ordinate_correlation(x.len()).iter().sum::<f64>();
        let mut d: SpectrumData = (&p).into();
        for nu in &mut d.dof {
            *nu /= info;
        }
        d.record = Some(Record { n: x.len(), window });
        d
    }
}

//! Spectra and lag statistics of a series (physics.md section 2): periodogram and Welch PSD in
//! the paper's convention, log-binning with degrees of freedom kept for likelihood weights,
//! autocorrelation and the time-averaged MSD by FFT, and a streaming path that reads an HDF5
//! series in chunks ([`analyse_hdf5`]). Knows no model.
//!
//! Convention (paper Eq. 3 and 8b): S(f) = |dt sum_n x_n exp(-2 pi i f n dt)|^2 / (2 pi T),
//! T = n dt, f >= 0. An OU process of variance q and time tau has
//! S(f) = q tau / (pi [1 + (2 pi f tau)^2]); S = P / (4 pi) for a one-sided density P (scipy).

mod lag;
mod logbin;
mod output;
mod psd;
mod stream;
mod whole;
mod window;

pub use lag::{autocorrelation_direct, autocorrelation_fft, msd_direct, msd_fft, LagStream};
pub use logbin::{log_bin, log_bin_correlated};
pub use output::{analyse_into, Request, Written};
pub use psd::{
    periodogram, welch, Detrend, PeriodogramOpts, SegmentAverager, WelchOpts, WelchStream,
};
pub use stream::{analyse_hdf5, welch_hdf5, Analysis, AnalysisOpts};
pub use window::{neighbour_correlation, welch_dof, Window};

/// A one-sided spectrum in the paper's convention.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Spectrum {
    /// Frequencies [Hz], increasing.
    pub f: Vec<f64>,
    /// S(f) [x^2 s] (e.g. rad^2/s for Omega in rad/s).
    pub s: Vec<f64>,
    /// Equivalent chi-square degrees of freedom of each ordinate: S_hat ~ S chi2(nu) / nu.
    /// 2 per periodogram ordinate (1 at f = 0 and Nyquist), [`welch_dof`] for a Welch average,
    /// summed over merged ordinates by [`log_bin`].
    pub dof: Vec<f64>,
}

impl Spectrum {
    /// Number of ordinates.
    pub fn len(&self) -> usize {
        self.f.len()
    }

    pub fn is_empty(&self) -> bool {
        self.f.is_empty()
    }
}

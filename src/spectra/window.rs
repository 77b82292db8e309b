//! Data tapers for periodogram and Welch estimates, and the statistics of overlapping or
//! neighbouring tapered ordinates that the degrees of freedom need.

use std::f64::consts::TAU;
use std::str::FromStr;

/// A data window w_n, n = 0 .. N-1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Window {
    /// w_n = 1.
    Boxcar,
    /// Periodic Hann, w_n = 1/2 - 1/2 cos(2 pi n / N) (scipy's `get_window("hann", N)`, the
    /// default of `scipy.signal.welch`).
    #[default]
    Hann,
}

impl Window {
    /// The N coefficients.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        match self {
            Self::Boxcar => vec![1.0; n],
            Self::Hann => (0..n)
                .map(|k| 0.5 - 0.5 * (TAU * k as f64 / n as f64).cos())
                .collect(),
        }
    }

    /// Name as used on the command line and in the `window` attribute.
    pub fn name(self) -> &'static str {
        match self {
            Self::Boxcar => "boxcar",
            Self::Hann => "hann",
        }
    }

    /// Squared correlation between the periodogram ordinates k and k + j of one tapered
    /// segment of white Gaussian noise, j = 1, 2, ...:
    /// rho_j^2 = |sum_n w_n^2 exp(-2 pi i j n / N)|^2 / (sum_n w_n^2)^2
    /// (Percival & Walden 1993, Eq. 231b). Zero for the boxcar; 4/9 and 1/36 for Hann, then 0.
    /// This is [`neighbour_correlation`] of a single segment.
    pub fn ordinate_correlation(self, n: usize) -> Vec<f64> {
        neighbour_correlation(&self.coefficients(n), n, 1)
    }
}

/// Largest frequency lag kept by [`neighbour_correlation`].
const MAX_NEIGHBOUR_LAG: usize = 256;

/// Effective squared correlation r_j between Welch ordinates j apart (j = 1, 2, ...), white
/// Gaussian noise, K segments of w.len() = N samples shifted by `step`:
///
/// r_j = sum_{|p|<K} (1 - |p|/K) rho(p, j)^2 / sum_{|p|<K} (1 - |p|/K) rho(p, 0)^2,
/// rho(p, j) = |sum_n w_n w_{n + p step} exp(-2 pi i j n / N)| / sum_n w_n^2,
///
/// which covers both the overlap of segments (p != 0; at j = 0 the term of [`welch_dof`]) and
/// the leakage between neighbouring frequencies of a taper (p = 0). A sum of M adjacent Welch
/// ordinates then has dof = M nu / (1 + 2 sum_{j=1}^{M-1} (1 - j/M) r_j). Returned up to the
/// last j <= 256 with r_j > 1e-12 (empty for non-overlapping boxcar segments).
pub fn neighbour_correlation(w: &[f64], step: usize, k: usize) -> Vec<f64> {
    let n = w.len();
    let ss: f64 = w.iter().map(|v| v * v).sum();
    let jmax = MAX_NEIGHBOUR_LAG.min(n / 2);
    let mut planner = realfft::RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let (mut u, mut out) = (fft.make_input_vec(), fft.make_output_vec());
    let mut num = vec![0.0; jmax + 1];
    for p in 0..k.max(1) {
        let s = p * step;
        if s >= n {
            break;
        }
        // shifts +p and -p give the same |rho|; p = 0 counts once
        let weight = (1.0 - p as f64 / k.max(1) as f64) * if p == 0 { 1.0 } else { 2.0 };
        u.fill(0.0);
        for i in 0..n - s {
            u[i] = w[i] * w[i + s];
        }
        fft.process(&mut u, &mut out).expect("plan lengths");
        for (j, v) in num.iter_mut().enumerate() {
            *v += weight * out[j].norm_sqr() / (ss * ss);
        }
    }
    let mut r: Vec<f64> = num[1..].iter().map(|v| v / num[0]).collect();
    while r.last().is_some_and(|&v| v <= 1e-12) {
        r.pop();
    }
    r
}

impl FromStr for Window {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "boxcar" | "rect" | "rectangular" | "none" => Ok(Self::Boxcar),
            "hann" | "hanning" => Ok(Self::Hann),
            other => Err(format!("unknown window `{other}` (use hann or boxcar)")),
        }
    }
}

/// Equivalent chi-square degrees of freedom of a Welch average of `k` segments of `w.len()`
/// samples shifted by `step`, for an ordinate away from 0 and Nyquist, white-noise
/// approximation (Welch 1967; Percival & Walden 1993, Eq. 292b):
/// nu = 2 K / (1 + 2 sum_{j=1}^{K-1} (1 - j/K) rho(j step)^2), with the window overlap
/// correlation rho(s) = sum_n w_n w_{n+s} / sum_n w_n^2. Without overlap (or with the boxcar at
/// no overlap) nu = 2 K; Hann at 50 % overlap gives rho^2 = 1/36 and nu = 2K / (1 + (1 - 1/K)/18).
pub fn welch_dof(w: &[f64], step: usize, k: usize) -> f64 {
    let n = w.len();
    let ss: f64 = w.iter().map(|v| v * v).sum();
    let mut denom = 1.0;
    for j in 1..k {
        let s = j * step;
        if s >= n {
            break;
        }
        let rho: f64 = (0..n - s).map(|i| w[i] * w[i + s]).sum::<f64>() / ss;
        denom += 2.0 * (1.0 - j as f64 / k as f64) * rho * rho;
    }
    2.0 * k as f64 / denom
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hann_correlations_have_their_closed_forms() {
        let r = Window::Hann.ordinate_correlation(256);
        assert_eq!(r.len(), 2);
        assert!(
            (r[0] - 4.0 / 9.0).abs() < 1e-12 && (r[1] - 1.0 / 36.0).abs() < 1e-12,
            "{r:?}"
        );
        assert!(Window::Boxcar.ordinate_correlation(256).is_empty());
        let w = Window::Hann.coefficients(256);
        let k = 10.0;
        assert!((welch_dof(&w, 128, 10) - 2.0 * k / (1.0 + (1.0 - 1.0 / k) / 18.0)).abs() < 1e-9);
        assert_eq!(welch_dof(&Window::Boxcar.coefficients(256), 256, 10), 20.0);
        // j = 0 of the neighbour sum is the Welch overlap term: at 50 % Hann overlap the
        // denominator of welch_dof; non-overlapping boxcar ordinates are independent
        assert!(neighbour_correlation(&Window::Boxcar.coefficients(256), 256, 10).is_empty());
        assert!(!neighbour_correlation(&Window::Boxcar.coefficients(256), 192, 10).is_empty());
    }
}

//! Lag sums by FFT in blocks: the time-averaged MSD and the autocorrelation up to a maximum lag
//! L, in O(n log L) time and O(L) memory (plus the input), equal to their O(n^2) definitions.
//!
//! The series is cut into blocks of B samples; block b (start k0) is correlated with its
//! extension x[k0 .. k0 + B + L) by one zero-padded real FFT of size N >= B + L (no circular
//! wrap for lags <= L). Before the transforms each block and its extension are shifted by their
//! own mean: the squared increments do not change, and the terms that cancel in
//! sum (x_{k+m} - x_k)^2 = sum x_{k+m}^2 + sum x_k^2 - 2 sum x_k x_{k+m} stay of the size of the
//! local excursion of the walk, not of its distance from the origin. With L >= n - 1 there is
//! one block and one forward transform (|X|^2). Memory of a call: about 8 (N + 2 (N/2 + 1) +
//! B + L) bytes; for the full MSD of n samples N = 2^ceil(log2(2n - 1)), e.g. 6.4 GB at n = 10^8.

use num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Smallest FFT used for the blocks (a block of 2^15 samples or more keeps the per-block
/// overhead small).
const MIN_FFT: usize = 1 << 15;

/// Plans and buffers of the blocked correlator; allocates nothing per block.
struct BlockCorrelator {
    max_lag: usize,
    n_fft: usize,
    fwd: Arc<dyn RealToComplex<f64>>,
    inv: Arc<dyn ComplexToReal<f64>>,
    real: Vec<f64>,
    fa: Vec<Complex<f64>>,
    fb: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    prefix: Vec<f64>,
    shifted: Vec<f64>,
}

impl BlockCorrelator {
    /// For lags 0..=max_lag of a series of n samples (n only bounds the FFT size).
    fn new(max_lag: usize, n: usize) -> Self {
        let want = (4 * (max_lag + 1)).max(MIN_FFT).next_power_of_two();
        let n_fft = want
            .min((n + max_lag).max(2).next_power_of_two())
            .max((2 * max_lag + 1).next_power_of_two())
            .max(2);
        let mut planner = RealFftPlanner::<f64>::new();
        let fwd = planner.plan_fft_forward(n_fft);
        let inv = planner.plan_fft_inverse(n_fft);
        let scratch_len = fwd.get_scratch_len().max(inv.get_scratch_len());
        Self {
            max_lag,
            n_fft,
            real: fwd.make_input_vec(),
            fa: fwd.make_output_vec(),
            fb: Vec::new(),
            scratch: vec![Complex::default(); scratch_len],
            prefix: Vec::new(),
            shifted: Vec::new(),
            fwd,
            inv,
        }
    }

    /// New samples per block.
    fn block(&self) -> usize {
        self.n_fft - self.max_lag
    }

    /// r[m] = sum_{k < a_len, k + m < ext.len()} y_k y_{k+m} for m = 0 ..= max_lag, into
    /// `self.real[..=max_lag]`, where y = `self.shifted` (ext.len() <= a_len + max_lag).
    fn correlate(&mut self, a_len: usize) {
        let len = self.shifted.len();
        debug_assert!(len <= a_len + self.max_lag && a_len + self.max_lag <= self.n_fft);
        let load = |real: &mut [f64], y: &[f64]| {
            real[..y.len()].copy_from_slice(y);
            real[y.len()..].fill(0.0);
        };
        load(&mut self.real, &self.shifted[..a_len]);
        self.fwd
            .process_with_scratch(&mut self.real, &mut self.fa, &mut self.scratch)
            .expect("plan lengths");
        if a_len == len {
            for c in self.fa.iter_mut() {
                *c = Complex::new(c.norm_sqr(), 0.0);
            }
        } else {
            if self.fb.len() != self.fa.len() {
                self.fb = self.fwd.make_output_vec();
            }
            load(&mut self.real, &self.shifted);
            self.fwd
                .process_with_scratch(&mut self.real, &mut self.fb, &mut self.scratch)
                .expect("plan lengths");
            for (a, b) in self.fa.iter_mut().zip(&self.fb) {
                *a = a.conj() * b;
            }
        }
        let last = self.fa.len() - 1;
        self.fa[0].im = 0.0;
        self.fa[last].im = 0.0;
        self.inv
            .process_with_scratch(&mut self.fa, &mut self.real, &mut self.scratch)
            .expect("plan lengths");
        let scale = 1.0 / self.n_fft as f64;
        for v in self.real[..=self.max_lag].iter_mut() {
            *v *= scale;
        }
    }

    /// Add one block's contribution: lags m with k in [0, a_len), k + m < ext.len().
    /// MSD: sums[m] += sum (y_{k+m} - y_k)^2; otherwise sums[m] += sum x_k x_{k+m}.
    fn add_block(&mut self, ext: &[f64], a_len: usize, msd: bool, sums: &mut [f64]) {
        let len = ext.len();
        let shift = if msd {
            ext.iter().sum::<f64>() / len as f64
        } else {
            0.0
        };
        self.shifted.clear();
        self.shifted.extend(ext.iter().map(|v| v - shift));
        self.correlate(a_len);
        let top = self.max_lag.min(len - 1);
        if !msd {
            for (s, r) in sums[..=top].iter_mut().zip(&self.real) {
                *s += r;
            }
            return;
        }
        self.prefix.clear();
        self.prefix.push(0.0);
        let mut acc = 0.0;
        for y in &self.shifted {
            acc += y * y;
            self.prefix.push(acc);
        }
        let p = &self.prefix;
        for m in 0..=top {
            let kmax = a_len.min(len - m);
            sums[m] += p[kmax] + (p[kmax + m] - p[m]) - 2.0 * self.real[m];
        }
    }
}

/// Which lag sum a [`LagStream`] accumulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Msd,
    Autocorrelation,
}

/// Streaming lag sums: push a series in chunks; memory O(max_lag + block), independent of n.
pub struct LagStream {
    corr: BlockCorrelator,
    kind: Kind,
    buf: Vec<f64>,
    sums: Vec<f64>,
    n: usize,
}

impl LagStream {
    /// Time-averaged MSD up to `max_lag` samples; `n_hint` (the series length, when known)
    /// only keeps the FFT small for short series.
    pub fn msd(max_lag: usize, n_hint: usize) -> Self {
        Self::new(max_lag, n_hint, Kind::Msd)
    }

    /// Autocorrelation up to `max_lag` samples (see [`autocorrelation_fft`]).
    pub fn autocorrelation(max_lag: usize, n_hint: usize) -> Self {
        Self::new(max_lag, n_hint, Kind::Autocorrelation)
    }

    fn new(max_lag: usize, n_hint: usize, kind: Kind) -> Self {
        let corr = BlockCorrelator::new(max_lag, n_hint.max(max_lag + 1));
        Self {
            buf: Vec::with_capacity(corr.n_fft),
            sums: vec![0.0; max_lag + 1],
            corr,
            kind,
            n: 0,
        }
    }

    /// Append samples.
    pub fn push(&mut self, x: &[f64]) {
        self.n += x.len();
        let (b, l) = (self.corr.block(), self.corr.max_lag);
        let mut rest = x;
        while !rest.is_empty() {
            let take = (b + l - self.buf.len()).min(rest.len());
            self.buf.extend_from_slice(&rest[..take]);
            rest = &rest[take..];
            if self.buf.len() == b + l {
                self.corr
                    .add_block(&self.buf, b, self.kind == Kind::Msd, &mut self.sums);
                self.buf.drain(..b);
            }
        }
    }

    /// Finish: value at lags 0 ..= min(max_lag, n - 1), each sum divided by its n - m terms.
    pub fn finish(mut self) -> Vec<f64> {
        let b = self.corr.block();
        while !self.buf.is_empty() {
            let a_len = b.min(self.buf.len());
            self.corr
                .add_block(&self.buf, a_len, self.kind == Kind::Msd, &mut self.sums);
            self.buf.drain(..a_len);
        }
        let top = self.corr.max_lag.min(self.n.saturating_sub(1));
        if self.n == 0 {
            return vec![];
        }
        (0..=top)
            .map(|m| self.sums[m] / (self.n - m) as f64)
            .collect()
    }
}

/// Run the blocked lag sum over an in-memory series.
fn lag_sums(x: &[f64], max_lag: usize, kind: Kind) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return vec![];
    }
    let l = max_lag.min(n - 1);
    let mut corr = BlockCorrelator::new(l, n);
    let b = corr.block();
    let mut sums = vec![0.0; l + 1];
    let mut k0 = 0;
    while k0 < n {
        let ext = &x[k0..(k0 + b + l).min(n)];
        corr.add_block(ext, b.min(n - k0), kind == Kind::Msd, &mut sums);
        k0 += b;
    }
    sums.iter()
        .enumerate()
        .map(|(m, s)| s / (n - m) as f64)
        .collect()
}

/// Time-averaged mean squared displacement by FFT (see the module doc):
/// MSD(m) = (1 / (n - m)) sum_{k=0}^{n-1-m} (theta_{k+m} - theta_k)^2, m = 0 ..= min(max_lag, n-1)
/// (physics.md section 2, the paper's <Delta Theta^2>(t) at t = m dt). Same numbers as
/// [`msd_direct`] to rounding.
pub fn msd_fft(theta: &[f64], max_lag: usize) -> Vec<f64> {
    lag_sums(theta, max_lag, Kind::Msd)
}

/// The O(n max_lag) definition of the time-averaged MSD (reference for [`msd_fft`]).
pub fn msd_direct(theta: &[f64], max_lag: usize) -> Vec<f64> {
    let n = theta.len();
    (0..=max_lag.min(n.saturating_sub(1)))
        .take_while(|_| n > 0)
        .map(|m| {
            (0..n - m)
                .map(|k| (theta[k + m] - theta[k]).powi(2))
                .sum::<f64>()
                / (n - m) as f64
        })
        .collect()
}

/// Unbiased autocorrelation by FFT, C(m) = (1 / (n - m)) sum_{k=0}^{n-1-m} x_k x_{k+m},
/// m = 0 ..= min(max_lag, n - 1). Subtract the mean first for the autocovariance.
pub fn autocorrelation_fft(x: &[f64], max_lag: usize) -> Vec<f64> {
    lag_sums(x, max_lag, Kind::Autocorrelation)
}

/// The O(n max_lag) definition of [`autocorrelation_fft`].
pub fn autocorrelation_direct(x: &[f64], max_lag: usize) -> Vec<f64> {
    let n = x.len();
    (0..=max_lag.min(n.saturating_sub(1)))
        .take_while(|_| n > 0)
        .map(|m| (0..n - m).map(|k| x[k] * x[k + m]).sum::<f64>() / (n - m) as f64)
        .collect()
}

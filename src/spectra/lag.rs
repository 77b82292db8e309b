//! Lag sums by FFT in blocks: the time-averaged MSD and the autocorrelation up to a maximum lag
//! L, in O(n log L) time and O(L) memory (plus the input), equal to their O(n^2) definitions.
//!
//! The series is cut into blocks of B samples; block b (start k0) is correlated with its
//! extension x[k0 .. k0 + B + L) by one zero-padded real FFT of size N >= B + L (no circular
//! wrap for lags <= L). Before the transforms each block and its extension are detrended by
//! their own chord and mean, with the change of the increments added back exactly (see
//! `BlockCorrelator::add_block`), so the terms that cancel in
//! sum (x_{k+m} - x_k)^2 = sum x_{k+m}^2 + sum x_k^2 - 2 sum x_k x_{k+m} stay of the size of the
//! local diffusive excursion of the walk, not of its drift or distance from the origin. With L >= n - 1 there is
//! one block and one forward transform (|X|^2). Memory of a call, besides the input: about
//! 16 N + 24 (B + L) bytes (8 N more when there are several blocks); N ~ 4 L when L is given
//! (a few MB for L = 10^5), and for the full MSD of n samples N = 2^ceil(log2(2n - 1)):
//! 6.7 GB at n = 10^8 (N = 2^28). The streaming [`LagStream`] keeps one block in memory.

use num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Smallest FFT used for the blocks (blocks of ~2^14 samples keep the per-block overhead small
/// and the local excursion, hence the rounding error, small).
const MIN_FFT: usize = 1 << 14;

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
    prefix: Vec<(f64, f64)>,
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
    /// MSD: sums[m] += sum (x_{k+m} - x_k)^2; otherwise sums[m] += sum x_k x_{k+m}.
    ///
    /// For the MSD the block is first detrended, z_i = x_i - b i - c with b the slope of the
    /// chord through its end points and c the mean of the rest. Increments change by a known
    /// amount, z_{k+m} - z_k = x_{k+m} - x_k - b m, so
    /// sum (x_{k+m} - x_k)^2 = sum (z_{k+m} - z_k)^2 + 2 b m sum (z_{k+m} - z_k) + b^2 m^2 k_max,
    /// the last sums by prefix sums, exactly; the FFT then only sees the diffusive excursion
    /// of the block, not its drift, which keeps the cancellation error at ~ eps N.
    fn add_block(&mut self, ext: &[f64], a_len: usize, msd: bool, sums: &mut [f64]) {
        let len = ext.len();
        self.shifted.clear();
        let top = self.max_lag.min(len - 1);
        if !msd {
            self.shifted.extend_from_slice(ext);
            self.correlate(a_len);
            for (s, r) in sums[..=top].iter_mut().zip(&self.real) {
                *s += r;
            }
            return;
        }
        let b = if len > 1 {
            (ext[len - 1] - ext[0]) / (len - 1) as f64
        } else {
            0.0
        };
        self.shifted.extend(
            ext.iter()
                .enumerate()
                .map(|(i, v)| v - ext[0] - b * i as f64),
        );
        let c = self.shifted.iter().sum::<f64>() / len as f64;
        self.shifted.iter_mut().for_each(|v| *v -= c);
        self.correlate(a_len);
        // prefix sums of z^2 and z, interleaved
        self.prefix.clear();
        self.prefix.push((0.0, 0.0));
        let (mut s2, mut s1) = (0.0, 0.0);
        for z in &self.shifted {
            s2 += z * z;
            s1 += z;
            self.prefix.push((s2, s1));
        }
        let p = &self.prefix;
        for m in 1..=top {
            let kmax = a_len.min(len - m);
            let sq = p[kmax].0 + (p[kmax + m].0 - p[m].0) - 2.0 * self.real[m];
            let dsum = (p[kmax + m].1 - p[m].1) - p[kmax].1;
            let bm = b * m as f64;
            sums[m] += sq + 2.0 * bm * dsum + bm * bm * kmax as f64;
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

//! Lag sums by FFT in blocks: the time-averaged MSD and the autocorrelation up to a maximum lag
//! L, in O(n log L) time and O(L) memory (plus the input), equal to their O(n^2) definitions.
//!
//! The series is cut into blocks of B samples; block b (start k0) is correlated with its
//! extension x[k0 .. k0 + B + L) by one zero-padded real FFT of size N >= B + L (no circular
//! wrap for lags <= L). Before the transforms each block and its extension are detrended by
//! their own chord and mean, with the change of the increments added back exactly (see
//! `msd_from_correlation`), so the terms that cancel in
//! sum (x_{k+m} - x_k)^2 = sum x_{k+m}^2 + sum x_k^2 - 2 sum x_k x_{k+m} stay of the size of the
//! local diffusive excursion of the walk, not of its drift or distance from the origin. The
//! rounding error of a lag sum is then ~ eps sqrt(N) (excursion over N samples)^2 per term, so
//! the relative error at lag m scales as eps sqrt(N) E_N / MSD(m): largest at small lags of a
//! smooth Theta. For the MSD with L > 4096 the lags <= 1024 are therefore taken from a second
//! pass with small blocks (N = 2^14); e.g. Theta of an OU Omega with tau = 10 dt over 10^7
//! samples: ~1e-12 at lag 1 instead of ~1e-6 from one FFT of the whole series (which numpy's
//! usual FFT MSD also shows). With L >= n - 1 the main pass is one block: for n >= 2^15 (in
//! memory) the whole series goes through the cache-blocked four-step correlator of
//! `super::whole` (one array of M >= n complex numbers), below through one real FFT of the
//! smallest even 2^a 3^b 5^c >= 2n - 1 points.
//!
//! Memory of a call, besides the input: 16 N bytes (24 N when there are several blocks);
//! N ~ 4 L when L is given (a few MB for L = 10^5); for all lags of n >= 2^15 samples 16 M + 8 n
//! bytes (n <= M < 1.015 n: about 2.4 GB at n = 10^8), the output included. The streaming
//! [`LagStream`] adds its buffer of B + L samples (its one-block case stays on the real FFT).

use super::whole::WholeCorrelator;
use num_complex::Complex;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use std::sync::Arc;

/// Smallest FFT used for the blocks (blocks of ~2^14 samples keep the per-block overhead small
/// and the local excursion, hence the rounding error, small).
const MIN_FFT: usize = 1 << 14;

/// Smallest even number >= m of the form 2^a 3^b 5^c (a >= 1): sizes rustfft transforms fast.
fn smooth_even_size(m: usize) -> usize {
    let m = m.max(2);
    let mut best = m.next_power_of_two();
    let mut p5 = 1usize;
    while p5 < 2 * m {
        let mut p35 = p5;
        while p35 < 2 * m {
            let mut v = 2 * p35;
            while v < m {
                v *= 2;
            }
            best = best.min(v);
            p35 *= 3;
        }
        p5 *= 5;
    }
    best
}

/// The straight line removed from a block before its transforms: z_i = x_i - x0 - b i - c.
#[derive(Debug, Clone, Copy)]
struct Line {
    x0: f64,
    b: f64,
    c: f64,
}

impl Line {
    const ZERO: Line = Line {
        x0: 0.0,
        b: 0.0,
        c: 0.0,
    };

    /// Chord through the end points of `ext`, then its mean.
    fn chord(ext: &[f64]) -> Self {
        let len = ext.len();
        let x0 = ext[0];
        let b = if len > 1 {
            (ext[len - 1] - x0) / (len - 1) as f64
        } else {
            0.0
        };
        let l = Line { x0, b, c: 0.0 };
        let c = (0..len).map(|i| l.z(ext, i)).sum::<f64>() / len as f64;
        Line { c, ..l }
    }

    #[inline]
    fn z(&self, ext: &[f64], i: usize) -> f64 {
        self.z_of(i, ext[i])
    }

    /// z_i of the sample x_i = v.
    #[inline]
    fn z_of(&self, i: usize, v: f64) -> f64 {
        v - self.x0 - self.b * i as f64 - self.c
    }
}

/// Plans and buffers of the blocked correlator; allocates nothing per block. Buffers: one real
/// array of N and one (two for cross blocks) half spectrum of N/2 + 1 complex numbers.
struct BlockCorrelator {
    max_lag: usize,
    n_fft: usize,
    fwd: Arc<dyn RealToComplex<f64>>,
    /// Planned on the first block that is shorter than its extension.
    inv: Option<Arc<dyn ComplexToReal<f64>>>,
    real: Vec<f64>,
    fa: Vec<Complex<f64>>,
    fb: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    /// The correlation of the last block, lags 0 ..= max_lag.
    r: Vec<f64>,
}

impl BlockCorrelator {
    /// For lags 0..=max_lag of a series of n samples (n only bounds the FFT size).
    fn new(max_lag: usize, n: usize) -> Self {
        let want = (4 * max_lag).max(MIN_FFT).next_power_of_two();
        let mut n_fft = want.max((2 * max_lag + 1).next_power_of_two());
        if n_fft >= n + max_lag {
            // one block: the smallest even 5-smooth size holding the series and its lags
            // (up to ~40 % less work than the next power of two)
            n_fft = smooth_even_size(n + max_lag);
        }
        let fwd = RealFftPlanner::<f64>::new().plan_fft_forward(n_fft);
        Self {
            max_lag,
            n_fft,
            real: fwd.make_input_vec(),
            fa: fwd.make_output_vec(),
            fb: Vec::new(),
            scratch: fwd.make_scratch_vec(),
            r: vec![0.0; max_lag + 1],
            inv: None,
            fwd,
        }
    }

    /// New samples per block.
    fn block(&self) -> usize {
        self.n_fft - self.max_lag
    }

    /// r[m] = sum_{k < a_len, k + m < ext.len()} z_k z_{k+m} for m = 0 ..= max_lag, left in
    /// `self.r[m]`, where z = `line` removed from ext (ext.len() <= a_len + max_lag).
    /// When the block is its own extension the autocorrelation is |Z|^2 transformed back by a
    /// second forward transform (|Z|^2 is real and even), so no inverse plan is needed.
    fn correlate(&mut self, ext: &[f64], a_len: usize, line: &Line) {
        let (len, n) = (ext.len(), self.n_fft);
        debug_assert!(len <= a_len + self.max_lag && a_len + self.max_lag <= n);
        let load = |real: &mut [f64], upto: usize| {
            for (i, v) in real[..upto].iter_mut().enumerate() {
                *v = line.z(ext, i);
            }
            real[upto..].fill(0.0);
        };
        load(&mut self.real, a_len);
        self.fwd
            .process_with_scratch(&mut self.real, &mut self.fa, &mut self.scratch)
            .expect("plan lengths");
        let scale = 1.0 / n as f64;
        if a_len == len {
            let half = n / 2;
            for k in 0..=half {
                let p = self.fa[k].norm_sqr();
                self.real[k] = p;
                if k > 0 && k < half {
                    self.real[n - k] = p;
                }
            }
            self.fwd
                .process_with_scratch(&mut self.real, &mut self.fa, &mut self.scratch)
                .expect("plan lengths");
            for (r, c) in self.r.iter_mut().zip(&self.fa) {
                *r = c.re * scale;
            }
            return;
        }
        if self.fb.len() != self.fa.len() {
            self.fb = self.fwd.make_output_vec();
        }
        load(&mut self.real, len);
        self.fwd
            .process_with_scratch(&mut self.real, &mut self.fb, &mut self.scratch)
            .expect("plan lengths");
        for (a, b) in self.fa.iter_mut().zip(&self.fb) {
            *a = a.conj() * b;
        }
        let last = self.fa.len() - 1;
        self.fa[0].im = 0.0;
        self.fa[last].im = 0.0;
        let inv = self
            .inv
            .get_or_insert_with(|| RealFftPlanner::<f64>::new().plan_fft_inverse(n))
            .clone();
        if self.scratch.len() < inv.get_scratch_len() {
            self.scratch
                .resize(inv.get_scratch_len(), Complex::default());
        }
        inv.process_with_scratch(&mut self.fa, &mut self.real, &mut self.scratch)
            .expect("plan lengths");
        for (r, c) in self.r.iter_mut().zip(&self.real) {
            *r = c * scale;
        }
    }

    /// Add one block's contribution: lags m with k in [0, a_len), k + m < ext.len().
    /// MSD: sums[m] += sum (x_{k+m} - x_k)^2; otherwise sums[m] += sum x_k x_{k+m}.
    fn add_block(&mut self, ext: &[f64], a_len: usize, msd: bool, sums: &mut [f64]) {
        let top = self.max_lag.min(ext.len() - 1);
        let line = if msd { Line::chord(ext) } else { Line::ZERO };
        self.correlate(ext, a_len, &line);
        if msd {
            msd_from_correlation(ext, a_len, &line, &mut self.r[..=top]);
        }
        for (s, r) in sums[..=top].iter_mut().zip(&self.r) {
            *s += r;
        }
    }
}

/// Turn r[m] = sum_{k < k_max} z_k z_{k+m} of the detrended block into its MSD sum
/// sum_{k < k_max} (x_{k+m} - x_k)^2, in place (m < r.len() <= ext.len()).
///
/// The block is detrended as z_i = x_i - b i - c (`line`: b the slope of the chord through its
/// end points, c the mean of the rest). Increments change by a known amount,
/// z_{k+m} - z_k = x_{k+m} - x_k - b m, so
/// sum (x_{k+m} - x_k)^2 = sum (z_{k+m} - z_k)^2 + 2 b m sum (z_{k+m} - z_k) + b^2 m^2 k_max,
/// with sum (z_{k+m} - z_k)^2 = P(k_max) + P(k_max + m) - P(m) - 2 r(m) and
/// sum (z_{k+m} - z_k) = Z(k_max + m) - Z(m) - Z(k_max), P and Z the running sums of z^2 and z,
/// k_max = min(a_len, len - m). The FFT then only sees the diffusive excursion of the block,
/// not its drift, which keeps the cancellation error at ~ eps N.
fn msd_from_correlation(ext: &[f64], a_len: usize, line: &Line, r: &mut [f64]) {
    let len = ext.len();
    let z = |i: usize| line.z(ext, i);
    // totals P(a_len), Z(a_len), P(len), Z(len)
    let (mut pa, mut za) = (0.0, 0.0);
    for i in 0..a_len {
        let v = z(i);
        pa += v * v;
        za += v;
    }
    let (mut ptot, mut ztot) = (pa, za);
    for i in a_len..len {
        let v = z(i);
        ptot += v * v;
        ztot += v;
    }
    // running: P(m), Z(m) forward; P(a_len + m), Z(a_len + m) forward; suffix sums of the
    // last m samples (for P(len - m) = P(len) - suffix)
    let (mut pm, mut zm) = (0.0, 0.0);
    let (mut pam, mut zam) = (pa, za);
    let (mut ps, mut zs) = (0.0, 0.0);
    if let Some(r0) = r.first_mut() {
        *r0 = 0.0;
    }
    for (m, s) in r.iter_mut().enumerate().skip(1) {
        let v = z(m - 1);
        pm += v * v;
        zm += v;
        let v = z(len - m);
        ps += v * v;
        zs += v;
        let (pk, zk, pkm, zkm, kmax) = if m <= len - a_len {
            let v = z(a_len + m - 1);
            pam += v * v;
            zam += v;
            (pa, za, pam, zam, a_len)
        } else {
            (ptot - ps, ztot - zs, ptot, ztot, len - m)
        };
        let sq = pk + (pkm - pm) - 2.0 * *s;
        let dsum = (zkm - zm) - zk;
        let bm = line.b * m as f64;
        *s = sq + 2.0 * bm * dsum + bm * bm * kmax as f64;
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
    /// The fine level of the MSD (lags <= FINE_LAGS from small blocks).
    fine: Option<Box<LagStream>>,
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
        let fine = (kind == Kind::Msd && max_lag > 4 * FINE_LAGS)
            .then(|| Box::new(Self::new(FINE_LAGS, n_hint, kind)));
        Self {
            fine,
            buf: Vec::with_capacity(corr.n_fft),
            sums: vec![0.0; max_lag + 1],
            corr,
            kind,
            n: 0,
        }
    }

    /// Append samples.
    pub fn push(&mut self, x: &[f64]) {
        if let Some(f) = self.fine.as_mut() {
            f.push(x);
        }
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
        let mut out: Vec<f64> = (0..=top)
            .map(|m| self.sums[m] / (self.n - m) as f64)
            .collect();
        if let Some(f) = self.fine.take() {
            let fine = f.finish();
            out[..fine.len()].copy_from_slice(&fine);
        }
        out
    }
}

/// Largest lag of the fine level of the MSD.
const FINE_LAGS: usize = 1024;

/// Run the blocked lag sum over an in-memory series; for the MSD with max_lag > 4 FINE_LAGS the
/// lags <= FINE_LAGS come from a second, fine level of small blocks (see the module doc).
fn lag_sums(x: &[f64], max_lag: usize, kind: Kind) -> Vec<f64> {
    let mut out = lag_sums_level(x, max_lag, kind);
    if kind == Kind::Msd && out.len() > 4 * FINE_LAGS + 1 {
        let fine = lag_sums_level(x, FINE_LAGS, kind);
        out[..fine.len()].copy_from_slice(&fine);
    }
    out
}

/// One level of [`lag_sums`].
fn lag_sums_level(x: &[f64], max_lag: usize, kind: Kind) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return vec![];
    }
    let l = max_lag.min(n - 1);
    if l == n - 1 && n >= WHOLE_MIN {
        return whole_lag_sums(x, kind);
    }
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

/// Shortest series whose all-lags sums use the four-step [`WholeCorrelator`] (below, one
/// in-cache real FFT is as fast).
const WHOLE_MIN: usize = 1 << 15;

/// All lags of a whole in-memory series by the four-step correlator; the output buffer holds
/// the correlation, then the sums, then the averages (no other array of n values).
fn whole_lag_sums(x: &[f64], kind: Kind) -> Vec<f64> {
    let n = x.len();
    let line = match kind {
        Kind::Msd => Line::chord(x),
        Kind::Autocorrelation => Line::ZERO,
    };
    let mut out = vec![0.0; n];
    WholeCorrelator::new(n).correlate(x, |i, v| line.z_of(i, v), &mut out);
    if kind == Kind::Msd {
        msd_from_correlation(x, n, &line, &mut out);
    }
    for (m, v) in out.iter_mut().enumerate() {
        *v /= (n - m) as f64;
    }
    out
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

#[cfg(test)]
mod tests {
    use super::smooth_even_size;

    #[test]
    fn smooth_sizes() {
        assert_eq!(smooth_even_size(20_000_000), 20_000_000);
        assert_eq!(smooth_even_size(1001), 1024);
        assert_eq!(smooth_even_size(7), 8);
        assert_eq!(smooth_even_size(11), 12);
        assert_eq!(smooth_even_size(199_999_999), 200_000_000);
        for m in 2..2000 {
            let s = smooth_even_size(m);
            let mut r = s / 2;
            for p in [2, 3, 5] {
                while r.is_multiple_of(p) {
                    r /= p;
                }
            }
            assert!(s >= m && s.is_multiple_of(2) && r == 1, "{m} -> {s}");
        }
    }
}

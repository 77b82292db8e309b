//! Autocorrelation of a whole real series at all lags by one cache-blocked four-step (Bailey)
//! FFT: the O(n log n) core of the all-lags MSD and autocorrelation ([`super::msd_fft`] with
//! max_lag >= n - 1).
//!
//! r_m = sum_{k=0}^{n-1-m} z_k z_{k+m} (m = 0 .. n-1) is the inverse DFT of |Z_k|^2, Z the DFT of
//! z zero-padded to 2M >= 2n - 1 points (no circular wrap). The real sequence is packed into M
//! complex points u_j = z_{2j} + i z_{2j+1}, and M = N1 N2 is split as in the four-step
//! algorithm: with j = N2 j1 + j2 and k = k1 + N1 k2,
//!
//!   U_k = sum_{j2} e^{-2 pi i j2 k2 / N2} e^{-2 pi i j2 k1 / M} sum_{j1} u_j e^{-2 pi i j1 k1 / N1}.
//!
//! Three passes over one array of M complex numbers, each on pieces that fit in cache:
//! 1. columns: panels of a few columns j2 are copied out (rows j1 past the data are zeros and
//!    are not read), transformed over j1 (length N1), multiplied by e^{-2 pi i j2 k1 / M} and
//!    stored as rows k1;
//! 2. rows: row k1 is transformed over j2 (length N2) in place; its U_k pair with the U_{M-k}
//!    of row N1 - k1 (reversed), which gives the real spectrum Z_k = E_k + W^k O_k,
//!    Z_{M-k} = conj(E_k - W^k O_k) with E_k = (U_k + conj U_{M-k}) / 2,
//!    O_k = (U_k - conj U_{M-k}) / (2i), W = e^{-2 pi i / (2M)}; the powers P = |Z|^2 are packed
//!    back as U'_k = (P_k + P_{M-k}) / 2 + i conj(W^k) (P_k - P_{M-k}) / 2 (the half-length
//!    transform of the real, even sequence P) and both rows are transformed back in place;
//! 3. columns: the inverse of pass 1 (conjugate twiddles, inverse length-N1 transforms), and
//!    r_{2j} + i r_{2j+1} = u'_j / M is written out for the lags wanted.
//!
//! The spectrum is never put in natural order, so there are no transposes beyond the panel
//! copies, and one array of M complex numbers holds the packed input and the spectrum (a
//! whole-array real FFT holds a real and a complex array of the padded size and sweeps them
//! once per radix pass). Twiddles come from two tables of N1 and N2 exact roots (e^{-2 pi i p / M} = hi[p div N1] lo[p mod N1]), so the
//! rounding is that of an ordinary FFT. Memory: 16 M bytes (M >= n, a 5-smooth product
//! N1 N2) plus O(N1 + N2).

use num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

type C64 = Complex<f64>;

/// Columns per panel of passes 1 and 3 (16 complex numbers = 4 cache lines per row).
const PANEL: usize = 16;

/// Rows ahead that the column passes prefetch (each row of a panel is 4 cache lines on its
/// own page; perf shows the panel copies stalled on these loads).
const AHEAD: usize = 8;

/// Prefetch the `bytes` bytes from `p` into cache (a hint; no effect on results).
#[inline(always)]
fn prefetch<T>(p: *const T, bytes: usize) {
    #[cfg(target_arch = "x86_64")]
    for off in (0..bytes).step_by(64) {
        // SAFETY: prefetch never faults, whatever the address
        #[allow(unused_unsafe)]
        unsafe {
            std::arch::x86_64::_mm_prefetch(
                (p as *const i8).wrapping_add(off),
                std::arch::x86_64::_MM_HINT_T0,
            );
        }
    }
}

/// e^{-2 pi i p / n}.
fn root(p: usize, n: usize) -> C64 {
    // p < n: the angle is exact to rounding
    let (s, c) = (-2.0 * PI * (p as f64 / n as f64)).sin_cos();
    C64::new(c, s)
}

/// 5-smooth numbers (2^a 3^b 5^c) in [lo, hi], increasing.
fn smooth_in(lo: usize, hi: usize) -> Vec<usize> {
    let mut v = Vec::new();
    let mut p5 = 1usize;
    while p5 <= hi {
        let mut p35 = p5;
        while p35 <= hi {
            let mut p = p35;
            while p <= hi {
                if p >= lo {
                    v.push(p);
                }
                p *= 2;
            }
            p35 *= 3;
        }
        p5 *= 5;
    }
    v.sort_unstable();
    v
}

/// The split M = N1 N2 >= n with 5-smooth N1, N2 near sqrt(n): the smallest M, then the most
/// balanced.
fn split(n: usize) -> (usize, usize) {
    let n = n.max(4);
    let r = (n as f64).sqrt();
    let lo = ((r / 16.0) as usize).max(2);
    let hi = (r * 16.0) as usize + 2;
    let all = smooth_in(1, 2 * n);
    let mut best = (usize::MAX, 0.0, 0, 0);
    for &n1 in all.iter().filter(|&&v| v >= lo && v <= hi) {
        let need = n.div_ceil(n1);
        let Some(&n2) = all.iter().find(|&&v| v >= need) else {
            continue;
        };
        let (m, skew) = (n1 * n2, (n1 as f64 / n2 as f64).ln().abs());
        if m < best.0 || (m == best.0 && skew < best.1) {
            best = (m, skew, n1, n2);
        }
    }
    (best.2, best.3)
}

/// Plans, twiddle tables and buffers for the all-lags autocorrelation of series up to
/// `n1 * n2` samples.
pub(super) struct WholeCorrelator {
    n1: usize,
    n2: usize,
    f1: Arc<dyn Fft<f64>>,
    i1: Arc<dyn Fft<f64>>,
    f2: Arc<dyn Fft<f64>>,
    i2: Arc<dyn Fft<f64>>,
    /// e^{-2 pi i p / M} = hi_m[p / N1] lo_m[p % N1].
    lo_m: Vec<C64>,
    hi_m: Vec<C64>,
    /// W^k = e^{-2 pi i k / (2M)} = hi_w[k / N1] lo_w[k % N1].
    lo_w: Vec<C64>,
    hi_w: Vec<C64>,
    scratch: Vec<C64>,
    panel: Vec<C64>,
}

impl WholeCorrelator {
    /// For a series of n samples (all lags 0 .. n-1).
    pub(super) fn new(n: usize) -> Self {
        let (n1, n2) = split(n);
        Self::with_split(n1, n2)
    }

    fn with_split(n1: usize, n2: usize) -> Self {
        let mut planner = FftPlanner::<f64>::new();
        let (f1, i1) = (planner.plan_fft_forward(n1), planner.plan_fft_inverse(n1));
        let (f2, i2) = (planner.plan_fft_forward(n2), planner.plan_fft_inverse(n2));
        let m = n1 * n2;
        let scratch_len = [&f1, &i1, &f2, &i2]
            .iter()
            .map(|p| p.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        Self {
            lo_m: (0..n1).map(|p| root(p, m)).collect(),
            hi_m: (0..n2).map(|p| root(p * n1, m)).collect(),
            lo_w: (0..n1).map(|p| root(p, 2 * m)).collect(),
            hi_w: (0..n2).map(|p| root(p * n1, 2 * m)).collect(),
            scratch: vec![C64::default(); scratch_len],
            panel: vec![C64::default(); PANEL * n1],
            n1,
            n2,
            f1,
            i1,
            f2,
            i2,
        }
    }

    /// Largest series length this plan correlates without wrap.
    pub(super) fn capacity(&self) -> usize {
        self.n1 * self.n2
    }

    /// r[m] = sum_{k + m < len} z_k z_{k+m} for m < out.len() (out.len() <= len = x.len() <=
    /// capacity), z_i = z(i, x[i]) (e.g. x with a line removed), called once per sample.
    pub(super) fn correlate(&mut self, x: &[f64], z: impl Fn(usize, f64) -> f64, out: &mut [f64]) {
        let len = x.len();
        assert!(
            out.len() <= len && len <= self.capacity(),
            "correlator size"
        );
        let mut data = vec![C64::default(); self.capacity()];
        self.forward_columns(x, &z, &mut data);
        self.rows(&mut data);
        self.inverse_columns(&mut data, out);
    }

    /// Twiddle e^{-2 pi i j2 k1 / M} for k1 = 0 .. N1 of column j2: the running index
    /// p = j2 k1 mod M as (p / N1, p % N1), advanced by j2.
    fn column_twiddles(&self, j2: usize, col: &mut [C64], conj: bool) {
        let (sh, sl) = (j2 / self.n1, j2 % self.n1);
        let (mut ph, mut pl) = (0usize, 0usize);
        for v in col.iter_mut() {
            let w = self.hi_m[ph] * self.lo_m[pl];
            *v *= if conj { w.conj() } else { w };
            pl += sl;
            ph += sh;
            if pl >= self.n1 {
                pl -= self.n1;
                ph += 1;
            }
            if ph >= self.n2 {
                ph -= self.n2;
            }
        }
    }

    /// Pass 1: u = packed z, column transforms over j1, twiddles; data[k1 N2 + j2].
    fn forward_columns(&mut self, x: &[f64], z: &impl Fn(usize, f64) -> f64, data: &mut [C64]) {
        let len = x.len();
        let (n1, n2) = (self.n1, self.n2);
        let nz = len.div_ceil(2);
        let pair = |j: usize| {
            if 2 * j + 1 < len {
                C64::new(z(2 * j, x[2 * j]), z(2 * j + 1, x[2 * j + 1]))
            } else if 2 * j < len {
                C64::new(z(2 * j, x[2 * j]), 0.0)
            } else {
                C64::default()
            }
        };
        let mut panel = std::mem::take(&mut self.panel);
        for c0 in (0..n2).step_by(PANEL) {
            let w = PANEL.min(n2 - c0);
            let buf = &mut panel[..w * n1];
            for j1 in 0..n1 {
                let j = j1 * n2 + c0;
                if j + AHEAD * n2 < nz {
                    prefetch(x[2 * (j + AHEAD * n2)..].as_ptr(), 16 * w);
                }
                if j >= nz {
                    for c in 0..w {
                        buf[c * n1 + j1] = C64::default();
                    }
                } else {
                    for c in 0..w {
                        buf[c * n1 + j1] = pair(j + c);
                    }
                }
            }
            self.f1.process_with_scratch(buf, &mut self.scratch);
            for (c, col) in buf.chunks_exact_mut(n1).enumerate() {
                self.column_twiddles(c0 + c, col, false);
            }
            for k1 in 0..n1 {
                if k1 + AHEAD < n1 {
                    prefetch(data[(k1 + AHEAD) * n2 + c0..].as_ptr(), 16 * w);
                }
                let row = &mut data[k1 * n2 + c0..k1 * n2 + c0 + w];
                for (c, v) in row.iter_mut().enumerate() {
                    *v = buf[c * n1 + k1];
                }
            }
        }
        self.panel = panel;
    }

    /// Pass 2: row transforms, power spectrum of the real sequence, back transforms.
    fn rows(&mut self, data: &mut [C64]) {
        let (n1, n2) = (self.n1, self.n2);
        for a in 0..=n1 / 2 {
            let b = (n1 - a) % n1;
            let lo_w = self.lo_w[a];
            let hi_w = &self.hi_w;
            if a == b {
                // the row pairs with itself: k2 <-> (N2 - k2) mod N2 (a = 0), N2 - 1 - k2 (2a = N1)
                let row = &mut data[a * n2..(a + 1) * n2];
                self.f2.process_with_scratch(row, &mut self.scratch);
                for k2 in 0..=n2 / 2 {
                    let p = if a == 0 { (n2 - k2) % n2 } else { n2 - 1 - k2 };
                    if p < k2 {
                        break;
                    }
                    let (u, v) = power_pair(row[k2], row[p], hi_w[k2] * lo_w);
                    row[k2] = u;
                    row[p] = v;
                }
                self.i2.process_with_scratch(row, &mut self.scratch);
            } else {
                let (head, tail) = data.split_at_mut(b * n2);
                let ra = &mut head[a * n2..(a + 1) * n2];
                let rb = &mut tail[..n2];
                self.f2.process_with_scratch(ra, &mut self.scratch);
                self.f2.process_with_scratch(rb, &mut self.scratch);
                for (k2, (x, y)) in ra.iter_mut().zip(rb.iter_mut().rev()).enumerate() {
                    let (u, v) = power_pair(*x, *y, hi_w[k2] * lo_w);
                    *x = u;
                    *y = v;
                }
                self.i2.process_with_scratch(ra, &mut self.scratch);
                self.i2.process_with_scratch(rb, &mut self.scratch);
            }
        }
    }

    /// Pass 3: conjugate twiddles, inverse column transforms; out[2j], out[2j+1] = u'_j / M.
    fn inverse_columns(&mut self, data: &mut [C64], out: &mut [f64]) {
        let (n1, n2) = (self.n1, self.n2);
        let scale = 1.0 / (n1 * n2) as f64;
        let rows_out = out.len().div_ceil(2).div_ceil(n2);
        let mut panel = std::mem::take(&mut self.panel);
        for c0 in (0..n2).step_by(PANEL) {
            let w = PANEL.min(n2 - c0);
            let buf = &mut panel[..w * n1];
            for k1 in 0..n1 {
                if k1 + AHEAD < n1 {
                    prefetch(data[(k1 + AHEAD) * n2 + c0..].as_ptr(), 16 * w);
                }
                let row = &data[k1 * n2 + c0..k1 * n2 + c0 + w];
                for (c, v) in row.iter().enumerate() {
                    buf[c * n1 + k1] = *v;
                }
            }
            for (c, col) in buf.chunks_exact_mut(n1).enumerate() {
                self.column_twiddles(c0 + c, col, true);
            }
            self.i1.process_with_scratch(buf, &mut self.scratch);
            for j1 in 0..rows_out {
                let ahead = 2 * ((j1 + AHEAD) * n2 + c0);
                if ahead < out.len() {
                    prefetch(out[ahead..].as_ptr(), 16 * w);
                }
                for c in 0..w {
                    let v = buf[c * n1 + j1] * scale;
                    let i = 2 * (j1 * n2 + c0 + c);
                    if i + 1 < out.len() {
                        out[i] = v.re;
                        out[i + 1] = v.im;
                    } else if i < out.len() {
                        out[i] = v.re;
                    }
                }
            }
        }
        self.panel = panel;
    }
}

/// From the packed spectrum pair (U_k, U_{M-k}) and W^k, the packed transform of the power
/// spectrum pair: (U'_k, U'_{M-k}) (module doc, pass 2). For a self-paired k (U_k = U_{M-k},
/// k = 0 or 2k = M) both results are equal.
#[inline]
fn power_pair(uk: C64, up: C64, wk: C64) -> (C64, C64) {
    let e = (uk + up.conj()) * 0.5;
    let d = uk - up.conj();
    // O = d / (2i) = (d.im, -d.re) / 2
    let o = C64::new(0.5 * d.im, -0.5 * d.re);
    let wo = wk * o;
    let (pk, pp) = ((e + wo).norm_sqr(), (e - wo).norm_sqr());
    let (s, h) = (0.5 * (pk + pp), 0.5 * (pk - pp));
    // i h conj(W^k) and i h W^k
    let ic = C64::new(h * wk.im, h * wk.re);
    let iw = C64::new(-h * wk.im, h * wk.re);
    (C64::new(s + ic.re, ic.im), C64::new(s + iw.re, iw.im))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn direct(x: &[f64], top: usize) -> Vec<f64> {
        (0..top)
            .map(|m| (0..x.len() - m).map(|k| x[k] * x[k + m]).sum())
            .collect()
    }

    #[test]
    fn four_step_equals_the_direct_sum() {
        // odd and even N1, N2 (self-paired rows 0 and N1/2), lengths filling the plan or not
        for (n1, n2, len) in [
            (4usize, 6usize, 24usize),
            (5, 6, 23),
            (6, 5, 30),
            (3, 9, 14),
            (8, 8, 40),
            (2, 3, 5),
            (1, 8, 7),
            (12, 10, 101),
        ] {
            let x: Vec<f64> = (0..len)
                .map(|i| ((i * 7919 + 13) % 101) as f64 / 50.0 - 1.0)
                .collect();
            let mut c = WholeCorrelator::with_split(n1, n2);
            for top in [len, len / 2, 1] {
                let mut out = vec![f64::NAN; top];
                c.correlate(&x, |_, v| v, &mut out);
                let d = direct(&x, top);
                let scale = d[0];
                for (m, (a, b)) in out.iter().zip(&d).enumerate() {
                    assert!(
                        (a - b).abs() < 1e-13 * scale,
                        "{n1}x{n2}, len {len}, lag {m}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn splits_are_smooth_and_hold_the_series() {
        for n in [4usize, 17, 1000, 65_537, 10_000_000, 100_000_000] {
            let (n1, n2) = split(n);
            assert!(
                n1 * n2 >= n && n1 * n2 <= n + n / 50 + 8,
                "{n}: {n1} x {n2}"
            );
            for v in [n1, n2] {
                assert_eq!(smooth_in(v, v), vec![v]);
            }
        }
    }
}

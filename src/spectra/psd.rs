//! Periodogram and Welch estimates in the paper's convention (its Eq. 3 and 8b, physics.md
//! section 2): for a segment x_0 .. x_{N-1} at step dt, tapered by w_n,
//!
//! S(f_k) = dt |sum_n w_n x_n exp(-2 pi i k n / N)|^2 / (2 pi sum_n w_n^2),  f_k = k / (N dt),
//!
//! which for the boxcar is |dt sum_n x_n exp(-2 pi i f n dt)|^2 / (2 pi T) with T = N dt. The
//! taper normalisation sum w^2 keeps the white-noise level. Relation to a one-sided density
//! P(f) (`scipy.signal.welch`/`periodogram`, `scaling="density"`): S = P / (4 pi) for
//! 0 < f < f_Nyquist, and S = P / (2 pi) at f = 0 and at f_Nyquist (scipy does not double those).
//! Welch averages this over segments shifted by N - noverlap samples (an incomplete last segment
//! is dropped, as scipy does).

use super::window::{neighbour_correlation, welch_dof, Window};
use super::Spectrum;
use num_complex::Complex;
use realfft::{RealFftPlanner, RealToComplex};
use std::f64::consts::TAU;
use std::sync::Arc;

/// What is removed from each segment before tapering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Detrend {
    /// Nothing.
    None,
    /// The segment mean (scipy's `detrend="constant"`).
    #[default]
    Mean,
}

impl Detrend {
    pub fn name(self) -> &'static str {
        match self {
            Self::None => "none",
            Self::Mean => "mean",
        }
    }
}

impl std::str::FromStr for Detrend {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "none" | "false" => Ok(Self::None),
            "mean" | "constant" => Ok(Self::Mean),
            other => Err(format!("unknown detrend `{other}` (use mean or none)")),
        }
    }
}

/// Options of a single periodogram of the whole series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PeriodogramOpts {
    /// Taper (default Hann; use Boxcar for the raw periodogram).
    pub window: Window,
    pub detrend: Detrend,
}

impl PeriodogramOpts {
    /// The raw periodogram: boxcar window, mean removed.
    pub fn raw() -> Self {
        Self {
            window: Window::Boxcar,
            detrend: Detrend::Mean,
        }
    }
}

/// Options of a Welch estimate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WelchOpts {
    /// Segment length [samples].
    pub nperseg: usize,
    /// Samples shared by consecutive segments (0 <= noverlap < nperseg).
    pub noverlap: usize,
    pub window: Window,
    pub detrend: Detrend,
}

impl WelchOpts {
    /// Hann window, 50 % overlap, mean removed per segment (scipy's defaults).
    pub fn new(nperseg: usize) -> Self {
        Self {
            nperseg,
            noverlap: nperseg / 2,
            window: Window::Hann,
            detrend: Detrend::Mean,
        }
    }

    /// Check the options against a series of `n` samples; the message says what to change.
    pub fn validate(&self, n: usize) -> Result<(), String> {
        if self.nperseg < 2 {
            return Err(format!("nperseg = {} must be at least 2", self.nperseg));
        }
        if self.noverlap >= self.nperseg {
            return Err(format!(
                "overlap = {} must be smaller than nperseg = {}",
                self.noverlap, self.nperseg
            ));
        }
        if n < self.nperseg {
            return Err(format!(
                "the series has {n} samples, fewer than nperseg = {}",
                self.nperseg
            ));
        }
        Ok(())
    }

    /// Shift between segment starts [samples].
    pub fn step(&self) -> usize {
        self.nperseg - self.noverlap
    }

    /// Effective squared correlation of Welch ordinates j = 1, 2, ... apart for `k` segments
    /// ([`neighbour_correlation`]), the input [`super::log_bin_correlated`] needs.
    pub fn ordinate_correlation(&self, k: usize) -> Vec<f64> {
        neighbour_correlation(&self.window.coefficients(self.nperseg), self.step(), k)
    }

    /// Number of complete segments in `n` samples.
    pub fn segments(&self, n: usize) -> usize {
        if n < self.nperseg {
            0
        } else {
            (n - self.nperseg) / self.step() + 1
        }
    }
}

/// The per-segment machinery: a real FFT plan, the taper and the running sum of |X_k|^2.
/// Allocates nothing per segment.
pub struct SegmentAverager {
    opts: WelchOpts,
    dt: f64,
    window: Vec<f64>,
    window_ss: f64,
    fft: Arc<dyn RealToComplex<f64>>,
    input: Vec<f64>,
    output: Vec<Complex<f64>>,
    scratch: Vec<Complex<f64>>,
    acc: Vec<f64>,
    segments: usize,
}

impl SegmentAverager {
    /// Panics when `opts.nperseg < 2`, `opts.noverlap >= opts.nperseg` or `dt` is not positive
    /// (check user input with [`WelchOpts::validate`] first).
    pub fn new(dt: f64, opts: WelchOpts) -> Self {
        assert!(
            opts.nperseg >= 2 && opts.noverlap < opts.nperseg,
            "invalid Welch options {opts:?}"
        );
        assert!(
            dt > 0.0 && dt.is_finite(),
            "dt = {dt} is not a positive step"
        );
        let fft = RealFftPlanner::<f64>::new().plan_fft_forward(opts.nperseg);
        let window = opts.window.coefficients(opts.nperseg);
        let window_ss = window.iter().map(|w| w * w).sum();
        Self {
            dt,
            window,
            window_ss,
            input: fft.make_input_vec(),
            output: fft.make_output_vec(),
            scratch: fft.make_scratch_vec(),
            acc: vec![0.0; opts.nperseg / 2 + 1],
            fft,
            segments: 0,
            opts,
        }
    }

    /// Add the periodogram of one segment of exactly `nperseg` samples.
    pub fn add(&mut self, seg: &[f64]) {
        debug_assert_eq!(seg.len(), self.opts.nperseg);
        let mean = match self.opts.detrend {
            Detrend::Mean => seg.iter().sum::<f64>() / seg.len() as f64,
            Detrend::None => 0.0,
        };
        for ((d, &x), &w) in self.input.iter_mut().zip(seg).zip(&self.window) {
            *d = (x - mean) * w;
        }
        self.fft
            .process_with_scratch(&mut self.input, &mut self.output, &mut self.scratch)
            .expect("buffer lengths come from the plan");
        for (a, c) in self.acc.iter_mut().zip(&self.output) {
            *a += c.norm_sqr();
        }
        self.segments += 1;
    }

    /// Segments added so far.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// The average in the paper's convention, with the degrees of freedom of each ordinate:
    /// [`welch_dof`] for 0 < f < f_Nyquist, half of it at f = 0 and at f_Nyquist (a real
    /// ordinate). Empty when no segment was added.
    pub fn spectrum(&self) -> Spectrum {
        let k = self.segments;
        if k == 0 {
            return Spectrum {
                f: vec![],
                s: vec![],
                dof: vec![],
            };
        }
        let n = self.opts.nperseg;
        let norm = self.dt / (TAU * self.window_ss * k as f64);
        let nu = welch_dof(&self.window, self.opts.step(), k);
        let m = self.acc.len();
        let f = (0..m).map(|i| i as f64 / (n as f64 * self.dt)).collect();
        let s = self.acc.iter().map(|a| a * norm).collect();
        let dof = (0..m)
            .map(|i| {
                if i == 0 || (n.is_multiple_of(2) && i == m - 1) {
                    nu / 2.0
                } else {
                    nu
                }
            })
            .collect();
        Spectrum { f, s, dof }
    }
}

/// Streaming Welch estimate: feed the series in chunks of any size with [`WelchStream::push`];
/// memory is O(nperseg + chunk). Gives the same numbers as [`welch`] on the whole series.
pub struct WelchStream {
    avg: SegmentAverager,
    buf: Vec<f64>,
}

impl WelchStream {
    /// Panics on invalid options, as [`SegmentAverager::new`].
    pub fn new(dt: f64, opts: WelchOpts) -> Self {
        Self {
            buf: Vec::with_capacity(2 * opts.nperseg),
            avg: SegmentAverager::new(dt, opts),
        }
    }

    /// Append samples; every segment completed by them is transformed at once.
    pub fn push(&mut self, x: &[f64]) {
        self.buf.extend_from_slice(x);
        let (n, step) = (self.avg.opts.nperseg, self.avg.opts.step());
        let mut start = 0;
        while start + n <= self.buf.len() {
            self.avg.add(&self.buf[start..start + n]);
            start += step;
        }
        self.buf.drain(..start.min(self.buf.len()));
    }

    /// Segments averaged so far.
    pub fn segments(&self) -> usize {
        self.avg.segments()
    }

    /// The estimate from the samples pushed so far.
    pub fn spectrum(&self) -> Spectrum {
        self.avg.spectrum()
    }
}

/// Welch estimate of an in-memory series (see the module doc for the convention). When the
/// series is shorter than `nperseg` one segment of the whole series is used (as scipy does).
/// Panics on invalid options or dt (see [`WelchOpts::validate`]).
pub fn welch(x: &[f64], dt: f64, opts: &WelchOpts) -> Spectrum {
    let mut o = *opts;
    if x.len() < o.nperseg {
        o.nperseg = x.len();
        o.noverlap = o.noverlap.min(o.nperseg.saturating_sub(1));
    }
    let mut avg = SegmentAverager::new(dt, o);
    for k in 0..o.segments(x.len()) {
        let start = k * o.step();
        avg.add(&x[start..start + o.nperseg]);
    }
    avg.spectrum()
}

/// Periodogram of the whole series, S(f_k) = dt |sum_n w_n x_n e^{-2 pi i k n / N}|^2 /
/// (2 pi sum w_n^2), k = 0 .. N/2; 2 degrees of freedom per ordinate (1 at 0 and Nyquist).
/// Panics when the series has fewer than 2 samples or dt is not positive.
pub fn periodogram(x: &[f64], dt: f64, opts: &PeriodogramOpts) -> Spectrum {
    welch(
        x,
        dt,
        &WelchOpts {
            nperseg: x.len(),
            noverlap: 0,
            window: opts.window,
            detrend: opts.detrend,
        },
    )
}

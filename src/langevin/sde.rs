//! The general linear SDE `dX = -A X dt + B dW`: stability, Lyapunov covariance, spectral
//! matrix (paper Eq. A2), autocovariance, MSD, discrete propagator and the sampled spectrum.

use super::{LangevinError, Result, SpectrumEvaluator};
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;

/// A stationary linear SDE `dX = -A X dt + B dW` with `dW` independent unit Wiener increments.
/// Construction checks that every eigenvalue of `A` has a positive real part.
#[derive(Debug, Clone)]
pub struct LinearSde {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    bbt: DMatrix<f64>,
    sigma: DMatrix<f64>,
}

fn fmt_eigs(e: &[Complex64]) -> String {
    let v: Vec<String> = e
        .iter()
        .map(|z| format!("{:.4e}{:+.4e}i", z.re, z.im))
        .collect();
    format!("[{}]", v.join(", "))
}

impl LinearSde {
    /// Build from the drift matrix `A` (n x n) and the noise matrix `B` (n x m).
    /// Errors: shapes, non-finite entries, or an eigenvalue of `A` with real part <= 0.
    pub fn new(a: DMatrix<f64>, b: DMatrix<f64>) -> Result<Self> {
        let n = a.nrows();
        if n == 0 || a.ncols() != n {
            return Err(LangevinError::Shape(format!(
                "A must be square and non-empty, got {}x{}",
                n,
                a.ncols()
            )));
        }
        if b.nrows() != n {
            return Err(LangevinError::Shape(format!(
                "B must have {n} rows (as A), got {}",
                b.nrows()
            )));
        }
        if a.iter().chain(b.iter()).any(|v| !v.is_finite()) {
            return Err(LangevinError::Shape("A or B has a non-finite entry".into()));
        }
        let eig: Vec<Complex64> = a.complex_eigenvalues().iter().copied().collect();
        if eig.iter().any(|z| z.re.is_nan() || z.re <= 0.0) {
            return Err(LangevinError::Unstable {
                eigenvalues: fmt_eigs(&eig),
            });
        }
        let bbt = &b * b.transpose();
        let sigma = lyapunov(&a, &bbt)?;
        Ok(Self { a, b, bbt, sigma })
    }

    /// Number of variables.
    pub fn dim(&self) -> usize {
        self.a.nrows()
    }

    /// Drift matrix `A`.
    pub fn drift(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// Noise matrix `B`.
    pub fn noise(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// `B B^T`.
    pub fn diffusion(&self) -> &DMatrix<f64> {
        &self.bbt
    }

    /// Eigenvalues of `A` (the relaxation rates, 1/s).
    pub fn eigenvalues(&self) -> Vec<Complex64> {
        self.a.complex_eigenvalues().iter().copied().collect()
    }

    /// Stationary covariance `Sigma`, solution of `A Sigma + Sigma A^T = B B^T`.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.sigma
    }

    /// Spectral matrix `S(f) = (1/2 pi) (A + i w)^-1 B B^T (A^T - i w)^-1`, `w = 2 pi f`
    /// (paper Eq. A2).
    pub fn spectral_matrix(&self, f: f64) -> DMatrix<Complex64> {
        let n = self.dim();
        let w = 2.0 * PI * f;
        let m = self.a.map(|v| Complex64::new(v, 0.0))
            + DMatrix::from_diagonal_element(n, n, Complex64::new(0.0, w));
        let minv = m
            .try_inverse()
            .expect("A + i w I is invertible for a stable A");
        let bbt = self.bbt.map(|v| Complex64::new(v, 0.0));
        (&minv * bbt * minv.adjoint()) / Complex64::new(2.0 * PI, 0.0)
    }

    /// Spectrum of the observable `c^T X`: `c^T S(f) c`.
    pub fn spectrum(&self, c: &[f64], f: f64) -> f64 {
        quad_form(&self.spectral_matrix(f), c)
    }

    /// Propagator `Phi = exp(-A dt)`.
    pub fn propagator(&self, dt: f64) -> DMatrix<f64> {
        self.propagator_minus_identity(dt) + DMatrix::identity(self.dim(), self.dim())
    }

    /// `Phi - I = exp(-A dt) - I`, accurate for modes with `dt << 1/|lambda|` (where `Phi` itself
    /// would lose the small difference from 1).
    pub fn propagator_minus_identity(&self, dt: f64) -> DMatrix<f64> {
        integrated_propagators(&self.a, dt).0
    }

    /// Autocovariance `C(t) = <X(t) X(0)^T> = exp(-A t) Sigma` for `t >= 0`
    /// (`C(-t) = C(t)^T`).
    pub fn autocovariance(&self, t: f64) -> DMatrix<f64> {
        if t >= 0.0 {
            self.propagator(t) * &self.sigma
        } else {
            self.autocovariance(-t).transpose()
        }
    }

    /// MSD of the time integral of `c^T X`:
    /// `2 c^T [ t A^-1 - A^-2 (I - exp(-A t)) ] Sigma c = 2 c^T F(t) Sigma c` with
    /// `F(t) = integral_0^t (t - s) e^{-A s} ds`. `F` is evaluated without cancellation at any
    /// `t`: Taylor series at `t_0 = t / 2^k` (`|A t_0| <= 1/8`), then `k` doublings
    /// `F(2t) = F(t) (I + E(t)) ... ` (see [`integrated_propagators`]).
    pub fn msd(&self, c: &[f64], t: f64) -> f64 {
        let t = t.abs();
        if t == 0.0 {
            return 0.0;
        }
        let (_, _, f) = integrated_propagators(&self.a, t);
        2.0 * quad_form_real(&(f * &self.sigma), c)
    }

    /// Spectral matrix of the process sampled at step `dt` (aliasing included):
    /// `S_d(f) = (dt/2 pi) [ P + P^H - Sigma ]`, `P = (I - Phi e^{-i w dt})^-1 Sigma`.
    /// It is what the periodogram of data at step `dt` estimates, and is periodic in `f`
    /// with period `1/dt`.
    pub fn sampled_spectral_matrix(&self, dt: f64, f: f64) -> DMatrix<Complex64> {
        let n = self.dim();
        let phi = self.propagator(dt);
        let z = Complex64::from_polar(1.0, -2.0 * PI * f * dt);
        let m = DMatrix::<Complex64>::identity(n, n) - phi.map(|v| Complex64::new(v, 0.0)) * z;
        let sig = self.sigma.map(|v| Complex64::new(v, 0.0));
        let p = m
            .try_inverse()
            .expect("I - Phi z is invertible for a stable A")
            * &sig;
        (&p + p.adjoint() - sig) * Complex64::new(dt / (2.0 * PI), 0.0)
    }

    /// `c^T S_d(f) c` for the process sampled at step `dt`.
    pub fn sampled_spectrum(&self, c: &[f64], dt: f64, f: f64) -> f64 {
        quad_form(&self.sampled_spectral_matrix(dt, f), c)
    }

    /// A fast evaluator of the spectrum of `c^T X` at many frequencies, continuous
    /// (`sampling = None`) or of the process sampled at step `dt` (`Some(dt)`).
    pub fn evaluator(&self, c: &[f64], sampling: Option<f64>) -> SpectrumEvaluator {
        SpectrumEvaluator::new(self, c, sampling, None)
    }

    /// The expected periodogram of `c^T X` over a record of `n` samples at step `dt`, tapered
    /// by `window` (boxcar or Hann; the leakage of the finite record included; formulas in
    /// [`SpectrumEvaluator`]'s module doc), exact at the Fourier frequencies `k / (n dt)`,
    /// `k >= 1`, of the mean-removed series.
    pub fn expected_periodogram(
        &self,
        c: &[f64],
        dt: f64,
        n: usize,
        window: crate::spectra::Window,
    ) -> SpectrumEvaluator {
        SpectrumEvaluator::new(self, c, Some(dt), Some((n, window)))
    }
}

fn quad_form(m: &DMatrix<Complex64>, c: &[f64]) -> f64 {
    let mut s = Complex64::new(0.0, 0.0);
    for i in 0..c.len() {
        for j in 0..c.len() {
            s += m[(i, j)] * c[i] * c[j];
        }
    }
    s.re
}

fn quad_form_real(m: &DMatrix<f64>, c: &[f64]) -> f64 {
    let mut s = 0.0;
    for i in 0..c.len() {
        for j in 0..c.len() {
            s += m[(i, j)] * c[i] * c[j];
        }
    }
    s
}

/// `D(t) = e^{-A t} - I`, `G(t) = integral_0^t e^{-A s} ds`, `F(t) = integral_0^t (t - s) e^{-A s} ds`,
/// by Taylor series at `t_0 = t / 2^k` with `|A t_0|_1 <= 1/8` and `k` doublings (exact
/// identities) carried on `D = E - I` so that slow modes keep full relative accuracy:
/// `D(2t) = 2D + D^2`, `G(2t) = 2G + D G`, `F(2t) = 2F + t G + D F`.
pub fn integrated_propagators(
    a: &DMatrix<f64>,
    t: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let norm = (0..n)
        .map(|j| (0..n).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
        * t;
    let k = if norm > 0.125 {
        (norm / 0.125).log2().ceil() as i32
    } else {
        0
    };
    let mut t0 = t / 2f64.powi(k);
    let m = a * (-t0);
    // D = sum_{j>=1} M^j / j!, G = t0 sum M^j / (j+1)!, F = t0^2 sum M^j / (j+2)!
    let id = DMatrix::<f64>::identity(n, n);
    let (mut d, mut g, mut f) = (DMatrix::<f64>::zeros(n, n), id.clone(), id.clone() * 0.5);
    let mut pw = id.clone();
    let mut fact = 1.0f64;
    for j in 1..20 {
        pw = &pw * &m;
        fact *= j as f64;
        d += &pw / fact;
        g += &pw / (fact * (j as f64 + 1.0));
        f += &pw / (fact * (j as f64 + 1.0) * (j as f64 + 2.0));
    }
    g *= t0;
    f *= t0 * t0;
    for _ in 0..k {
        let f2 = &f * 2.0 + &g * t0 + &d * &f;
        let g2 = &g * 2.0 + &d * &g;
        d = &d * 2.0 + &d * &d;
        f = f2;
        g = g2;
        t0 *= 2.0;
    }
    (d, g, f)
}

/// Solve `A X + X A^T = Q` by vectorisation, `(I (x) A + A (x) I) vec X = vec Q`, with a
/// fully pivoted LU and two steps of iterative refinement; the result is symmetrised.
/// Cost O(n^6): meant for the few-variable models here.
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let nn = n * n;
    let mut k = DMatrix::<f64>::zeros(nn, nn);
    for j in 0..n {
        for i in 0..n {
            let r = i + n * j;
            for l in 0..n {
                // (I (x) A): delta_jl A_ik ; (A (x) I): A_jl delta_ik
                k[(r, l * n + i)] += a[(j, l)];
                k[(r, j * n + l)] += a[(i, l)];
            }
        }
    }
    let lu = k.clone().full_piv_lu();
    let rhs = nalgebra::DVector::from_column_slice(q.as_slice());
    let mut x = lu
        .solve(&rhs)
        .ok_or_else(|| LangevinError::Numerical("singular Lyapunov system".into()))?;
    for _ in 0..2 {
        let r = &rhs - &k * &x;
        if let Some(dx) = lu.solve(&r) {
            x += dx;
        }
    }
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

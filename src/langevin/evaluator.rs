//! Fast evaluation of the spectrum of one observable `c^T X` at many frequencies, for the
//! fitter's hot loop: one small complex linear solve per frequency, no allocation for up to
//! [`MAXN`] variables.
//!
//! - continuous (paper Eq. A2): `c^T S(f) c = (1/2 pi) |B^T y|^2` with `(A^T + i w) y = c`;
//! - sampled at step `dt`: `c^T S_d(f) c = (dt/2 pi) [2 Re(c . x) - c^T Sigma c]` with
//!   `(I - Phi e^{-i w dt}) x = Sigma c`, `Phi = exp(-A dt)`, assembled as
//!   `(1 - z) I - z (Phi - I)` with `z = e^{-i w dt}` so that slow modes lose no digits;
//! - expected boxcar periodogram of a record of `N` samples ([`LinearSde::expected_periodogram`],
//!   the debiased Whittle likelihood of Sykulski et al., Biometrika 2019): at the Fourier
//!   frequencies `f_k = k / (N dt)`, `k >= 1`,
//!   `E[I_k] = (dt/2 pi) [c(0) + 2 Re sum_{t=1}^{N-1} (1 - t/N) c(t) z^t]`, `c(t) = c^T Phi^t Sigma c`,
//!   summed in closed form with `M = Phi z`, `sum_{t<N} (N - t) M^t = N (I - M)^-1 - (I - M)^-2 M (I - M^N)`
//!   and `M^N = Phi^N` (`z^N = 1`):
//!   `E[I_k] = S_d(f_k) - (dt / pi N) Re c^T (I - M)^-1 M (I - M)^-1 (I - Phi^N) Sigma c`
//!   (the Fejer-kernel leakage of a finite record, large where `S` is steep on the scale `1/T`).
//!   Between Fourier frequencies the same expression (with `Phi^N`, not `M^N`) is the smooth
//!   interpolant the binned likelihood averages over a bin. Removing the series mean does not
//!   change a boxcar periodogram at `k >= 1` (the DFT of a constant vanishes there), so this is
//!   also the expectation of the mean-removed periodogram that is fitted.

use super::LinearSde;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Largest state dimension handled without heap allocation.
pub const MAXN: usize = 4;

/// Precomputed data to evaluate the spectrum of `c^T X` quickly; build with
/// [`LinearSde::evaluator`].
#[derive(Debug, Clone)]
pub struct SpectrumEvaluator {
    n: usize,
    m: usize,
    kind: Kind,
}

#[derive(Debug, Clone)]
enum Kind {
    Continuous {
        at: Vec<f64>,
        b: Vec<f64>,
        c: Vec<f64>,
    },
    Sampled {
        dt: f64,
        /** Phi - I */
        phi: Vec<f64>,
        sc: Vec<f64>,
        c: Vec<f64>,
        csc: f64,
        /// For the expected periodogram of `N` samples: `N` and `(I - Phi^N) Sigma c`.
        record: Option<(f64, Vec<f64>)>,
    },
}

impl SpectrumEvaluator {
    /// `record = Some(N)` (with `sampling`): the expected periodogram of `N` samples.
    pub(super) fn new(
        sde: &LinearSde,
        c: &[f64],
        sampling: Option<f64>,
        record: Option<usize>,
    ) -> Self {
        let n = sde.dim();
        assert_eq!(
            c.len(),
            n,
            "observable has {} coefficients for {n} variables",
            c.len()
        );
        let a = sde.drift();
        let b = sde.noise();
        let m = b.ncols();
        let kind = match sampling {
            None => {
                // row-major A^T: at[i*n + j] = A[j, i]
                let at = (0..n * n).map(|k| a[(k % n, k / n)]).collect();
                let bb = (0..n * m).map(|k| b[(k / m, k % m)]).collect();
                Kind::Continuous {
                    at,
                    b: bb,
                    c: c.to_vec(),
                }
            }
            Some(dt) => {
                let p = sde.propagator_minus_identity(dt);
                let phi = (0..n * n).map(|k| p[(k / n, k % n)]).collect();
                let s = sde.covariance();
                let sc: Vec<f64> = (0..n)
                    .map(|i| (0..n).map(|j| s[(i, j)] * c[j]).sum())
                    .collect();
                let csc = (0..n).map(|i| c[i] * sc[i]).sum();
                // (I - Phi^N) Sigma c = -(e^{-A N dt} - I) Sigma c, without cancellation
                let record = record.map(|len| {
                    let d = super::integrated_propagators(a, len as f64 * dt).0;
                    let u = (0..n)
                        .map(|i| -(0..n).map(|j| d[(i, j)] * sc[j]).sum::<f64>())
                        .collect();
                    (len as f64, u)
                });
                Kind::Sampled {
                    dt,
                    phi,
                    sc,
                    c: c.to_vec(),
                    csc,
                    record,
                }
            }
        };
        Self { n, m, kind }
    }

    /// Spectrum at frequency `f` [Hz].
    pub fn eval(&self, f: f64) -> f64 {
        let n = self.n;
        let mut mat_s = [Complex64::new(0.0, 0.0); MAXN * MAXN];
        let mut vec_s = [Complex64::new(0.0, 0.0); MAXN];
        let (mut mat_h, mut vec_h);
        let (mat, rhs): (&mut [Complex64], &mut [Complex64]) = if n <= MAXN {
            (&mut mat_s[..n * n], &mut vec_s[..n])
        } else {
            mat_h = vec![Complex64::new(0.0, 0.0); n * n];
            vec_h = vec![Complex64::new(0.0, 0.0); n];
            (&mut mat_h, &mut vec_h)
        };
        let w = 2.0 * PI * f;
        match &self.kind {
            Kind::Continuous { at, b, c } => {
                for k in 0..n * n {
                    mat[k] = Complex64::new(at[k], 0.0);
                }
                for i in 0..n {
                    mat[i * n + i].im += w;
                    rhs[i] = Complex64::new(c[i], 0.0);
                }
                solve_in_place(n, mat, rhs);
                let mut s = 0.0;
                for j in 0..self.m {
                    let mut v = Complex64::new(0.0, 0.0);
                    for i in 0..n {
                        v += rhs[i] * b[i * self.m + j];
                    }
                    s += v.norm_sqr();
                }
                s / (2.0 * PI)
            }
            Kind::Sampled {
                dt,
                phi,
                sc,
                c,
                csc,
                record,
            } => {
                let (sn, cs) = (w * dt).sin_cos();
                let z = Complex64::new(cs, -sn);
                // 1 - z = (1 - cos) + i sin, with 1 - cos = sin^2 / (1 + cos) where it cancels
                let omc = if cs > 0.0 {
                    sn * sn / (1.0 + cs)
                } else {
                    1.0 - cs
                };
                let one_minus_z = Complex64::new(omc, sn);
                let fill = |mat: &mut [Complex64]| {
                    for k in 0..n * n {
                        mat[k] = -z * phi[k];
                    }
                    for i in 0..n {
                        mat[i * n + i] += one_minus_z;
                    }
                };
                fill(mat);
                for i in 0..n {
                    rhs[i] = Complex64::new(sc[i], 0.0);
                }
                solve_in_place(n, mat, rhs);
                let cx: f64 = (0..n).map(|i| c[i] * rhs[i].re).sum();
                let sd = dt / (2.0 * PI) * (2.0 * cx - csc);
                let Some((len, u)) = record else {
                    return sd;
                };
                // y = (I - M)^-1 u, then (I - M)^-1 M y with M y = z (Phi - I) y + z y
                for i in 0..n {
                    rhs[i] = Complex64::new(u[i], 0.0);
                }
                fill(mat);
                solve_in_place(n, mat, rhs);
                let mut my = [Complex64::new(0.0, 0.0); MAXN];
                let mut my_h;
                let my: &mut [Complex64] = if n <= MAXN {
                    &mut my[..n]
                } else {
                    my_h = vec![Complex64::new(0.0, 0.0); n];
                    &mut my_h
                };
                for i in 0..n {
                    let mut v = rhs[i];
                    for j in 0..n {
                        v += phi[i * n + j] * rhs[j];
                    }
                    my[i] = z * v;
                }
                rhs.copy_from_slice(my);
                fill(mat);
                solve_in_place(n, mat, rhs);
                let cw: f64 = (0..n).map(|i| c[i] * rhs[i].re).sum();
                sd - dt / (PI * len) * cw
            }
        }
    }

    /// Spectrum at each frequency of `f`, written to `out`.
    pub fn eval_into(&self, f: &[f64], out: &mut [f64]) {
        for (o, &fi) in out.iter_mut().zip(f) {
            *o = self.eval(fi);
        }
    }
}

/// Gaussian elimination with partial pivoting on a row-major `n x n` matrix; the solution
/// replaces `rhs`.
fn solve_in_place(n: usize, a: &mut [Complex64], rhs: &mut [Complex64]) {
    for k in 0..n {
        let mut p = k;
        let mut best = a[k * n + k].norm_sqr();
        for i in k + 1..n {
            let v = a[i * n + k].norm_sqr();
            if v > best {
                best = v;
                p = i;
            }
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            rhs.swap(k, p);
        }
        let inv = a[k * n + k].inv();
        for i in k + 1..n {
            let l = a[i * n + k] * inv;
            if l == Complex64::new(0.0, 0.0) {
                continue;
            }
            for j in k + 1..n {
                let t = a[k * n + j];
                a[i * n + j] -= l * t;
            }
            let t = rhs[k];
            rhs[i] -= l * t;
        }
    }
    for k in (0..n).rev() {
        let mut s = rhs[k];
        for j in k + 1..n {
            s -= a[k * n + j] * rhs[j];
        }
        rhs[k] = s / a[k * n + k];
    }
}

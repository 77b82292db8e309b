//! Fast evaluation of the spectrum of one observable `c^T X` at many frequencies, for the
//! fitter's hot loop: one small complex linear solve per frequency, no allocation for up to
//! [`MAXN`] variables.
//!
//! - continuous (paper Eq. A2): `c^T S(f) c = (1/2 pi) |B^T y|^2` with `(A^T + i w) y = c`;
//! - sampled at step `dt`: `c^T S_d(f) c = (dt/2 pi) [2 Re(c . x) - c^T Sigma c]` with
//!   `(I - Phi e^{-i w dt}) x = Sigma c`, `Phi = exp(-A dt)`, assembled as
//!   `(1 - z) I - z (Phi - I)` with `z = e^{-i w dt}` so that slow modes lose no digits.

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
    },
}

impl SpectrumEvaluator {
    pub(super) fn new(sde: &LinearSde, c: &[f64], sampling: Option<f64>) -> Self {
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
                Kind::Sampled {
                    dt,
                    phi,
                    sc,
                    c: c.to_vec(),
                    csc,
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
                for k in 0..n * n {
                    mat[k] = -z * phi[k];
                }
                for i in 0..n {
                    mat[i * n + i] += one_minus_z;
                    rhs[i] = Complex64::new(sc[i], 0.0);
                }
                solve_in_place(n, mat, rhs);
                let cx: f64 = (0..n).map(|i| c[i] * rhs[i].re).sum();
                dt / (2.0 * PI) * (2.0 * cx - csc)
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

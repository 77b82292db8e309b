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
//! - expected Hann-tapered periodogram of `N` samples (the default fit's data: the taper's
//!   leakage falls off fast, so the ordinates a slow mode dominates are no longer one common
//!   Fejer factor of the record's end points). With the periodic Hann taper
//!   `h_t = 1/2 - cos(2 pi t / N)/2` the tapered DFT is `Y_k = X_k/2 - X_{k-1}/4 - X_{k+1}/4`
//!   (`X` the boxcar DFT; the mean removal sets `X_0 = 0` and changes nothing else), and
//!   `I^H_k = dt |Y_k|^2 / (2 pi sum h^2)`, `sum h^2 = 3N/8`, so
//!   `E[I^H_k] = (8/3) [P_k/4 + (P_{k-1} + P_{k+1})/16]
//!             + (8/3N)(dt/2 pi) [-Re(C_{k,k-1} + C_{k,k+1})/4 + Re C_{k-1,k+1}/8]`
//!   with `P` the boxcar expectation above and the cross-moments of boxcar ordinates `j != 0`
//!   apart `C_{k,k+j} = E[X_k conj(X_{k+j})] = 2i (G_k - G_{k+j}) / (1 - e^{2 pi i j / N})`,
//!   `Re C_{k,k+j} = -(G_k - G_{k+j}) cot(pi j / N)`, where `G_k = Im g(z_k)`,
//!   `g(z) = sum_{m<N} c(m) z^m = c^T (I - Phi z)^-1 (I - Phi^N) Sigma c` (the vector the boxcar
//!   correction solves for already). At `k = 1` the `X_0` terms drop (mean removed).
//!   Shortcut: beyond `k = HANN_EXACT_ORDINATES` (128) the taper only smooths `S_d` over its
//!   spectral window (second moment 1/3 ordinate^2), a relative change `(1/6) S''/S df^2`
//!   = `1/k^2` for `S ~ f^-2` and `10/(3k^2)` for `f^-4` (< 2.1e-4 there), and its leakage
//!   falls as `k^-6`; so `S_d` is used there (three times cheaper; tests/langevin_record.rs
//!   checks the shortcut to < 1e-3 relative for the studied models).

use super::LinearSde;
use crate::spectra::Window;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Ordinates `k` of a Hann-tapered record up to which (and as far from the Nyquist frequency)
/// its expected periodogram is computed exactly; beyond, the sampled spectrum `S_d` (module
/// doc of [`SpectrumEvaluator::eval`]'s shortcut).
pub const HANN_EXACT_ORDINATES: f64 = 128.0;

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
        /// For the expected periodogram of `N` samples.
        record: Option<Record>,
    },
}

/// What the expected periodogram of a finite record needs besides the sampled process.
#[derive(Debug, Clone)]
struct Record {
    /// `N`.
    len: f64,
    /// `(I - Phi^N) Sigma c`.
    u: Vec<f64>,
    window: Window,
    /// Ordinate up to which a tapered expectation is computed exactly (the shortcut).
    exact_up_to: f64,
}

/// The boxcar expectation at one frequency: the expected periodogram `P` and `G = Im g(z)`
/// (module doc).
struct BoxcarParts {
    p: f64,
    g_im: f64,
}

impl SpectrumEvaluator {
    /// `record = Some((N, window))` (with `sampling`): the expected periodogram of `N` samples
    /// tapered by `window`.
    pub(super) fn new(
        sde: &LinearSde,
        c: &[f64],
        sampling: Option<f64>,
        record: Option<(usize, Window)>,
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
                let record = record.map(|(len, window)| {
                    let d = super::integrated_propagators(a, len as f64 * dt).0;
                    let u = (0..n)
                        .map(|i| -(0..n).map(|j| d[(i, j)] * sc[j]).sum::<f64>())
                        .collect();
                    Record {
                        len: len as f64,
                        u,
                        window,
                        exact_up_to: HANN_EXACT_ORDINATES,
                    }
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

    /// The same evaluator without the shortcut of a tapered record's expectation (exact at
    /// every frequency; for the test of the shortcut).
    pub fn without_shortcut(mut self) -> Self {
        if let Kind::Sampled {
            record: Some(r), ..
        } = &mut self.kind
        {
            r.exact_up_to = f64::INFINITY;
        }
        self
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
            Kind::Sampled { record: None, .. } => self.boxcar(f, mat, rhs, false).p,
            Kind::Sampled {
                dt,
                record: Some(rec),
                ..
            } => match rec.window {
                Window::Boxcar => self.boxcar(f, mat, rhs, true).p,
                Window::Hann => {
                    let df = 1.0 / (rec.len * dt);
                    // the shortcut of the module doc
                    if f.abs() > rec.exact_up_to * df {
                        return self.boxcar(f, mat, rhs, false).p;
                    }
                    let first = (f / df - 1.0).abs() < 1e-9;
                    let mid = self.boxcar(f, mat, rhs, true);
                    let up = self.boxcar(f + df, mat, rhs, true);
                    let (n, t) = (rec.len, PI / rec.len);
                    // Re C_{k,k+1}, and the X_0-free k = 1 (mean removed)
                    let c_up = -(mid.g_im - up.g_im) / t.tan();
                    if first {
                        return 8.0 / 3.0 * (mid.p / 4.0 + up.p / 16.0)
                            + 8.0 / (3.0 * n) * dt / (2.0 * PI) * (-c_up / 4.0);
                    }
                    let down = self.boxcar(f - df, mat, rhs, true);
                    let c_down = (mid.g_im - down.g_im) / t.tan();
                    let c_two = -(down.g_im - up.g_im) / (2.0 * t).tan();
                    8.0 / 3.0 * (mid.p / 4.0 + (down.p + up.p) / 16.0)
                        + 8.0 / (3.0 * n) * dt / (2.0 * PI) * (-(c_down + c_up) / 4.0 + c_two / 8.0)
                }
            },
        }
    }

    /// The sampled spectrum at `f` and, with `finite` (and a record), the expected boxcar
    /// periodogram of the record in `p` and `G = Im g(z)` of the module doc; `mat` and `rhs`
    /// are scratch of the state dimension.
    fn boxcar(
        &self,
        f: f64,
        mat: &mut [Complex64],
        rhs: &mut [Complex64],
        finite: bool,
    ) -> BoxcarParts {
        let n = self.n;
        let Kind::Sampled {
            dt,
            phi,
            sc,
            c,
            csc,
            record,
        } = &self.kind
        else {
            unreachable!("boxcar parts of a sampled evaluator only")
        };
        let w = 2.0 * PI * f;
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
        let Some(rec) = record.as_ref().filter(|_| finite) else {
            return BoxcarParts { p: sd, g_im: 0.0 };
        };
        // y = (I - M)^-1 u (g = c . y), then (I - M)^-1 M y with M y = z (Phi - I) y + z y
        for (r, u) in rhs.iter_mut().zip(&rec.u) {
            *r = Complex64::new(*u, 0.0);
        }
        fill(mat);
        solve_in_place(n, mat, rhs);
        let g_im: f64 = (0..n).map(|i| c[i] * rhs[i].im).sum();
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
        BoxcarParts {
            p: sd - dt / (PI * rec.len) * cw,
            g_im,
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

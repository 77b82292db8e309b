//! Exact simulation of a linear SDE at step `dt` (no discretisation error):
//! `X_{n+1} = Phi X_n + xi_n`, `Phi = exp(-A dt)`, `xi_n ~ N(0, Q)`,
//! `Q = Sigma - Phi Sigma Phi^T` (computed from `Phi - I` without cancellation), started from the stationary law `X_0 ~ N(0, Sigma)`.
//! The random stream is xoshiro256++ seeded by `seed` with standard normals from
//! `rand_distr`, so a run is reproducible bit for bit.

use super::{LangevinError, LinearSde, Result};
use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A factor `L` with `L L^T = S` for a symmetric positive semi-definite `S`: Cholesky when it
/// succeeds, else the symmetric eigen-decomposition with eigenvalues below
/// `-1e-10 max|eig|` reported as an error and the small negative ones clamped to zero.
pub(crate) fn psd_factor(s: &DMatrix<f64>, what: &str) -> Result<DMatrix<f64>> {
    if let Some(ch) = s.clone().cholesky() {
        return Ok(ch.l());
    }
    let eig = s.clone().symmetric_eigen();
    let max = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let n = s.nrows();
    let mut l = eig.eigenvectors.clone();
    for j in 0..n {
        let ev = eig.eigenvalues[j];
        if ev < -1e-10 * max {
            return Err(LangevinError::Numerical(format!(
                "{what} is not positive semi-definite (eigenvalue {ev:e}, largest {max:e})"
            )));
        }
        let r = ev.max(0.0).sqrt();
        for i in 0..n {
            l[(i, j)] *= r;
        }
    }
    Ok(l)
}

impl LinearSde {
    /// The exact discretisation at step `dt`: `X_{n+1} = Phi X_n + xi_n`, `Phi = exp(-A dt)`,
    /// `xi ~ N(0, Q)`, `Q = Sigma - Phi Sigma Phi^T`, computed as
    /// `-(D Sigma + Sigma D^T + D Sigma D^T)` with `D = Phi - I` (no cancellation for slow modes).
    pub fn discretisation(&self, dt: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let d = self.dim();
        let dm = self.propagator_minus_identity(dt);
        let phi = &dm + DMatrix::<f64>::identity(d, d);
        let ds = &dm * self.covariance();
        let q = -(&ds + ds.transpose() + &ds * dm.transpose());
        (phi, (&q + q.transpose()) * 0.5)
    }

    /// Simulate `n` samples at step `dt` with the given seed. Returns one vector per
    /// variable (`out[k][i]` = component `k` at time `i dt`).
    pub fn simulate(&self, dt: f64, n: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
        let mut out = vec![Vec::new(); self.dim()];
        self.simulate_chunks(dt, n, seed, n.max(1), |c: &[Vec<f64>]| {
            for (o, x) in out.iter_mut().zip(c) {
                o.extend_from_slice(x);
            }
            Ok::<(), LangevinError>(())
        })?;
        Ok(out)
    }

    /// The observed series y_i = c . X_i of [`Self::simulate`] (`c` a model's
    /// `observable()`, e.g. Omega of the two-OU model): the same numbers, without holding every
    /// variable's samples at once.
    pub fn simulate_observed(&self, c: &[f64], dt: f64, n: usize, seed: u64) -> Result<Vec<f64>> {
        let mut y = Vec::with_capacity(n);
        self.simulate_chunks(dt, n, seed, 65_536, |x: &[Vec<f64>]| {
            y.extend(
                (0..x[0].len()).map(|i| c.iter().zip(x).map(|(ck, xk)| ck * xk[i]).sum::<f64>()),
            );
            Ok::<(), LangevinError>(())
        })?;
        Ok(y)
    }

    /// [`Self::simulate`] handing the samples to `sink` in consecutive blocks of at most
    /// `chunk` per variable (the same numbers, bit for bit), so memory does not grow with `n`.
    pub fn simulate_chunks<E: From<LangevinError>>(
        &self,
        dt: f64,
        n: usize,
        seed: u64,
        chunk: usize,
        mut sink: impl FnMut(&[Vec<f64>]) -> std::result::Result<(), E>,
    ) -> std::result::Result<(), E> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(
                LangevinError::Shape(format!("time step dt = {dt} must be positive")).into(),
            );
        }
        let d = self.dim();
        let (phi, q) = self.discretisation(dt);
        let sigma = self.covariance();
        let lq = psd_factor(&q, "the one-step noise covariance Sigma - Phi Sigma Phi^T")?;
        let l0 = psd_factor(sigma, "the stationary covariance Sigma")?;
        let flat = |m: &DMatrix<f64>| (0..d * d).map(|k| m[(k / d, k % d)]).collect::<Vec<f64>>();
        let (phi, lq, l0) = (flat(&phi), flat(&lq), flat(&l0));
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut xi = vec![0.0; d];
        let mut x = vec![0.0; d];
        let mut y = vec![0.0; d];
        let chunk = chunk.clamp(1, n.max(1));
        let mut out = vec![Vec::with_capacity(chunk); d];
        let draw = |xi: &mut [f64], rng: &mut Xoshiro256PlusPlus| {
            for v in xi.iter_mut() {
                *v = StandardNormal.sample(rng);
            }
        };
        draw(&mut xi, &mut rng);
        for i in 0..d {
            x[i] = (0..d).map(|j| l0[i * d + j] * xi[j]).sum();
        }
        for _ in 0..n {
            for (k, o) in out.iter_mut().enumerate() {
                o.push(x[k]);
            }
            if out.first().is_some_and(|o| o.len() == chunk) {
                sink(&out)?;
                out.iter_mut().for_each(Vec::clear);
            }
            draw(&mut xi, &mut rng);
            for i in 0..d {
                let mut s = 0.0;
                for j in 0..d {
                    s += phi[i * d + j] * x[j] + lq[i * d + j] * xi[j];
                }
                y[i] = s;
            }
            std::mem::swap(&mut x, &mut y);
        }
        if out.first().is_some_and(|o| !o.is_empty()) {
            sink(&out)?;
        }
        Ok(())
    }
}

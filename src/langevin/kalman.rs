//! The exact Gaussian log-likelihood of a sampled series of one observable, by a Kalman
//! filter on the exact discretisation ([`LinearSde::discretisation`]): with `y_n = c^T X_n`
//! observed without noise, `X_{n+1} = Phi X_n + xi_n`, `xi ~ N(0, Q)`, and the stationary
//! start `X_0 ~ N(0, Sigma)`,
//!
//! ```text
//! v_n = y_n - c^T m_n,  F_n = c^T P_n c,  K_n = P_n c / F_n,
//! m_{n+1} = Phi (m_n + K_n v_n),  P_{n+1} = Phi (P_n - F_n K_n K_n^T) Phi^T + Q,
//! -ln L = sum_n (1/2) [ln(2 pi F_n) + v_n^2 / F_n]
//! ```
//!
//! (prediction-error decomposition; `m_0 = 0`, `P_0 = Sigma`). Once `P_n` has converged to
//! the steady state (relative change below 1e-13) the gain is frozen: the rest costs `O(d)`
//! per sample.

use super::LinearSde;

impl LinearSde {
    /// `-ln L` of the series `y` (zero-mean model) of the observable `c^T X` sampled at step
    /// `dt`; `None` when an innovation variance is not positive (a degenerate model).
    pub fn neg_log_likelihood(&self, c: &[f64], dt: f64, y: &[f64]) -> Option<f64> {
        let d = self.dim();
        let (phi, q) = self.discretisation(dt);
        let mut p = self.covariance().clone();
        let mut m = vec![0.0; d];
        let mut nll = 0.0;
        let ln2pi = (2.0 * std::f64::consts::PI).ln();
        let mut n = 0;
        let mut gain = vec![0.0; d];
        while n < y.len() {
            let pc: Vec<f64> = (0..d)
                .map(|i| (0..d).map(|j| p[(i, j)] * c[j]).sum())
                .collect();
            let f = (0..d).map(|i| c[i] * pc[i]).sum::<f64>();
            if !(f.is_finite() && f > 0.0) {
                return None;
            }
            let v = y[n] - (0..d).map(|i| c[i] * m[i]).sum::<f64>();
            nll += 0.5 * (ln2pi + f.ln() + v * v / f);
            for i in 0..d {
                gain[i] = pc[i] / f;
                m[i] += gain[i] * v;
            }
            m = (0..d)
                .map(|i| (0..d).map(|j| phi[(i, j)] * m[j]).sum())
                .collect();
            let mut pu = p.clone();
            for i in 0..d {
                for j in 0..d {
                    pu[(i, j)] -= pc[i] * pc[j] / f;
                }
            }
            let next = &phi * pu * phi.transpose() + &q;
            let change = (&next - &p).norm();
            p = (&next + next.transpose()) * 0.5;
            n += 1;
            if change <= 1e-13 * p.norm() {
                break;
            }
        }
        // steady state: P, F and the gain no longer change
        if n < y.len() {
            let pc: Vec<f64> = (0..d)
                .map(|i| (0..d).map(|j| p[(i, j)] * c[j]).sum())
                .collect();
            let f = (0..d).map(|i| c[i] * pc[i]).sum::<f64>();
            if !(f.is_finite() && f > 0.0) {
                return None;
            }
            for i in 0..d {
                gain[i] = pc[i] / f;
            }
            let phi: Vec<f64> = (0..d * d).map(|k| phi[(k / d, k % d)]).collect();
            let mut u = vec![0.0; d];
            let mut ss = 0.0;
            for &yn in &y[n..] {
                let v = yn - (0..d).map(|i| c[i] * m[i]).sum::<f64>();
                ss += v * v;
                for i in 0..d {
                    u[i] = m[i] + gain[i] * v;
                }
                for i in 0..d {
                    m[i] = (0..d).map(|j| phi[i * d + j] * u[j]).sum();
                }
            }
            nll += 0.5 * ((y.len() - n) as f64 * (ln2pi + f.ln()) + ss / f);
        }
        nll.is_finite().then_some(nll)
    }
}

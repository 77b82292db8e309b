//! Standard errors from the observed Fisher information: the Hessian `H` of the objective at
//! the optimum in log space (`x = ln p`), by central finite differences
//! (`H_ii = [f(x+h e_i) - 2 f(x) + f(x-h e_i)] / h^2`,
//! `H_ij = [f(++) - f(+-) - f(-+) + f(--)] / 4h^2`, `h = 1e-3`).
//! Whittle: `Cov(x) = H^-1` (the objective is a negative log-likelihood). Log least squares:
//! `Cov(x) = 2 s^2 H^-1` with `s^2 = RSS / (n - k)` (Gauss-Newton, residual variance).
//! Back to the parameters by the delta method: `Cov(p)_ij = p_i p_j Cov(x)_ij`.

use super::objective::Problem;
use super::Objective;
use nalgebra::DMatrix;

pub struct Uncertainty {
    /// Covariance of the free log-parameters (NaN where it could not be computed).
    pub cov: DMatrix<f64>,
    pub warnings: Vec<String>,
}

/// Finite-difference Hessian of the objective at `x`.
pub fn hessian(p: &Problem, x: &[f64], f0: f64, h: f64) -> DMatrix<f64> {
    let k = x.len();
    let mut hm = DMatrix::<f64>::zeros(k, k);
    let eval = |d: &[(usize, f64)]| {
        let mut y = x.to_vec();
        for &(i, s) in d {
            y[i] += s;
        }
        p.cost(&y)
    };
    for i in 0..k {
        hm[(i, i)] = (eval(&[(i, h)]) - 2.0 * f0 + eval(&[(i, -h)])) / (h * h);
        for j in 0..i {
            let v = (eval(&[(i, h), (j, h)]) - eval(&[(i, h), (j, -h)]) - eval(&[(i, -h), (j, h)])
                + eval(&[(i, -h), (j, -h)]))
                / (4.0 * h * h);
            hm[(i, j)] = v;
            hm[(j, i)] = v;
        }
    }
    hm
}

/// Covariance of the free log-parameters at the optimum `x` (objective value `f0`).
pub fn from_hessian(p: &Problem, x: &[f64], f0: f64) -> Uncertainty {
    let k = x.len();
    let hm = hessian(p, x, f0, 1e-3);
    let mut warnings = vec![];
    let scale = match p.objective {
        Objective::Whittle => 1.0,
        Objective::LogLsq => {
            let n = p.data.f.len() as f64;
            2.0 * f0 / (n - k as f64).max(1.0)
        }
    };
    let cov = match hm.clone().cholesky() {
        Some(ch) => ch.inverse() * scale,
        None => {
            warnings.push(
                "the Hessian is not positive definite at the optimum (a parameter is not determined by \
                 these data, or the optimum is on a boundary): standard errors are NaN"
                    .into(),
            );
            DMatrix::from_element(k, k, f64::NAN)
        }
    };
    Uncertainty { cov, warnings }
}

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
    /// Covariance of the free log-parameters (diagonal infinite, off-diagonal NaN, for the
    /// parameters the data do not determine).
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
    // Directions the data do not determine (a parameter run off to 0 or infinity in log space,
    // e.g. the intensity of a component buried under another) make H singular. They are
    // removed one at a time (the parameter dominating the softest eigenvector), their
    // standard error is infinite, and the others are conditional on them.
    let mut keep: Vec<usize> = (0..k).collect();
    let mut cov = DMatrix::from_element(k, k, f64::NAN);
    let mut dropped = vec![];
    while !keep.is_empty() {
        let sub = DMatrix::from_fn(keep.len(), keep.len(), |a, b| hm[(keep[a], keep[b])]);
        let max_diag = sub.diagonal().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let eig = sub.clone().symmetric_eigen();
        let (imin, emin) =
            eig.eigenvalues
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (i, &e)| if e < b.1 { (i, e) } else { b },
                );
        if emin > 1e-9 * max_diag {
            if let Some(ch) = sub.cholesky() {
                let inv = ch.inverse() * scale;
                for (a, &i) in keep.iter().enumerate() {
                    for (b, &j) in keep.iter().enumerate() {
                        cov[(i, j)] = inv[(a, b)];
                    }
                }
                break;
            }
        }
        let v = eig.eigenvectors.column(imin);
        let worst = (0..keep.len())
            .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
            .expect("non-empty");
        dropped.push(keep.remove(worst));
    }
    for &i in &dropped {
        cov[(i, i)] = f64::INFINITY;
    }
    if !dropped.is_empty() {
        let names: Vec<&str> = dropped
            .iter()
            .map(|&i| p.model.params()[p.free[i]].name)
            .collect();
        warnings.push(format!(
            "these data do not determine {} (flat likelihood at the optimum, often a parameter run \
             off to 0 or infinity): their standard errors are infinite and the others are conditional on them",
            names.join(", ")
        ));
    }
    Uncertainty { cov, warnings }
}

//! Standard errors from the Fisher information at the optimum.
//!
//! Coordinates `theta`: `ln p` for rates, times and couplings (the search variables), `p`
//! itself for the noise intensities (kind [`ParamKind::Amplitude`]): the spectrum is linear in
//! them, so their derivative is exact (`dS/dq_k` = the spectrum with `q_k = 1` and the other
//! intensities 0) and stays defined when a weak intensity's estimate sits at its bound 0,
//! where the curvature in `ln q` vanishes. With `J_ia = d ln S_model(f_i) / d theta_a`
//! (central differences of step [`LOG_STEP`] in `ln p`, which only needs first derivatives,
//! so no step has to balance truncation against the round-off of a second difference):
//! - Whittle: the expected information `F = sum_i (nu_i / 2) J_i J_i^T` (the Hessian of the
//!   negative log-likelihood at `S_hat = S_model`), `Cov(theta) = F^-1`;
//! - log least squares (Gauss-Newton): `Cov(theta) = s^2 (sum_i w_i J_i J_i^T)^-1`,
//!   `s^2 = RSS / (n - k)`;
//! - a joint MSD term `weight * sum (ln MSD_hat - ln MSD_model)^2` adds
//!   `2 weight sum_t K_t K_t^T`, `K_t = d ln MSD_model(t) / d theta`, to the information.
//!
//! Then `Cov(p)_ab = (dp_a/dtheta_a)(dp_b/dtheta_b) Cov(theta)_ab` (`dp/dtheta = p` for log
//! coordinates, 1 for linear ones). [`hessian`] gives the observed information (finite
//! differences of the objective) for comparison.

use super::objective::Problem;
use super::Objective;
use crate::langevin::ParamKind;
use nalgebra::DMatrix;

/// Step in `ln p` of the central differences of [`from_fisher`] (truncation ~1e-8 relative,
/// round-off ~1e-12).
pub const LOG_STEP: f64 = 1e-4;

#[derive(Debug, Clone)]
pub struct Uncertainty {
    /// Covariance of the free parameters `p` (diagonal infinite, off-diagonal NaN, for the
    /// parameters the data do not determine).
    pub cov: DMatrix<f64>,
    pub warnings: Vec<String>,
}

/// Observed information: the central-difference Hessian of the (centred) objective in
/// `x = ln p_free` at `x` (`f0` its value there), step `h`:
/// `H_ii = [f(x+h e_i) - 2 f(x) + f(x-h e_i)] / h^2`, `H_ij = [f(++) - f(+-) - f(-+) + f(--)] / 4h^2`.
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

/// Per free parameter: `d ln S / d theta` at the data frequencies, `d ln MSD / d theta` at the
/// MSD lags (empty without MSD data), and `dp / dtheta`.
struct Jacobian {
    spectrum: Vec<Vec<f64>>,
    msd: Vec<Vec<f64>>,
    dp: Vec<f64>,
}

/// Derivatives of the model's log spectrum at the data frequencies (and of its log MSD at
/// the MSD lags) with respect to the coordinates `theta` of the module doc, at the free
/// log-parameters `x`; `None` where the model rejects a displaced point on both sides.
fn jacobian(p: &Problem, x: &[f64]) -> Option<Jacobian> {
    let info = p.model.params();
    let full = p.full(x);
    let s0 = p.predict(&full)?;
    let obs = p.model.observable();
    let log_msd = |q: &[f64]| -> Option<Vec<f64>> {
        let Some(msd) = p.msd else {
            return Some(vec![]);
        };
        let sde = p.model.build(q).ok()?;
        msd.lag
            .iter()
            .map(|t| Some(sde.msd(obs, *t).ln()))
            .collect()
    };
    let m0 = log_msd(&full)?;
    let amps: Vec<usize> = (0..info.len())
        .filter(|&i| info[i].kind == ParamKind::Amplitude)
        .collect();
    let mut js = vec![];
    let mut jm = vec![];
    let mut dp = vec![];
    for &i in &p.free {
        if info[i].kind == ParamKind::Amplitude {
            // exact: S is linear in the intensities
            let mut q = full.clone();
            for &k in &amps {
                q[k] = if k == i { 1.0 } else { 0.0 };
            }
            let sde = p.model.build(&q).ok()?;
            let b = p.eval_bins(&p.evaluator(&sde));
            js.push(b.iter().zip(&s0).map(|(b, s)| b / s).collect());
            // the MSD is linear in the intensities too
            let mm = if p.msd.is_some() {
                let b = log_msd(&q)?;
                b.iter().zip(&m0).map(|(b, m)| (b - m).exp()).collect()
            } else {
                vec![]
            };
            jm.push(mm);
            dp.push(1.0);
        } else {
            let shifted = |h: f64| {
                let mut q = full.clone();
                q[i] = full[i] * h.exp();
                Some((p.predict(&q)?, log_msd(&q)?))
            };
            let (plus, minus, span) = match (shifted(LOG_STEP), shifted(-LOG_STEP)) {
                (Some(a), Some(b)) => (a, b, 2.0 * LOG_STEP),
                (Some(a), None) => (a, (s0.clone(), m0.clone()), LOG_STEP),
                (None, Some(b)) => ((s0.clone(), m0.clone()), b, LOG_STEP),
                (None, None) => return None,
            };
            js.push(
                plus.0
                    .iter()
                    .zip(&minus.0)
                    .map(|(a, b)| (a / b).ln() / span)
                    .collect(),
            );
            jm.push(
                plus.1
                    .iter()
                    .zip(&minus.1)
                    .map(|(a, b)| (a - b) / span)
                    .collect(),
            );
            dp.push(full[i]);
        }
    }
    Some(Jacobian {
        spectrum: js,
        msd: jm,
        dp,
    })
}

/// Covariance of the free parameters at the optimum `x` (log-parameters; objective value
/// `f0`, the residual sum of squares for log least squares) from the Fisher information.
pub fn from_fisher(p: &Problem, x: &[f64], f0: f64) -> Uncertainty {
    let k = x.len();
    let Some(Jacobian {
        spectrum: js,
        msd: jm,
        dp,
    }) = jacobian(p, x)
    else {
        return Uncertainty {
            cov: DMatrix::from_diagonal_element(k, k, f64::INFINITY),
            warnings: vec![
                "the model rejects every point next to the optimum: no standard errors".into(),
            ],
        };
    };
    let d = p.data;
    let w: Vec<f64> = match p.objective {
        Objective::Whittle | Objective::WhittlePlain | Objective::Exact => {
            d.dof.iter().map(|nu| 0.5 * nu).collect()
        }
        Objective::LogLsq => p.lsq_weights().iter().map(|w| 2.0 * w).collect(),
    };
    let mut hm = DMatrix::<f64>::zeros(k, k);
    for a in 0..k {
        for b in 0..=a {
            let mut v: f64 = (0..w.len()).map(|i| w[i] * js[a][i] * js[b][i]).sum();
            if let Some(msd) = p.msd {
                v += 2.0 * msd.weight * jm[a].iter().zip(&jm[b]).map(|(u, t)| u * t).sum::<f64>();
            }
            hm[(a, b)] = v;
            hm[(b, a)] = v;
        }
    }
    let mut u = invert(p, &hm, f0);
    for a in 0..k {
        for b in 0..k {
            u.cov[(a, b)] *= dp[a] * dp[b];
        }
    }
    u
}

/// Step in `ln p` of the observed information of [`from_hessian`].
pub const HESSIAN_STEP: f64 = 2e-3;

/// Covariance of the free parameters from the observed information (the central-difference
/// Hessian of `-ln L` in `x = ln p`, [`hessian`]) at the optimum `x` (objective `f0`): for the
/// exact likelihood, which has no per-ordinate Jacobian. `Cov(p)_ab = p_a p_b (H^-1)_ab`.
pub fn from_hessian(p: &Problem, x: &[f64], f0: f64) -> Uncertainty {
    let hm = hessian(p, x, f0, HESSIAN_STEP);
    let mut u = invert(p, &hm, f0);
    let full = p.full(x);
    for (a, &i) in p.free.iter().enumerate() {
        for (b, &j) in p.free.iter().enumerate() {
            u.cov[(a, b)] *= full[i] * full[j];
        }
    }
    u
}

/// `scale * H^-1` of the Hessian (or information) `hm` of the objective (`scale` = 1 for
/// Whittle, `2 RSS / (n - k)` for log least squares), with undetermined directions removed.
fn invert(p: &Problem, hm: &DMatrix<f64>, f0: f64) -> Uncertainty {
    let k = hm.nrows();
    let mut warnings = vec![];
    let scale = match p.objective {
        Objective::Whittle | Objective::WhittlePlain | Objective::Exact => 1.0,
        Objective::LogLsq => {
            let n = p.data.f.len() as f64;
            2.0 * f0 / (n - k as f64).max(1.0)
        }
    };
    // Directions the data do not determine (a parameter without information, or a combination
    // the spectrum does not see, as the seventh tracer parameter) make H singular. They are
    // removed one at a time (the parameter dominating the softest eigenvector of the
    // unit-diagonal matrix), their standard error is infinite, and the others are conditional
    // on them.
    let mut keep: Vec<usize> = (0..k).collect();
    let mut cov = DMatrix::from_element(k, k, f64::NAN);
    let mut dropped = vec![];
    while !keep.is_empty() {
        let sub = DMatrix::from_fn(keep.len(), keep.len(), |a, b| hm[(keep[a], keep[b])]);
        // a parameter without information goes first
        if let Some(a) = (0..keep.len()).find(|&a| !(sub[(a, a)].is_finite() && sub[(a, a)] > 0.0))
        {
            dropped.push(keep.remove(a));
            continue;
        }
        // collinearity on the unit-diagonal matrix (independent of the coordinates' units)
        let r = DMatrix::from_fn(keep.len(), keep.len(), |a, b| {
            sub[(a, b)] / (sub[(a, a)] * sub[(b, b)]).sqrt()
        });
        let eig = r.symmetric_eigen();
        let (imin, emin) =
            eig.eigenvalues
                .iter()
                .enumerate()
                .fold(
                    (0, f64::INFINITY),
                    |b, (i, &e)| if e < b.1 { (i, e) } else { b },
                );
        if emin > 1e-9 {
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

//! Profile-likelihood intervals and bounds, for the parameters whose curvature (Fisher)
//! error is not trustworthy: a time longer than a third of the record or shorter than the
//! sampling step, a relative error above [`super::TRUSTED_RELATIVE_ERROR`] (the likelihood is
//! far from quadratic in `ln p`), or a direction the curvature says is flat. A profile that
//! meets a higher likelihood than the optimum's hands its point back: the fit restarts there.
//!
//! The profile of free parameter `a` is `lp(t) = min over the others of -ln L` with
//! `ln p_a = t` held (each point a Nelder-Mead fit warm-started from its neighbour). The 95 %
//! interval is `{t : 2 [lp(t) - lp(t_hat)] <= 3.841}` (chi^2_1 quantile, Wilks); where one
//! side never crosses that level within a factor [`REACH`] of the optimum the parameter is
//! not determined there, and the other side's one-sided 95 % bound is the crossing of
//! `2 Delta = 2.706`. Crossings are bracketed by geometric steps in `ln p` and refined by
//! bisection. For log least squares `-ln L = RSS (n - k) / (2 RSS_hat)` (the residual
//! variance estimated at the optimum).

use super::objective::{Problem, PENALTY};
use super::optimize;

/// Half the chi^2_1 0.95 quantile (two-sided 95 % interval).
pub const TWO_SIDED: f64 = 0.5 * 3.841_458_820_694_124;
/// Half the chi^2_1 0.90 quantile (one-sided 95 % bound).
pub const ONE_SIDED: f64 = 0.5 * 2.705_543_454_095_404;
/// How far the profile looks: a factor 1e6 either way of the optimum.
pub const REACH: f64 = 13.815_510_557_964_274;

/// The profile of one parameter: per side (below, above the optimum) the 95 % two-sided
/// crossing and the one-sided bound, `None` where the likelihood does not rise that far
/// within [`REACH`].
#[derive(Debug, Clone)]
pub struct Profile {
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub lower_one_sided: Option<f64>,
    pub upper_one_sided: Option<f64>,
    /// The lowest `Delta = lp - lp(t_hat)` met (negative: the optimum was not global).
    pub min_delta: f64,
    /// The free log-parameters where that lowest `Delta` was met (the fit restarts from
    /// there when it is below the optimum).
    pub best_x: Vec<f64>,
}

/// Profile free parameter number `a` of `problem` (free log-parameters `x`, centred
/// objective `c0` there, `scale` turns objective differences into `-ln L` differences,
/// first step `step0` in `ln p`).
pub fn profile(problem: &Problem, x: &[f64], c0: f64, a: usize, scale: f64, step0: f64) -> Profile {
    let k = x.len();
    let ia = problem.free[a];
    let others: Vec<usize> = problem.free.iter().copied().filter(|&i| i != ia).collect();
    // lp(t) - lp(t_hat), warm-started from `warm` (the others' log-parameters)
    let inner = |t: f64, warm: &[f64]| -> (f64, Vec<f64>) {
        let mut base = problem.full(x);
        base[ia] = problem.clamp(ia, t.exp());
        let sub = problem.restricted(base, others.clone());
        if others.is_empty() {
            return (scale * (sub.cost(&[]) - c0), vec![]);
        }
        let l = optimize::nelder_mead(&sub, warm, 0.1, 200 * k as u64);
        let d = if l.cost >= PENALTY {
            f64::INFINITY
        } else {
            scale * (l.cost - c0)
        };
        (d, l.x)
    };
    let warm0: Vec<f64> = (0..k).filter(|&b| b != a).map(|b| x[b]).collect();
    let mut min_delta: f64 = 0.0;
    let mut best_x = x.to_vec();
    let mut side = |dir: f64| -> (Option<f64>, Option<f64>) {
        // walk out: (distance, Delta, warm start) until Delta > TWO_SIDED
        let mut pts: Vec<(f64, f64, Vec<f64>)> = vec![(0.0, 0.0, warm0.clone())];
        let (mut dist, mut step) = (0.0f64, step0);
        while dist < REACH {
            // the last step lands on REACH itself
            dist = (dist + step).min(REACH);
            step *= 1.6;
            let warm = pts.last().expect("start").2.clone();
            let t = x[a] + dir * dist;
            let (d, w) = inner(t, &warm);
            let w = if w.is_empty() { warm } else { w };
            if d < min_delta {
                min_delta = d;
                best_x = w.clone();
                best_x.insert(a, t);
            }
            pts.push((dist, d, w));
            if d > TWO_SIDED {
                break;
            }
        }
        let crossing = |level: f64| -> Option<f64> {
            let j = pts.iter().position(|p| p.1 > level)?;
            let (mut lo, mut hi) = (pts[j - 1].clone(), pts[j].clone());
            for _ in 0..5 {
                let mid = 0.5 * (lo.0 + hi.0);
                let (d, w) = inner(x[a] + dir * mid, &lo.2);
                let w = if w.is_empty() { lo.2.clone() } else { w };
                if d > level {
                    hi = (mid, d, w);
                } else {
                    lo = (mid, d, w);
                }
            }
            // linear in Delta inside the last bracket
            let u = ((level - lo.1) / (hi.1 - lo.1)).clamp(0.0, 1.0);
            let dist = if u.is_finite() {
                lo.0 + u * (hi.0 - lo.0)
            } else {
                hi.0
            };
            Some((x[a] + dir * dist).exp())
        };
        (crossing(TWO_SIDED), crossing(ONE_SIDED))
    };
    let (lower, lower_one_sided) = side(-1.0);
    let (upper, upper_one_sided) = side(1.0);
    Profile {
        lower,
        upper,
        lower_one_sided,
        upper_one_sided,
        min_delta,
        best_x,
    }
}

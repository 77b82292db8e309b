//! argmin drivers: Nelder-Mead from each start, then an L-BFGS polish (More-Thuente line
//! search) with the central-difference gradient; the problem and the solvers stay apart as
//! argmin intends.

use super::objective::{Problem, PENALTY};
use argmin::core::{
    CostFunction, Error, Executor, Gradient, State, TerminationReason, TerminationStatus,
};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::neldermead::NelderMead;
use argmin::solver::quasinewton::LBFGS;

struct Wrap<'p, 'a>(&'p Problem<'a>);

impl CostFunction for Wrap<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, Error> {
        Ok(self.0.cost(x))
    }
}

impl Gradient for Wrap<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Vec<f64>) -> Result<Vec<f64>, Error> {
        Ok(self.0.gradient(x))
    }
}

/// Result of one local search.
#[derive(Debug, Clone)]
pub struct Local {
    pub x: Vec<f64>,
    pub cost: f64,
    /// Stopped by its tolerance (not by the iteration limit).
    pub converged: bool,
}

/// L-BFGS (at most `max_iters`) from the optimum of a Nelder-Mead search `nm`: the better of
/// the two, converged when either met its tolerance.
pub fn polish(p: &Problem, nm: Local, max_iters: u64) -> Local {
    let polished = lbfgs(p, &nm.x, max_iters);
    let converged = nm.converged || polished.converged;
    let best = if polished.cost < nm.cost {
        polished
    } else {
        nm
    };
    Local { converged, ..best }
}

/// Nelder-Mead from `x0` with an initial simplex of steps `step` (log units) along each axis.
pub fn nelder_mead(p: &Problem, x0: &[f64], step: f64, max_iters: u64) -> Local {
    let k = x0.len();
    let mut simplex = vec![x0.to_vec()];
    for i in 0..k {
        let mut v = x0.to_vec();
        v[i] += step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-9)
        .expect("valid tolerance");
    match Executor::new(Wrap(p), solver)
        .configure(|s| s.max_iters(max_iters))
        .run()
    {
        Ok(res) => {
            let st = res.state();
            let converged = matches!(
                st.get_termination_status(),
                TerminationStatus::Terminated(TerminationReason::SolverConverged)
            );
            let x = st.get_best_param().cloned().unwrap_or_else(|| x0.to_vec());
            Local {
                cost: p.cost(&x),
                x,
                converged,
            }
        }
        Err(_) => Local {
            x: x0.to_vec(),
            cost: p.cost(x0),
            converged: false,
        },
    }
}

/// L-BFGS polish from `x0`; returns the start unchanged when the line search fails or the
/// result is not better.
pub fn lbfgs(p: &Problem, x0: &[f64], max_iters: u64) -> Local {
    let c0 = p.cost(x0);
    let start = Local {
        x: x0.to_vec(),
        cost: c0,
        converged: false,
    };
    if c0 >= PENALTY {
        return start;
    }
    let ls = MoreThuenteLineSearch::new();
    let Ok(solver) = LBFGS::new(ls, 8)
        .with_tolerance_cost(1e-13)
        .and_then(|s| s.with_tolerance_grad(1e-7))
    else {
        return start;
    };
    match Executor::new(Wrap(p), solver)
        .configure(|s| s.param(x0.to_vec()).max_iters(max_iters))
        .run()
    {
        Ok(res) => {
            let st = res.state();
            let converged = !matches!(
                st.get_termination_status(),
                TerminationStatus::Terminated(TerminationReason::MaxItersReached)
            );
            match st.get_best_param() {
                Some(x) if p.cost(x) < c0 => Local {
                    cost: p.cost(x),
                    x: x.clone(),
                    converged,
                },
                _ => Local { converged, ..start },
            }
        }
        Err(_) => start,
    }
}

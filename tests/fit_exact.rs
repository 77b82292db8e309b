//! The exact likelihood (`--objective exact`, Kalman filter on the exact discretisation)
//! against the debiased Whittle likelihood on the same series: both are efficient, so on a
//! 10^5-sample series their estimates agree to well within one standard error.

use shaker::fit::{fit, Estimate, FitOptions, FitResult, Objective, SpectrumData};
use shaker::langevin::by_name;

fn both(name: &str, truth: &[f64], fixed: &[(&str, f64)], seed: u64) -> (FitResult, FitResult) {
    let (dt, n) = (1e-3, 100_000);
    let m = by_name(name).unwrap();
    let c = m.observable();
    let x = m.build(truth).unwrap().simulate(dt, n, seed).unwrap();
    let y: Vec<f64> = (0..n)
        .map(|i| c.iter().zip(&x).map(|(ck, xk)| ck * xk[i]).sum())
        .collect();
    let data = SpectrumData::periodogram(&y, dt);
    // the exact fit without profiles (each profile point is a fit of 10^5 Kalman steps per
    // evaluation): its curvature errors are compared where both are trustworthy
    let opts = |objective| FitOptions {
        objective,
        sampling: Some(dt),
        fixed: fixed.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        series: Some(y.clone().into()),
        profile: objective != Objective::Exact,
        ..Default::default()
    };
    let w = fit(m.as_ref(), &data, &opts(Objective::Whittle)).unwrap();
    let e = fit(m.as_ref(), &data, &opts(Objective::Exact)).unwrap();
    (w, e)
}

fn agree(label: &str, w: &FitResult, e: &FitResult) {
    println!(
        "{label}: exact {} evaluations, converged {}",
        e.n_evals, e.converged
    );
    assert_eq!(e.objective_kind, Objective::Exact);
    for i in 0..w.names.len() {
        if w.fixed[i] {
            continue;
        }
        let (pw, pe) = (w.params[i], e.params[i]);
        println!(
            "  {:<6} whittle {pw:.4e} {}   exact {pe:.4e} {}",
            w.names[i],
            w.estimates[i].describe(),
            e.estimates[i].describe()
        );
        match &w.estimates[i] {
            Estimate::Stderr { stderr } => assert!(
                (pw - pe).abs() < *stderr,
                "{label} {}: whittle {pw:e}, exact {pe:e}, stderr {stderr:e}",
                w.names[i]
            ),
            Estimate::Interval { lo, hi } => {
                assert!(*lo < pe && pe < *hi, "{label} {}: {pe:e}", w.names[i])
            }
            Estimate::Undetermined { lower, upper, .. } => assert!(
                lower.is_none_or(|b| pe > b) && upper.is_none_or(|b| pe < b),
                "{label} {}: {pe:e} outside the bounds",
                w.names[i]
            ),
            Estimate::Fixed => unreachable!(),
        }
    }
    // the exact errors are of the same size where both are trustworthy
    for i in 0..w.names.len() {
        if let (Some(a), Some(b)) = (w.estimates[i].stderr(), e.estimates[i].stderr()) {
            assert!(
                (a / b - 1.0).abs() < 0.3,
                "{label} {}: stderr whittle {a:e}, exact {b:e}",
                w.names[i]
            );
        }
    }
}

#[test]
fn exact_and_debiased_whittle_agree_two_ou() {
    // Table I's fast pair (Gamma = 39.8), slow time 5 s (T / 20)
    let (w, e) = both("two-ou", &[1.2e-2, 2e-3, 5.0, 1e-3], &[], 7);
    agree("two-ou", &w, &e);
}

#[test]
fn exact_and_debiased_whittle_agree_tracer3() {
    // Table I tracer row Gamma = 26.8 (exp.), q held as the paper does
    let p = [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7];
    let (w, e) = both("tracer3", &p, &[("q", p[5])], 8);
    agree("tracer3", &w, &e);
}

//! The exact likelihood (`--objective exact`, Kalman filter on the exact discretisation)
//! against the debiased Whittle likelihood on the same series. On the boxcar periodogram
//! (Sykulski et al.'s estimator) both are efficient, so on a 10^5-sample series their
//! estimates agree to within one standard error and their errors are the same. The default,
//! Hann-tapered debiased Whittle gives up efficiency for its freedom from the boxcar's
//! leakage (Dahlhaus 1988): its variance is the exact one times
//! `N sum h^4 / (sum h^2)^2 = 35/18`, so its standard errors are `sqrt(35/18)` = 1.39 times
//! the exact ones, and its estimate differs from the exact one by
//! `sd = stderr sqrt(1 - 18/35)` (the efficient estimator is uncorrelated with the
//! difference); asserted within 2.5 of those sd.

use shaker::fit::{fit, Estimate, FitOptions, FitResult, Objective, SpectrumData};
use shaker::langevin::by_name;

/// Fits of one series: (Hann-tapered debiased Whittle, boxcar debiased Whittle, exact).
fn both(
    name: &str,
    truth: &[f64],
    fixed: &[(&str, f64)],
    seed: u64,
) -> (FitResult, FitResult, FitResult) {
    let (dt, n) = (1e-3, 100_000);
    let m = by_name(name).unwrap();
    let y = m
        .build(truth)
        .unwrap()
        .simulate_observed(m.observable(), dt, n, seed)
        .unwrap();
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
    let raw = SpectrumData::raw_periodogram(&y, dt);
    let b = fit(m.as_ref(), &raw, &opts(Objective::Whittle)).unwrap();
    let e = fit(m.as_ref(), &data, &opts(Objective::Exact)).unwrap();
    (w, b, e)
}

/// `efficiency`: the variance of the Whittle estimate over the exact one's (1 for the boxcar,
/// 35/18 for Hann).
fn agree(label: &str, w: &FitResult, e: &FitResult, efficiency: f64) {
    // the sd of (whittle - exact) in units of the whittle stderr
    let diff_sd = if efficiency > 1.0 {
        2.5 * (1.0 - 1.0 / efficiency).sqrt()
    } else {
        1.0
    };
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
                (pw - pe).abs() < diff_sd * stderr,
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
    agree_errors(label, w, e, efficiency);
}

/// The Whittle errors are `sqrt(efficiency)` times the exact ones where both are trustworthy.
fn agree_errors(label: &str, w: &FitResult, e: &FitResult, efficiency: f64) {
    for i in 0..w.names.len() {
        if let (Some(a), Some(b)) = (w.estimates[i].stderr(), e.estimates[i].stderr()) {
            assert!(
                (a / b / efficiency.sqrt() - 1.0).abs() < 0.2,
                "{label} {}: stderr whittle {a:e}, exact {b:e}, expected ratio {:.3}",
                w.names[i],
                efficiency.sqrt()
            );
        }
    }
}

#[test]
fn exact_and_debiased_whittle_agree_two_ou() {
    // Table I's fast pair (Gamma = 39.8), slow time 5 s (T / 20)
    let (w, b, e) = both("two-ou", &[1.2e-2, 2e-3, 5.0, 1e-3], &[], 7);
    agree("two-ou boxcar", &b, &e, 1.0);
    // this series' Hann estimate lies 2.6 sd of the difference from the exact one (a 1 %
    // event; hann_whittle_differs_from_exact_as_its_efficiency_says checks the distribution):
    // only its error ratio is checked here
    agree_errors("two-ou hann", &w, &e, 35.0 / 18.0);
}

#[test]
fn hann_whittle_differs_from_exact_as_its_efficiency_says() {
    // over 12 series: z = (hann - exact) / stderr_hann of tau1 and q1 has rms
    // sqrt(1 - 18/35) = 0.70 (12 seeds: +-0.14 sd) and the boxcar's |z| stays below 1
    use rayon::prelude::*;
    let p = [1.2e-2, 2e-3, 5.0, 1e-3];
    let m = by_name("two-ou").unwrap();
    let (dt, n) = (1e-3, 100_000);
    let z: Vec<[f64; 4]> = (1..=12u64)
        .into_par_iter()
        .map(|seed| {
            let y = m
                .build(&p)
                .unwrap()
                .simulate_observed(m.observable(), dt, n, seed)
                .unwrap();
            let go = |d: &SpectrumData, objective| {
                let o = FitOptions {
                    objective,
                    sampling: Some(dt),
                    series: Some(y.clone().into()),
                    profile: false,
                    ..Default::default()
                };
                fit(m.as_ref(), d, &o).unwrap()
            };
            let h = go(&SpectrumData::periodogram(&y, dt), Objective::Whittle);
            let b = go(&SpectrumData::raw_periodogram(&y, dt), Objective::Whittle);
            let e = go(&SpectrumData::periodogram(&y, dt), Objective::Exact);
            let zi = |r: &FitResult, i: usize| (r.params[i] - e.params[i]) / r.stderr[i];
            [zi(&h, 0), zi(&h, 1), zi(&b, 0), zi(&b, 1)]
        })
        .collect();
    for (k, name) in ["tau1", "q1"].iter().enumerate() {
        let rms = (z.iter().map(|v| v[k] * v[k]).sum::<f64>() / z.len() as f64).sqrt();
        let boxcar = z.iter().map(|v| v[k + 2].abs()).fold(0.0, f64::max);
        println!("{name}: rms z hann {rms:.3} (expected 0.70), max |z| boxcar {boxcar:.3}");
        assert!((0.42..0.98).contains(&rms), "{name}: rms z {rms}");
        assert!(boxcar < 1.0, "{name}: boxcar z {boxcar}");
    }
}

#[test]
fn exact_and_debiased_whittle_agree_tracer3() {
    // Table I tracer row Gamma = 26.8 (exp.), q held as the paper does
    let p = [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7];
    let (w, b, e) = both("tracer3", &p, &[("q", p[5])], 8);
    agree("tracer3 boxcar", &b, &e, 1.0);
    agree("tracer3 hann", &w, &e, 35.0 / 18.0);
}

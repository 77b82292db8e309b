//! Parameter recovery: series simulated exactly from the paper's Table I sets are fitted back
//! (Whittle on the raw periodogram against the sampled-process spectrum); every parameter
//! must lie within 3 standard errors, the optimum must be at least as good as the truth, and
//! the well-determined parameters must have small errors (so the test has power).

use shaker::fit::objective::Problem;
use shaker::fit::{fit, Estimate, FitOptions, FitResult, Objective, SpectrumData};
use shaker::langevin::by_name;

/// Simulate, fit, and check; returns the result for extra checks.
fn recover(
    name: &str,
    truth: &[f64],
    dt: f64,
    n: usize,
    seed: u64,
    opts: FitOptions,
    powerful: &[&str],
) -> FitResult {
    let m = by_name(name).unwrap();
    let sde = m.build(truth).unwrap();
    let y = sde.simulate_observed(m.observable(), dt, n, seed).unwrap();
    let data = SpectrumData::periodogram(&y, dt);
    let opts = FitOptions {
        sampling: Some(dt),
        ..opts
    };
    let r = fit(m.as_ref(), &data, &opts).unwrap();
    for (i, nm) in r.names.iter().enumerate() {
        if r.fixed[i] {
            continue;
        }
        let (p, se) = (r.params[i], r.stderr[i]);
        assert!(se.is_finite() && se > 0.0, "{name} {nm}: stderr {se}");
        assert!(
            (p - truth[i]).abs() < 3.0 * se,
            "{name} {nm}: fitted {p:.4e} +- {se:.3e}, true {:.4e}",
            truth[i]
        );
    }
    for nm in powerful {
        let (p, se) = r.get(nm).unwrap();
        assert!(
            se < 0.1 * p,
            "{name} {nm}: relative error {} too large for a test with power",
            se / p
        );
    }
    // the optimiser found at least the likelihood of the truth (on the data it fitted)
    let sel = data
        .select(opts.fmin, opts.fmax, &opts.exclude)
        .compress(opts.bins_per_decade.unwrap());
    let free: Vec<usize> = (0..truth.len()).filter(|&i| !r.fixed[i]).collect();
    let prob = Problem::new(
        m.as_ref(),
        &sel,
        truth.to_vec(),
        free,
        opts.objective,
        Some(dt),
        None,
    );
    let c_truth = prob.cost_full(truth);
    assert!(
        r.objective <= c_truth + 1e-6 * c_truth.abs(),
        "{name}: fit {} worse than truth {c_truth}",
        r.objective
    );
    r
}

/// Collective variable, Table I (Gamma = 30.6, 39.8, 59.8) with tau_2 shortened to 5 s.
#[test]
fn collective_two_ou_table_one() {
    for (gamma, p) in [
        (30.6, [1.1e-2, 1.4e-3, 5.0, 9.9e-5]),
        (39.8, [1.2e-2, 2.0e-3, 5.0, 6.1e-6]),
        (59.8, [1.4e-2, 3.6e-3, 5.0, 5.4e-6]),
    ] {
        let r = recover(
            "two-ou",
            &p,
            1e-3,
            400_000,
            gamma as u64,
            FitOptions::default(),
            &["tau1", "q1"],
        );
        assert!(
            r.params[0] < r.params[2],
            "Gamma {gamma}: fast component first"
        );
    }
}

/// Tracer, Table I experiment rows (Gamma = 26.8, 30.6, 39.8), with q held at its value as the
/// paper does: the omega spectrum (Eq. A7) has six independent coefficients for seven
/// parameters, so only with one parameter held are the others determined.
#[test]
fn tracer_table_one() {
    for (gamma, p) in [
        (
            26.8,
            [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7],
        ),
        (
            30.6,
            [1.10e-01, 1.4e-03, 4.0e+01, 3.4e-03, 3.3e-03, 7.3e-01, 2.8],
        ),
        (
            39.8,
            [1.11e-01, 2.0e-03, 1.1e+01, 2.5e-03, 4.2e-03, 9.5e-01, 2.1],
        ),
    ] {
        let opts = FitOptions {
            fixed: vec![("q".into(), p[5])],
            ..Default::default()
        };
        let r = recover("tracer3", &p, 1e-3, 1_000_000, gamma as u64, opts, &["tau"]);
        // at 10^6 samples q1 (~300 % curvature error) may be reported undetermined, then
        // with a one-sided bound that holds; nothing else may warn
        for (i, e) in r.estimates.iter().enumerate() {
            if let Estimate::Undetermined { lower, upper, .. } = e {
                assert_eq!(r.names[i], "q1", "Gamma {gamma}: {e:?}");
                assert!(lower.is_none_or(|b| b < p[i]) && upper.is_none_or(|b| b > p[i]));
            }
        }
        let others: Vec<&String> = r
            .warnings
            .iter()
            .filter(|w| !w.starts_with("q1 is not determined"))
            .collect();
        assert!(others.is_empty(), "{others:?}");
    }
}

/// With all seven tracer parameters free the fit still reaches at least the likelihood of the
/// truth (it nests the q-fixed fit), and warns that one direction is undetermined.
#[test]
fn tracer_all_free_warns() {
    let p = [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7];
    let m = by_name("tracer3").unwrap();
    let y = m
        .build(&p)
        .unwrap()
        .simulate(1e-3, 1_000_000, 5)
        .unwrap()
        .remove(0);
    let data = SpectrumData::periodogram(&y, 1e-3);
    let free = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            sampling: Some(1e-3),
            ..Default::default()
        },
    )
    .unwrap();
    let fixed_opts = FitOptions {
        sampling: Some(1e-3),
        fixed: vec![("q".into(), p[5])],
        ..Default::default()
    };
    let fixed = fit(m.as_ref(), &data, &fixed_opts).unwrap();
    assert!(
        free.warnings.iter().any(|w| w.contains("hold q fixed")),
        "{:?}",
        free.warnings
    );
    assert!(free.objective <= fixed.objective + 1e-6 * fixed.objective.abs());
    assert_eq!(fixed.get("q").unwrap(), (p[5], 0.0));
    assert_eq!(fixed.n_free, 6);
}

/// Log least squares on a log-binned periodogram recovers an OU, and the band/exclusion
/// options restrict the data.
#[test]
fn ou_log_lsq_and_bands() {
    let m = by_name("ou").unwrap();
    let (tau, q, dt) = (0.01, 0.3, 1e-3);
    let y = m
        .build(&[tau, q])
        .unwrap()
        .simulate(dt, 200_000, 9)
        .unwrap()
        .remove(0);
    let raw = shaker::spectra::periodogram(&y, dt, &shaker::spectra::PeriodogramOpts::raw());
    let binned: SpectrumData = (&shaker::spectra::log_bin(&raw, 150)).into();
    let opts = FitOptions {
        objective: Objective::LogLsq,
        sampling: Some(dt),
        bins_per_decade: None,
        ..Default::default()
    };
    let r = fit(m.as_ref(), &binned, &opts).unwrap();
    for (i, t) in [tau, q].iter().enumerate() {
        assert!(
            (r.params[i] - t).abs() < 3.0 * r.stderr[i] && r.stderr[i] < 0.05 * t,
            "{:?}",
            r
        );
    }
    let whole: SpectrumData = (&raw).into();
    let opts = FitOptions {
        fmin: Some(1.0),
        fmax: Some(200.0),
        exclude: vec![(90.0, 110.0)],
        sampling: Some(dt),
        ..Default::default()
    };
    let r = fit(m.as_ref(), &whole, &opts).unwrap();
    assert!(
        r.fmin >= 1.0 && r.fmax <= 200.0,
        "band {} {}",
        r.fmin,
        r.fmax
    );
    assert!(
        (r.n_effective - (199.0 * 200.0 - 20.0 * 200.0)).abs() < 3.0 * 200.0,
        "n_eff {}",
        r.n_effective
    );
    assert!((r.params[0] - tau).abs() < 3.0 * r.stderr[0]);
}

/// Without the aliasing correction a fit up to Nyquist is biased; with it, it is not.
#[test]
fn aliasing_matters_near_nyquist() {
    let m = by_name("ou").unwrap();
    let (tau, q, dt) = (3e-3, 0.5, 2e-3);
    let y = m
        .build(&[tau, q])
        .unwrap()
        .simulate(dt, 400_000, 11)
        .unwrap()
        .remove(0);
    let data = SpectrumData::periodogram(&y, dt);
    let good = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            sampling: Some(dt),
            ..Default::default()
        },
    )
    .unwrap();
    let bad = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            sampling: None,
            ..Default::default()
        },
    )
    .unwrap();
    assert!((good.params[0] - tau).abs() < 3.0 * good.stderr[0]);
    assert!(
        (bad.params[0] - tau).abs() > 10.0 * bad.stderr[0],
        "continuous fit {:?}",
        bad.params
    );
    assert!(good.aic < bad.aic);
}

/// AIC prefers the true model: a two-OU series is better described by two-ou than by ou.
#[test]
fn aic_selects_two_ou_over_ou() {
    let truth = [1.1e-2, 1.4e-3, 5.0, 9.9e-5];
    let m2 = by_name("two-ou").unwrap();
    let y = m2
        .build(&truth)
        .unwrap()
        .simulate_observed(m2.observable(), 1e-3, 400_000, 3)
        .unwrap();
    let data = SpectrumData::periodogram(&y, 1e-3);
    let opts = FitOptions {
        sampling: Some(1e-3),
        ..Default::default()
    };
    let r2 = fit(m2.as_ref(), &data, &opts).unwrap();
    let r1 = fit(by_name("ou").unwrap().as_ref(), &data, &opts).unwrap();
    assert!(
        r2.aic < r1.aic - 100.0 && r2.bic < r1.bic - 100.0,
        "AIC {} vs {}",
        r2.aic,
        r1.aic
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let m = by_name("ou").unwrap();
    let data = SpectrumData {
        f: vec![1.0, 2.0],
        s: vec![1.0],
        dof: vec![2.0, 2.0],
        spread: vec![],
        record: None,
    };
    assert!(fit(m.as_ref(), &data, &FitOptions::default())
        .unwrap_err()
        .to_string()
        .contains("lengths"));
    let data = SpectrumData {
        f: vec![1.0, 2.0, 3.0, 4.0],
        s: vec![1.0; 4],
        dof: vec![2.0; 4],
        spread: vec![],
        record: None,
    };
    let e = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            fixed: vec![("nope".into(), 1.0)],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("nope") && e.to_string().contains("tau q"),
        "{e}"
    );
    let e = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            fmin: Some(10.0),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("usable"), "{e}");
}

/// Two independent computations of the standard errors agree: the expected (Fisher)
/// information the fitter reports and the observed information (the finite-difference
/// Hessian of the objective at the optimum, `uncertainty::hessian`), to 2% (measured: 0.05%;
/// a wrong Jacobian, a missing factor 1/2 of the dof or a wrong delta method shows at O(1)).
#[test]
fn fisher_and_observed_information_agree() {
    use shaker::fit::uncertainty::hessian;
    let truth = [1.1e-2, 1.4e-3, 5.0, 9.9e-5 * 3.9e3 / 5.0];
    let (dt, n) = (1e-3, 1_000_000);
    let m = by_name("two-ou").unwrap();
    let y = m
        .build(&truth)
        .unwrap()
        .simulate_observed(m.observable(), dt, n, 21)
        .unwrap();
    let data = SpectrumData::periodogram(&y, dt);
    let opts = FitOptions {
        sampling: Some(dt),
        ..Default::default()
    };
    let r = fit(m.as_ref(), &data, &opts).unwrap();
    let sel = data.select(None, None, &[]).compress(50.0);
    let prob = Problem::new(
        m.as_ref(),
        &sel,
        r.params.clone(),
        vec![0, 1, 2, 3],
        Objective::Whittle,
        Some(dt),
        None,
    );
    let x = prob.to_x(&r.params);
    let h = hessian(&prob, &x, prob.cost(&x), 1e-3);
    let cov = h.try_inverse().expect("positive definite at the optimum");
    for i in 0..4 {
        let obs = cov[(i, i)].sqrt();
        let exp = r.log_stderr[i];
        println!("{}: observed {obs:.4e} expected {exp:.4e}", r.names[i]);
        assert!(
            (obs / exp - 1.0).abs() < 0.02,
            "{}: log stderr observed {obs:.4e}, Fisher {exp:.4e}",
            r.names[i]
        );
    }
}

/// The binned (Gamma) likelihood is unbiased: fitted to the exact expected periodogram of a
/// 10^7-sample OU series (every ordinate at its mean), the 50-bins-per-decade fit returns the
/// truth to < 0.05 standard errors (measured 0.000) when each bin is compared with the
/// model's mean over it (the `spread` nodes), and is off by > 0.15 standard errors in tau
/// (measured 0.26) when the model is taken at the bin's mean frequency (the bias the spread
/// removes; so the test has power).
#[test]
fn binned_likelihood_is_unbiased() {
    let (tau, q, dt, n) = (3e-3, 0.62, 1e-3, 10_000_000usize);
    let m = by_name("ou").unwrap();
    let ev = m
        .build(&[tau, q])
        .unwrap()
        .evaluator(m.observable(), Some(dt));
    let f: Vec<f64> = (1..n / 2).map(|k| k as f64 / (n as f64 * dt)).collect();
    let mut s = vec![0.0; f.len()];
    ev.eval_into(&f, &mut s);
    let exact = SpectrumData {
        dof: vec![2.0; f.len()],
        f,
        s,
        spread: vec![],
        record: None,
    }
    .compress(50.0);
    let opts = FitOptions {
        sampling: Some(dt),
        bins_per_decade: None,
        ..Default::default()
    };
    let z = |data: &SpectrumData| {
        let r = fit(m.as_ref(), data, &opts).unwrap();
        (r.params[0] - tau) / r.stderr[0]
    };
    let with_spread = z(&exact);
    let midpoint = z(&SpectrumData {
        spread: vec![],
        ..exact.clone()
    });
    println!("tau bias / stderr: bin mean {with_spread:.3}, bin midpoint {midpoint:.3}");
    assert!(with_spread.abs() < 0.05, "bias {with_spread} stderr");
    assert!(midpoint.abs() > 0.15, "midpoint bias {midpoint} stderr");
}

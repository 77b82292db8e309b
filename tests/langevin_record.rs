//! Finite records of a sampled linear SDE. The expected periodogram
//! ([`LinearSde::expected_periodogram`], the debiased Whittle likelihood's model), boxcar and
//! Hann-tapered: its closed form against the brute-force quadratic form of the mean-removed,
//! tapered series, and against the mean of many simulated periodograms. The exact likelihood
//! ([`LinearSde::neg_log_likelihood`], Kalman filter) against the dense Gaussian density.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use shaker::langevin::{by_name, LinearSde};
use shaker::spectra::{periodogram, PeriodogramOpts, Window};
use std::f64::consts::PI;

/// `E[I_k] = dt/(2 pi sum h^2) v^H H P C P H v` with `C_mn = c(|m-n|)` the exact
/// autocovariance of the sampled observable, `P = I - 1 1^T / N` the mean removal,
/// `H = diag(h)` the taper and `v_n = e^{-2 pi i k n / N}`.
fn brute_force(sde: &LinearSde, c: &[f64], dt: f64, n: usize, window: Window) -> Vec<f64> {
    let cov: Vec<f64> = (0..n)
        .map(|t| {
            let m = sde.autocovariance(t as f64 * dt);
            let v = DVector::from_column_slice(c);
            (v.transpose() * m * v)[(0, 0)]
        })
        .collect();
    let cm = DMatrix::from_fn(n, n, |i, j| cov[i.abs_diff(j)]);
    let p = DMatrix::<f64>::identity(n, n) - DMatrix::from_element(n, n, 1.0 / n as f64);
    let h = DMatrix::from_diagonal(&DVector::from_vec(window.coefficients(n)));
    let hh: f64 = window.coefficients(n).iter().map(|v| v * v).sum();
    let pcp = (&h * &p * cm * &p * &h).map(|x| Complex64::new(x, 0.0));
    (1..=n / 2)
        .map(|k| {
            let v = DVector::from_fn(n, |i, _| {
                Complex64::from_polar(1.0, -2.0 * PI * (k * i) as f64 / n as f64)
            });
            let q = (v.adjoint() * &pcp * &v)[(0, 0)];
            dt / (2.0 * PI * hh) * q.re
        })
        .collect()
}

#[test]
fn closed_form_matches_the_mean_removed_quadratic_form() {
    let (dt, n) = (0.01, 96);
    let t = n as f64 * dt;
    let cases: [(&str, Vec<f64>); 3] = [
        // slow time 10 T, 1 T and T / 10 beside a fast one
        ("two-ou", vec![0.03, 2e-3, 10.0 * t, 0.5]),
        ("two-ou", vec![0.03, 2e-3, t, 0.05]),
        // Table I tracer row Gamma = 19.5 (exp.), tau2 = 4.6e3 s shortened to 10 T
        (
            "tracer3",
            vec![1.03e-01, 1.0e-03, 10.0 * t, 4.2e-01, 2.8e-03, 4.5e-01, 6.8],
        ),
    ];
    for (name, p) in cases {
        let m = by_name(name).unwrap();
        let sde = m.build(&p).unwrap();
        let plain = sde.evaluator(m.observable(), Some(dt));
        for window in [Window::Boxcar, Window::Hann] {
            let exact = brute_force(&sde, m.observable(), dt, n, window);
            let ev = sde.expected_periodogram(m.observable(), dt, n, window);
            let mut worst_bias: f64 = 0.0;
            for (j, e) in exact.iter().enumerate() {
                let f = (j + 1) as f64 / t;
                let got = ev.eval(f);
                assert!(
                    (got - e).abs() <= 1e-9 * e,
                    "{name} {p:?} {window:?} k = {}: closed form {got:e}, quadratic form {e:e}",
                    j + 1
                );
                worst_bias = worst_bias.max((plain.eval(f) / e - 1.0).abs());
            }
            // the infinite-record spectrum S_d is visibly not the expectation of a finite
            // record (for Hann at the first ordinates, where the mean removal and the
            // taper's own width matter)
            assert!(
                worst_bias > 0.05,
                "{name} {window:?}: S_d within {worst_bias} of E[I]"
            );
        }
    }
}

#[test]
fn mean_of_simulated_periodograms_is_the_expected_periodogram() {
    // tau_2 = 5 T: the Fejer leakage roughly doubles the low-frequency expectation
    let (dt, n, records) = (0.01, 128, 4000);
    let t = n as f64 * dt;
    let m = by_name("two-ou").unwrap();
    let p = [0.02, 2e-3, 5.0 * t, 4e-3];
    let sde = m.build(&p).unwrap();
    let x = sde.simulate(dt, n * records, 17).unwrap();
    let y: Vec<f64> = x[0].iter().zip(&x[1]).map(|(a, b)| a + b).collect();
    let mut mean = vec![0.0; n / 2 + 1];
    for r in 0..records {
        // consecutive records of one exact path: neighbours are correlated through the slow
        // mode, but over 4000 records (800 tau_2) the mean still converges
        let s = periodogram(&y[r * n..(r + 1) * n], dt, &PeriodogramOpts::raw());
        for (m, v) in mean.iter_mut().zip(&s.s) {
            *m += v / records as f64;
        }
    }
    let ev = sde.expected_periodogram(m.observable(), dt, n, Window::Boxcar);
    let plain = sde.evaluator(m.observable(), Some(dt));
    for (k, mk) in mean.iter().enumerate().take(9).skip(1) {
        let f = k as f64 / t;
        let e = ev.eval(f);
        // a periodogram ordinate has sd ~ its mean: 4000 records give 1.6 %; 4 sigma
        assert!(
            (mk / e - 1.0).abs() < 4.0 / (records as f64).sqrt(),
            "k = {k}: mean periodogram {mk:e}, E[I] {e:e}, S_d {:e}",
            plain.eval(f)
        );
    }
    // and the plain spectrum is far from it at the first ordinate
    assert!(mean[1] / plain.eval(1.0 / t) > 1.2);
}

#[test]
fn kalman_likelihood_is_the_dense_gaussian_density() {
    // -ln L = (1/2) [N ln 2 pi + ln det C + y^T C^-1 y], C_mn = c(|m - n|)
    let dt = 0.01;
    for (name, p, n) in [
        ("two-ou", vec![0.03, 2e-3, 5.0, 0.5], 150),
        (
            "tracer3",
            vec![1.03e-01, 1.0e-03, 10.0, 4.2e-01, 2.8e-03, 4.5e-01, 6.8],
            150,
        ),
        // long enough for the steady-state branch of the filter
        ("ou", vec![0.02, 1.0], 1500),
    ] {
        let m = by_name(name).unwrap();
        let sde = m.build(&p).unwrap();
        let c = m.observable();
        let x = sde.simulate(dt, n, 5).unwrap();
        let y: Vec<f64> = (0..n)
            .map(|i| c.iter().zip(&x).map(|(ck, xk)| ck * xk[i]).sum())
            .collect();
        let cv = DVector::from_column_slice(c);
        let cov: Vec<f64> = (0..n)
            .map(|t| (cv.transpose() * sde.autocovariance(t as f64 * dt) * &cv)[(0, 0)])
            .collect();
        let cm = DMatrix::from_fn(n, n, |i, j| cov[i.abs_diff(j)]);
        let ch = cm.cholesky().expect("positive definite");
        let logdet: f64 = 2.0 * ch.l().diagonal().iter().map(|v| v.ln()).sum::<f64>();
        let yv = DVector::from_vec(y.clone());
        let quad = yv.dot(&ch.solve(&yv));
        let dense = 0.5 * (n as f64 * (2.0 * PI).ln() + logdet + quad);
        let kalman = sde.neg_log_likelihood(c, dt, &y).unwrap();
        assert!(
            (kalman - dense).abs() < 1e-7 * dense.abs().max(1.0),
            "{name}: Kalman {kalman}, dense {dense}"
        );
    }
}

#[test]
fn hann_shortcut_is_within_1e3_of_the_exact_expectation() {
    // beyond HANN_EXACT_ORDINATES the tapered expectation is replaced by S_d: check it for
    // the models of the coverage study (1000 s at 1 ms) and the paper workflow's record
    // (20 s at 0.1 ms, the collective fast time 4e-4 s measured there)
    let cases: [(&str, Vec<f64>, f64, usize); 5] = [
        ("two-ou", vec![1.2e-2, 2e-3, 100.0, 5e-5], 1e-3, 1_000_000),
        ("two-ou", vec![1.2e-2, 2e-3, 1e4, 5e-3], 1e-3, 1_000_000),
        (
            "tracer3",
            vec![1.03e-01, 1.0e-03, 4.6e+03, 4.2e-01, 2.8e-03, 4.5e-01, 6.8],
            1e-3,
            1_000_000,
        ),
        ("two-ou", vec![3.9e-4, 1.1e-3, 4e-3, 5.5e-3], 1e-4, 200_000),
        (
            "tracer3",
            vec![1.1e-1, 2e-3, 11.0, 2.5e-3, 4.2e-3, 9.5e-1, 2.1],
            1e-4,
            200_000,
        ),
    ];
    for (name, p, dt, n) in cases {
        let m = by_name(name).unwrap();
        let sde = m.build(&p).unwrap();
        let fast = sde.expected_periodogram(m.observable(), dt, n, Window::Hann);
        let exact = sde
            .expected_periodogram(m.observable(), dt, n, Window::Hann)
            .without_shortcut();
        let t = n as f64 * dt;
        let k0 = shaker::langevin::HANN_EXACT_ORDINATES as usize;
        let mut worst: f64 = 0.0;
        // every ordinate just past the switch, then log-spaced ones to Nyquist
        let ks = (k0 + 1..k0 + 400).chain((0..200).map(|i| {
            ((k0 + 400) as f64 * ((n / 2) as f64 / (k0 + 400) as f64).powf(i as f64 / 199.0))
                as usize
        }));
        for k in ks {
            let f = k as f64 / t;
            let (a, b) = (fast.eval(f), exact.eval(f));
            worst = worst.max((a / b - 1.0).abs());
        }
        assert!(worst < 1e-3, "{name} {p:?}: shortcut off by {worst:e}");
        println!("{name} {p:?} dt {dt}: shortcut within {worst:.2e}");
        // and below the switch it is the exact expectation
        let f = 10.0 / t;
        assert_eq!(fast.eval(f), exact.eval(f));
    }
}

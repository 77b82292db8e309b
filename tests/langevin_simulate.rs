//! Exact simulation: reproducible bit for bit, and the simulated series reproduce the
//! stationary covariance and the MSD formula within their statistical errors.

use nalgebra::DMatrix;
use shaker::langevin::by_name;

const TRACER: [f64; 7] = [0.1, 1.0e-3, 2.0, 3.0e-3, 3e-3, 0.5, 3.0];

#[test]
fn simulation_is_reproducible_bit_for_bit() {
    let m = by_name("tracer3").unwrap();
    let sde = m.build(&TRACER).unwrap();
    let a = sde.simulate(1e-3, 10_000, 42).unwrap();
    let b = sde.simulate(1e-3, 10_000, 42).unwrap();
    let c = sde.simulate(1e-3, 10_000, 43).unwrap();
    assert_eq!(a.len(), 3);
    for k in 0..3 {
        assert!(a[k]
            .iter()
            .zip(&b[k])
            .all(|(x, y)| x.to_bits() == y.to_bits()));
        assert!(a[k].iter().zip(&c[k]).any(|(x, y)| x != y));
    }
    // the observed series (in chunks) is c . x of the whole simulation, bit for bit
    let n = 150_000; // more than one chunk
    let x = sde.simulate(1e-3, n, 42).unwrap();
    let y = sde.simulate_observed(m.observable(), 1e-3, n, 42).unwrap();
    let c = m.observable();
    assert_eq!(y.len(), n);
    for (i, yi) in y.iter().enumerate() {
        let want: f64 = c.iter().zip(&x).map(|(ck, xk)| ck * xk[i]).sum();
        assert_eq!(yi.to_bits(), want.to_bits(), "sample {i}");
    }
}

/// Sample covariance of each pair against Sigma, with Bartlett's error
/// `Var(c_ij) = (1/N) sum_m [C_ii(m) C_jj(m) + C_ij(m) C_ji(m)]` from the model itself.
#[test]
fn simulated_covariance_matches_lyapunov() {
    let m = by_name("tracer3").unwrap();
    let sde = m
        .build(&[0.1, 1.0e-3, 0.5, 3.0e-3, 3e-3, 0.5, 3.0])
        .unwrap();
    let (dt, n) = (1e-3, 400_000);
    let x = sde.simulate(dt, n, 7).unwrap();
    let sigma = sde.covariance().clone();
    let phi = sde.propagator(dt);
    let mut cm = sigma.clone();
    let mut var = DMatrix::<f64>::zeros(3, 3);
    for lag in 0..10_000 {
        let w = if lag == 0 { 1.0 } else { 2.0 };
        for i in 0..3 {
            for j in 0..3 {
                var[(i, j)] += w * (cm[(i, i)] * cm[(j, j)] + cm[(i, j)] * cm[(j, i)]) / n as f64;
            }
        }
        cm = &phi * cm;
    }
    for i in 0..3 {
        for j in 0..3 {
            let c: f64 = x[i].iter().zip(&x[j]).map(|(a, b)| a * b).sum::<f64>() / n as f64;
            let se = var[(i, j)].sqrt();
            assert!(
                (c - sigma[(i, j)]).abs() < 4.0 * se,
                "({i},{j}): sample {c} Sigma {} se {se}",
                sigma[(i, j)]
            );
            assert!(
                se < 0.1 * (sigma[(i, i)] * sigma[(j, j)]).sqrt(),
                "({i},{j}): the test has no power"
            );
        }
    }
}

/// Time-averaged MSD of the integrated observable (trapezoid rule, dt << tau) over 16 seeds
/// against the matrix formula `2 [t A^-1 - A^-2 (I - e^{-At})] Sigma`.
#[test]
fn simulated_msd_matches_formula() {
    let m = by_name("tracer3").unwrap();
    let p = [0.1, 1.0e-3, 2.0, 3.0e-3, 0.02, 0.5, 3.0];
    let sde = m.build(&p).unwrap();
    let (dt, n) = (1e-3, 200_000);
    let lags = [10usize, 100, 1000, 5000];
    let mut per_seed = vec![vec![]; lags.len()];
    for seed in 0..16 {
        let x = &sde.simulate(dt, n, 100 + seed).unwrap()[0];
        let mut theta = vec![0.0; n];
        for i in 1..n {
            theta[i] = theta[i - 1] + 0.5 * dt * (x[i] + x[i - 1]);
        }
        for (k, &l) in lags.iter().enumerate() {
            let s: f64 = (0..n - l).map(|i| (theta[i + l] - theta[i]).powi(2)).sum();
            per_seed[k].push(s / (n - l) as f64);
        }
    }
    for (k, &l) in lags.iter().enumerate() {
        let v = &per_seed[k];
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        let sem = sd / (v.len() as f64).sqrt();
        let msd = sde.msd(m.observable(), l as f64 * dt);
        assert!(
            (mean - msd).abs() < 4.0 * sem,
            "lag {l}: simulated {mean} +- {sem}, formula {msd}"
        );
        assert!(
            sem < 0.05 * msd,
            "lag {l}: the test has no power ({sem} vs {msd})"
        );
    }
}

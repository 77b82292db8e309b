//! Coverage study (expensive, ignored: `cargo test --release --test fit_coverage
//! coverage_table_one -- --ignored --nocapture`, a few minutes on 2 cores): 20 seeds per
//! Table I set, simulated exactly and fitted back (Whittle on the raw periodogram, sampled
//! spectrum). Per free parameter it prints truth, mean fit, scatter (sd over seeds), mean
//! reported stderr, their ratio, the largest |z| = |p - p_true| / stderr and the number of
//! seeds within 3 stderr; it asserts the ratio lies in [1/1.5, 1.5] and that at most one seed
//! of 20 falls beyond 3 stderr (the chance of two for a correct stderr is ~1e-3).
//!
//! The series are long enough for the asymptotic (Fisher) errors to hold: 10^7 samples at
//! 1 ms (10^4 s, 250 to 900 tau_2) for the tracer, 4 10^6 samples (4000 s = 800 tau_2) for
//! the collective model; at 10^6 tracer samples q_1 (~300% relative error) and tau_2, q_2
//! (~30%) are far from Gaussian.
//!
//! Reading of "tau_2 shortened" (collective model): Table I's tau_2 (1.1e3 to 3.9e3 s) cannot
//! be simulated many times over, so tau_2 -> 5 s KEEPING q_2 tau_2. The slow component enters
//! what is measured through q_2 tau_2: the zero-frequency level S(0) = sum_i q_i tau_i / pi of
//! Eq. 8b and the long-time diffusivity of Eq. 8a (MSD -> 2 sum_i q_i tau_i t), so keeping it
//! keeps the slow part's weight in the spectrum below 1/tau_2 and in the MSD. (q_2 is the
//! variance of Omega_2; q_2 tau_2 is its diffusivity.) Keeping q_2 as printed instead divides
//! that weight by tau_2 / 5 s (240 to 780): the slow pair is then buried under the fast
//! component (Fisher relative errors of tau_2 0.5-1.5 at 400 s) and no simulatable series
//! determines it.
//!
//! The tracer is fitted with q held at its value, as the paper holds q at the measured
//! variance: with all seven free, Eq. A7 has one exactly flat direction.

use rayon::prelude::*;
use shaker::fit::{fit, FitOptions, FitResult, SpectrumData};
use shaker::langevin::by_name;

const SEEDS: u64 = 20;

fn sd(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// One fit of the series of `seed`.
fn one(
    name: &str,
    truth: &[f64],
    dt: f64,
    n: usize,
    fixed: &[(&str, f64)],
    seed: u64,
) -> FitResult {
    let m = by_name(name).unwrap();
    let c = m.observable();
    let x = m.build(truth).unwrap().simulate(dt, n, seed).unwrap();
    let y: Vec<f64> = (0..n)
        .map(|i| c.iter().zip(&x).map(|(ck, xk)| ck * xk[i]).sum())
        .collect();
    drop(x);
    let opts = FitOptions {
        sampling: Some(dt),
        fixed: fixed.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        ..Default::default()
    };
    fit(m.as_ref(), &SpectrumData::periodogram(&y, dt), &opts).unwrap()
}

/// Returns the failures of the criteria for one case; its seeds are `seed0 .. seed0 + 20`
/// (each case its own seeds: with shared ones the slow OU of every collective case would be
/// the same path scaled, and the cases would not be independent checks).
fn study(
    label: &str,
    name: &str,
    truth: &[f64],
    (dt, n): (f64, usize),
    fixed: &[(&str, f64)],
    seed0: u64,
) -> Vec<String> {
    let t = std::time::Instant::now();
    let fits: Vec<FitResult> = (seed0..seed0 + SEEDS)
        .into_par_iter()
        .map(|s| one(name, truth, dt, n, fixed, s))
        .collect();
    println!(
        "\n{label}: {name}, {n} samples at dt = {dt} s, {SEEDS} seeds, fixed {fixed:?} ({:.0} s)",
        t.elapsed().as_secs_f64()
    );
    println!(
        "{:<6} {:>10} {:>10} {:>10} {:>10} {:>6} {:>6} {:>6}",
        "param", "true", "mean", "scatter", "stderr", "ratio", "max|z|", "in3se"
    );
    let mut fails = vec![];
    for (i, nm) in fits[0].names.iter().enumerate() {
        if fits[0].fixed[i] {
            continue;
        }
        let p: Vec<f64> = fits.iter().map(|r| r.params[i]).collect();
        let se: Vec<f64> = fits.iter().map(|r| r.stderr[i]).collect();
        let z: Vec<f64> = fits
            .iter()
            .map(|r| (r.params[i] - truth[i]) / r.stderr[i])
            .collect();
        let ratio = sd(&p) / mean(&se);
        let zmax = z.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let inside = z.iter().filter(|v| v.abs() < 3.0).count();
        println!(
            "{nm:<6} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>6.2} {:>6.2} {:>3}/{SEEDS}",
            truth[i],
            mean(&p),
            sd(&p),
            mean(&se),
            ratio,
            zmax,
            inside
        );
        if !(1.0 / 1.5..=1.5).contains(&ratio) {
            fails.push(format!("{label} {nm}: scatter / stderr = {ratio:.2}"));
        }
        if inside + 1 < SEEDS as usize {
            fails.push(format!(
                "{label} {nm}: only {inside}/{SEEDS} within 3 stderr"
            ));
        }
    }
    fails
}

#[test]
#[ignore]
fn coverage_table_one() {
    let mut fails = vec![];
    // Table I collective rows (tau1, q1, tau2, q2) as printed; tau2 -> 5 s keeping q2 tau2
    for (c, (g, p)) in [
        (30.6, [1.1e-2, 1.4e-3, 3.9e3, 9.9e-5]),
        (39.8, [1.2e-2, 2.0e-3, 1.2e3, 6.1e-6]),
        (59.8, [1.4e-2, 3.6e-3, 1.1e3, 5.4e-6]),
    ]
    .into_iter()
    .enumerate()
    {
        let q = [p[0], p[1], 5.0, p[3] * p[2] / 5.0];
        fails.extend(study(
            &format!("collective Gamma={g} (tau2 -> 5 s, q2 tau2 kept)"),
            "two-ou",
            &q,
            (1e-3, 4_000_000),
            &[],
            1000 + 100 * c as u64,
        ));
    }
    // Table I tracer rows (tau1, q1, tau2, q2, tau, q, alpha), q held
    for (c, (g, p)) in [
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
    ]
    .into_iter()
    .enumerate()
    {
        fails.extend(study(
            &format!("tracer Gamma={g}, q held"),
            "tracer3",
            &p,
            (1e-3, 10_000_000),
            &[("q", p[5])],
            2000 + 100 * c as u64,
        ));
    }
    assert!(
        fails.is_empty(),
        "coverage criteria failed:\n{}",
        fails.join("\n")
    );
}

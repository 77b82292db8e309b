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
use shaker::fit::{fit, Estimate, FitOptions, FitResult, Objective, SpectrumData};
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
    let y = m
        .build(truth)
        .unwrap()
        .simulate_observed(m.observable(), dt, n, seed)
        .unwrap();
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

/// Whether the truth lies within what a fit reports for parameter `i`: two standard errors
/// where the error is trustworthy, the 95 % profile interval, or the one-sided bounds of an
/// undetermined parameter.
fn covers(r: &FitResult, i: usize, truth: f64) -> bool {
    match &r.estimates[i] {
        Estimate::Stderr { stderr } => (r.params[i] - truth).abs() < 2.0 * stderr,
        Estimate::Interval { lo, hi } => *lo < truth && truth < *hi,
        Estimate::Undetermined { lower, upper, .. } => {
            lower.is_none_or(|b| truth > b) && upper.is_none_or(|b| truth < b)
        }
        Estimate::Fixed => true,
    }
}

/// One row per objective of the study of issue 17: per free parameter the truth, the mean
/// fit, its bias in units of the mean's standard error (scatter / sqrt(seeds)), the mean
/// trustworthy stderr and the coverage (truth within 2 stderr, the interval or the bounds),
/// the number of seeds reporting the parameter undetermined, and the slow f^-2 amplitude
/// q2/tau2 (mean / truth). Returns the failures of the criteria for `whittle`.
fn slow_study(
    label: &str,
    name: &str,
    truth: &[f64],
    fixed: &[(&str, f64)],
    seed0: u64,
    seeds: u64,
) -> Vec<String> {
    let (dt, n) = (1e-3, 1_000_000);
    let m = by_name(name).unwrap();
    let t = std::time::Instant::now();
    let runs: Vec<[FitResult; 3]> = (seed0..seed0 + seeds)
        .into_par_iter()
        .map(|s| {
            let y = m
                .build(truth)
                .unwrap()
                .simulate_observed(m.observable(), dt, n, s)
                .unwrap();
            let tapered = SpectrumData::periodogram(&y, dt);
            let raw = SpectrumData::raw_periodogram(&y, dt);
            let go = |data: &SpectrumData, objective| {
                let opts = FitOptions {
                    objective,
                    sampling: Some(dt),
                    fixed: fixed.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
                    ..Default::default()
                };
                fit(m.as_ref(), data, &opts).unwrap()
            };
            [
                go(&tapered, Objective::Whittle),
                go(&raw, Objective::Whittle),
                go(&raw, Objective::WhittlePlain),
            ]
        })
        .collect();
    println!(
        "\n{label}: {name}, {n} samples at dt = {dt} s (T = {} s), {seeds} seeds ({:.0} s)",
        n as f64 * dt,
        t.elapsed().as_secs_f64()
    );
    println!(
        "{:<14} {:<6} {:>10} {:>10} {:>8} {:>10} {:>7} {:>6}",
        "objective", "param", "true", "mean", "bias/se_m", "stderr", "covered", "undet"
    );
    let amp_true = truth[3] / truth[2];
    let mut fails = vec![];
    for (which, pick) in [
        ("whittle", 0usize),
        ("whittle-boxcar", 1usize),
        ("whittle-plain", 2usize),
    ] {
        let fits: Vec<&FitResult> = runs.iter().map(|r| &r[pick]).collect();
        for (i, nm) in fits[0].names.iter().enumerate() {
            if fits[0].fixed[i] {
                continue;
            }
            let p: Vec<f64> = fits.iter().map(|r| r.params[i]).collect();
            let se: Vec<f64> = fits
                .iter()
                .filter_map(|r| r.estimates[i].stderr())
                .collect();
            let cov = fits.iter().filter(|r| covers(r, i, truth[i])).count();
            let undet = fits
                .iter()
                .filter(|r| matches!(r.estimates[i], Estimate::Undetermined { .. }))
                .count();
            let bias_z = (mean(&p) - truth[i]) / (sd(&p) / (seeds as f64).sqrt());
            let mse = if se.is_empty() { f64::NAN } else { mean(&se) };
            println!(
                "{which:<14} {nm:<6} {:>10.3e} {:>10.3e} {:>8.2} {:>10.3e} {:>4}/{seeds} {:>6}",
                truth[i],
                mean(&p),
                bias_z,
                mse,
                cov,
                undet
            );
            if pick != 0 {
                continue;
            }
            let need = if nm == "tau2" { 0.9 } else { 0.85 };
            if (cov as f64) < need * seeds as f64 {
                fails.push(format!("{label} {nm}: covered in {cov}/{seeds}"));
            }
            if (nm == "tau1" || nm == "q1")
                && se.len() == fits.len()
                && (mean(&p) - truth[i]).abs() > mse
            {
                fails.push(format!(
                    "{label} {nm}: mean {:.4e} more than one stderr {mse:.2e} from {:.4e}",
                    mean(&p),
                    truth[i]
                ));
            }
        }
        let amp_of = |r: &FitResult| r.derived.iter().find(|d| d.name == "q2/tau2").cloned();
        let amp: Vec<f64> = fits
            .iter()
            .map(|r| amp_of(r).map_or(f64::NAN, |d| d.value))
            .collect();
        // the amplitude's reported (delta-method) error: its mean and the seeds it covers
        let amp_se: Vec<f64> = fits
            .iter()
            .filter_map(|r| amp_of(r).and_then(|d| d.stderr))
            .collect();
        let amp_cov = fits
            .iter()
            .filter(|r| {
                amp_of(r).is_some_and(|d| {
                    d.stderr
                        .is_some_and(|se| (d.value - amp_true).abs() < 2.0 * se)
                })
            })
            .count();
        let ratio = mean(&amp) / amp_true;
        println!(
            "{which:<14} q2/tau2 {amp_true:>10.3e} {:>10.3e}  mean / truth {ratio:.3} +- {:.3} \
             (sd {:.3}; reported stderr {:.3}, covers {amp_cov}/{seeds})",
            mean(&amp),
            sd(&amp) / amp_true / (seeds as f64).sqrt(),
            sd(&amp) / amp_true,
            mean(&amp_se) / amp_true
        );
        if pick == 0 && (ratio - 1.0).abs() > 0.1 {
            fails.push(format!("{label}: q2/tau2 mean / truth = {ratio:.3}"));
        }
    }
    fails
}

/// The acceptance study of issue 17 (expensive, ignored: `cargo test --release --test
/// fit_coverage slow_time_coverage -- --ignored --nocapture`; `SHAKER_SEEDS=N` sets the seeds
/// of every case, `SHAKER_CASES=0,1,2,3` picks cases): two-OU with Table I's fast pair
/// (tau1 = 1.2e-2 s, q1 = 2e-3 s^-2, Gamma = 39.8) and tau2 / T in {0.1, 1, 10} at 10^6
/// samples (T = 1000 s) and the slow f^-2 amplitude q2/tau2 = 5e-7 s^-3 (the slow part above
/// the fast one below 0.02 Hz, as in the paper's spectra; Table I's own 6.1e-6 / 1.2e3 s^-3
/// puts it above only at the lowest ordinate of a 1000 s record, where nothing about it is
/// determined); and the tracer row Gamma = 19.5 (exp., tau2 = 4.6e3 s = 4.6 T), q held. The
/// default (Hann-tapered debiased Whittle, asserted) beside the debiased Whittle of the boxcar
/// periodogram (0.3.0's default) and whittle-plain (printed: their bias on the same series).
///
/// Seeds: 60 for the two-OU cases, 20 for the tracer. The slow amplitude's per-seed scatter is
/// 0.35-0.45 of itself, so with 20 seeds the standard error of its mean (0.08-0.10) is as
/// large as the 10 % criterion and an unbiased estimator would fail it in one case of five;
/// with 60 it is 0.045.
///
/// Measured 2026-12-16 (shaker 0.4.0): tau1, q1 covered in 17-19/20, their means within
/// 0.3 stderr of the truth; tau2 covered or bounded in 20/20; q2/tau2 mean / truth
/// 1.02 +- 0.10, 0.99 +- 0.09 (20 seeds) and 1.08 +- 0.045 (60 seeds) at tau2 = 0.1, 1, 10 T,
/// its reported error matching its scatter (0.41 / 0.36 / 0.38 against 0.45 / 0.39 / 0.35) and
/// covering 18/20, 18/20, 58/60 -- against 0.96 / 1.54 / 1.46 (boxcar debiased; covers 42/60
/// at 10 T) and 1.06 / 1.92 / 1.96 (plain; 35/60). The tracer: tau1 19, tau2 18, tau 19,
/// alpha 20 of 20, q2/tau2 1.07 +- 0.09 (boxcar debiased 1.45, plain 1.99; alpha ran off to
/// ~1e12 in some seeds there). The price of the taper: the fast pair's errors are sqrt(35/18)
/// = 1.39 times the boxcar's (tests/fit_exact.rs), and at tau2 = 0.1 T the slow amplitude
/// scatters 0.45 against the boxcar's 0.27. About 6 min on 2 cores.
#[test]
#[ignore]
fn slow_time_coverage() {
    let given: Option<u64> = std::env::var("SHAKER_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok());
    let (seeds_ou, seeds) = (given.unwrap_or(3 * SEEDS), given.unwrap_or(SEEDS));
    // SHAKER_CASES=0,1,2,3 (default all): two-ou at tau2 = 0.1, 1, 10 T, the tracer row
    let cases: Vec<usize> = std::env::var("SHAKER_CASES")
        .ok()
        .map(|s| s.split(',').filter_map(|c| c.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![0, 1, 2, 3]);
    let amp = 5e-7;
    let mut fails = vec![];
    for (c, ratio) in [0.1, 1.0, 10.0].into_iter().enumerate() {
        if !cases.contains(&c) {
            continue;
        }
        let tau2 = ratio * 1000.0;
        fails.extend(slow_study(
            &format!("two-ou, tau2 = {ratio} T"),
            "two-ou",
            &[1.2e-2, 2e-3, tau2, amp * tau2],
            &[],
            5000 + 100 * c as u64,
            seeds_ou,
        ));
    }
    let p = [1.03e-01, 1.0e-03, 4.6e+03, 4.2e-01, 2.8e-03, 4.5e-01, 6.8];
    if cases.contains(&3) {
        fails.extend(slow_study(
            "tracer3 Gamma = 19.5 (exp.), q held",
            "tracer3",
            &p,
            &[("q", p[5])],
            6000,
            seeds,
        ));
    }
    assert!(
        fails.is_empty(),
        "coverage criteria failed:\n{}",
        fails.join("\n")
    );
}

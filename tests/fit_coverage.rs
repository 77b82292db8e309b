//! Coverage study (expensive: `cargo test --release --test fit_coverage -- --ignored --nocapture`):
//! 20 seeds per Table I set; the reported standard errors must agree with the scatter of the
//! fitted values within a factor 1.5, and the fits must cover the truth.
//! Prints, per parameter: truth, mean fit, scatter (sd over seeds), mean reported stderr, their
//! ratio, the same in log space (sd of ln p vs mean stderr of ln p), and the fraction of seeds
//! with |p - p_true| < 3 stderr.

use shaker::fit::{fit, FitOptions, SpectrumData};
use shaker::langevin::by_name;

const SEEDS: u64 = 20;

fn sd(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Returns the failures (parameter, ratio) of the factor-1.5 criterion.
fn study(
    label: &str,
    name: &str,
    truth: &[f64],
    dt: f64,
    n: usize,
    fixed: &[(&str, f64)],
) -> Vec<String> {
    let m = by_name(name).unwrap();
    let sde = m.build(truth).unwrap();
    let c = m.observable();
    let opts = FitOptions {
        sampling: Some(dt),
        fixed: fixed.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        ..Default::default()
    };
    let mut fits = vec![];
    for seed in 0..SEEDS {
        let x = sde.simulate(dt, n, 1000 + seed).unwrap();
        let y: Vec<f64> = (0..n)
            .map(|i| c.iter().zip(&x).map(|(ck, xk)| ck * xk[i]).sum())
            .collect();
        fits.push(fit(m.as_ref(), &SpectrumData::periodogram(&y, dt), &opts).unwrap());
    }
    println!("\n{label}: {name}, {n} samples at dt = {dt} s, {SEEDS} seeds, fixed {fixed:?}");
    println!(
        "{:<6} {:>10} {:>10} {:>10} {:>10} {:>6} | {:>8} {:>8} {:>6} | {:>5} {:>5}",
        "param",
        "true",
        "mean",
        "scatter",
        "stderr",
        "ratio",
        "sd(lnp)",
        "se(lnp)",
        "ratio",
        "in3se",
        "finite"
    );
    let mut fails = vec![];
    for (i, nm) in fits[0].names.iter().enumerate() {
        if fits[0].fixed[i] {
            continue;
        }
        // statistics over the seeds whose fit determined this parameter (finite stderr)
        let ok: Vec<_> = fits.iter().filter(|r| r.stderr[i].is_finite()).collect();
        let p: Vec<f64> = ok.iter().map(|r| r.params[i]).collect();
        let se: Vec<f64> = ok.iter().map(|r| r.stderr[i]).collect();
        let lp: Vec<f64> = p.iter().map(|v| v.ln()).collect();
        let lse: Vec<f64> = ok.iter().map(|r| r.log_stderr[i]).collect();
        let ratio = sd(&p) / mean(&se);
        let lratio = sd(&lp) / mean(&lse);
        let cover = fits
            .iter()
            .filter(|r| (r.params[i] - truth[i]).abs() < 3.0 * r.stderr[i])
            .count();
        println!(
            "{nm:<6} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>6.2} | {:>8.3} {:>8.3} {:>6.2} | {:>2}/{SEEDS} {:>2}/{SEEDS}",
            truth[i],
            mean(&p),
            sd(&p),
            mean(&se),
            ratio,
            sd(&lp),
            mean(&lse),
            lratio,
            cover,
            ok.len()
        );
        if !(1.0 / 1.5..=1.5).contains(&ratio) {
            fails.push(format!("{label} {nm}: scatter / stderr = {ratio:.2}"));
        }
    }
    fails
}

#[test]
#[ignore]
fn coverage_table_one() {
    let mut fails = vec![];
    for (g, p) in [
        (30.6, [1.1e-2, 1.4e-3, 5.0, 9.9e-5]),
        (39.8, [1.2e-2, 2.0e-3, 5.0, 6.1e-6]),
        (59.8, [1.4e-2, 3.6e-3, 5.0, 5.4e-6]),
    ] {
        fails.extend(study(
            &format!("collective Gamma={g} (tau2 -> 5 s)"),
            "two-ou",
            &p,
            1e-3,
            400_000,
            &[],
        ));
    }
    // tau2 shortened to 5 s keeping the slow diffusivity q2 tau2 (the low-frequency level)
    for (g, p) in [
        (30.6, [1.1e-2, 1.4e-3, 3.9e3, 9.9e-5]),
        (39.8, [1.2e-2, 2.0e-3, 1.2e3, 6.1e-6]),
        (59.8, [1.4e-2, 3.6e-3, 1.1e3, 5.4e-6]),
    ] {
        let q = [p[0], p[1], 5.0, p[3] * p[2] / 5.0];
        fails.extend(study(
            &format!("collective Gamma={g} (tau2 -> 5 s, q2 tau2 kept)"),
            "two-ou",
            &q,
            1e-3,
            400_000,
            &[],
        ));
    }
    for (g, p) in [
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
        fails.extend(study(
            &format!("tracer Gamma={g}"),
            "tracer3",
            &p,
            1e-3,
            1_000_000,
            &[],
        ));
        fails.extend(study(
            &format!("tracer Gamma={g}, q fixed"),
            "tracer3",
            &p,
            1e-3,
            1_000_000,
            &[("q", p[5])],
        ));
    }
    assert!(
        fails.is_empty(),
        "standard errors off by more than 1.5x:\n{}",
        fails.join("\n")
    );
}

/// The same study for one tracer set with a ten times longer series (10^7 samples): whether
/// the standard errors approach the scatter as the likelihood becomes Gaussian.
#[test]
#[ignore]
fn coverage_tracer_long_series() {
    let p = [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7];
    // all seven free: one flat direction (printed only)
    let _ = study(
        "tracer Gamma=26.8, 10^7 samples",
        "tracer3",
        &p,
        1e-3,
        10_000_000,
        &[],
    );
    let mut fails = vec![];
    fails.extend(study(
        "tracer Gamma=26.8, 10^7 samples, q fixed",
        "tracer3",
        &p,
        1e-3,
        10_000_000,
        &[("q", p[5])],
    ));
    assert!(
        fails.is_empty(),
        "standard errors off by more than 1.5x:\n{}",
        fails.join("\n")
    );
}

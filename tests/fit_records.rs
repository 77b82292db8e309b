//! What a point's fit stage records: which models fit which series, and that `fits.json`
//! never carries a standard error that is not trustworthy.

use shaker::config::Fit;
use shaker::fit::FitRecord;
use shaker::fit::{fit, Estimate, FitOptions, SpectrumData};
use shaker::langevin::by_name;
use shaker::workflow::stages::models_for;

#[path = "fixture/mod.rs"]
mod fixture;

#[test]
fn models_fit_the_series_they_describe() {
    let mut f = Fit {
        models: ["ou", "two-ou", "tracer3", "itinerant", "baldovin"]
            .map(String::from)
            .to_vec(),
        ..Default::default()
    };
    assert_eq!(models_for(&f, "omega"), ["ou", "two-ou"]);
    assert_eq!(models_for(&f, "omega_i"), ["ou", "two-ou"]);
    assert_eq!(
        models_for(&f, "blade"),
        ["tracer3", "itinerant", "baldovin"]
    );
    f.per_series
        .insert("blade".into(), vec!["ou".into(), "tracer3".into()]);
    assert_eq!(models_for(&f, "blade"), ["ou", "tracer3"]);
    assert_eq!(models_for(&f, "omega"), ["ou", "two-ou"]);
}

#[test]
fn records_carry_errors_only_where_trustworthy() {
    // slow time 20 T: tau2 is not determined, only q2 / tau2 is
    let (dt, n) = (1e-3, 200_000);
    let truth = [1.2e-2, 2e-3, 4000.0, 5e-7 * 4000.0];
    let m = by_name("two-ou").unwrap();
    let x = m.build(&truth).unwrap().simulate(dt, n, 3).unwrap();
    let y: Vec<f64> = x[0].iter().zip(&x[1]).map(|(a, b)| a + b).collect();
    let opts = FitOptions {
        sampling: Some(dt),
        ..Default::default()
    };
    let r = fit(m.as_ref(), &SpectrumData::periodogram(&y, dt), &opts).unwrap();
    let rec = FitRecord::of("omega", &r);
    let json = serde_json::to_string(&rec).unwrap();
    // fits.json reads back (floats to the last digit aside)
    let back: FitRecord = serde_json::from_str(&json).unwrap();
    assert_eq!(
        back.stderr.keys().collect::<Vec<_>>(),
        rec.stderr.keys().collect::<Vec<_>>()
    );
    for (k, e) in &rec.estimates {
        assert_eq!(
            std::mem::discriminant(e),
            std::mem::discriminant(&back.estimates[k])
        );
    }
    assert_eq!(back.warnings, rec.warnings);
    // tau2 = 4000 s > T / 3: never a curvature error, an interval or a bound instead
    assert_eq!(rec.stderr["tau2"], None, "{json}");
    assert!(
        !matches!(rec.estimates["tau2"], Estimate::Stderr { .. }),
        "{json}"
    );
    assert_eq!(rec.stderr["q2"], None, "{json}");
    // the fast pair is determined, with its error
    assert!(rec.stderr["tau1"].is_some() && rec.stderr["q1"].is_some());
    // whatever tau2's bound is, it holds here
    match &rec.estimates["tau2"] {
        Estimate::Interval { lo, hi } => assert!(*lo < truth[2] && truth[2] < *hi),
        Estimate::Undetermined { lower, upper, .. } => {
            assert!(lower.is_none_or(|b| b < truth[2]) && upper.is_none_or(|b| b > truth[2]))
        }
        e => panic!("{e:?}"),
    }
    // and the combination that is determined is there, with an error
    let amp = rec.derived.iter().find(|d| d.name == "q2/tau2").unwrap();
    let se = amp.stderr.expect("an error for q2/tau2");
    assert!(
        (amp.value - 5e-7).abs() < 3.0 * se,
        "q2/tau2 = {:e} +- {se:e}",
        amp.value
    );
    assert!(rec.warnings.iter().any(|w| w.contains("tau2")), "{json}");
}

/// A Gaussian series gets no warning; the same series with rare spikes (the paper's Omega when
/// a grain passes near the axis) is flagged, with its kurtosis.
#[test]
fn far_from_gaussian_series_are_flagged() {
    let mut y = fixture::ou_record();
    let k = shaker::series::kurtosis(&y);
    assert!((k - 3.0).abs() < 0.2, "OU kurtosis {k}");
    assert_eq!(shaker::fit::non_gaussian_warning(k), None);
    fixture::add_spikes(&mut y);
    let k = shaker::series::kurtosis(&y);
    assert!(k > shaker::fit::NON_GAUSSIAN_KURTOSIS, "spiky kurtosis {k}");
    let w = shaker::fit::non_gaussian_warning(k).unwrap();
    assert!(
        w.contains(&format!("kurtosis {k:.0}")) && w.contains("lower bounds"),
        "{w}"
    );
}

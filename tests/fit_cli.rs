//! `shaker simulate` and `shaker fit` end to end: the simulated file's layout and provenance,
//! the fit's JSON and its /fits group, and clear errors for bad arguments.

#[path = "fixture/mod.rs"]
mod fixture;

fn shaker(args: &[&str]) -> std::process::Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .expect("run shaker")
}

/// `shaker simulate two-ou` of the Table I set at Gamma = 30.6 with tau2 = 5 s, 300 s at
/// dt = 1e-3 s, seed 17, into `path`.
fn simulate_two_ou(path: &str) -> std::process::Output {
    shaker(&[
        "simulate",
        "two-ou",
        "--param",
        "tau1=0.011",
        "--param",
        "q1=1.4e-3",
        "--param",
        "tau2=5",
        "--param",
        "q2=9.9e-5",
        "--dt",
        "1e-3",
        "--duration",
        "300",
        "--seed",
        "17",
        "-o",
        path,
    ])
}

#[test]
fn simulate_then_fit() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("sim.h5");
    let fs = f.to_str().unwrap();
    let out = simulate_two_ou(fs);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = shaker::store::read_series(&f, "omega").unwrap();
    assert_eq!(s.values.len(), 300_000);
    assert_eq!(s.meta.dt, 1e-3);
    let o1 = shaker::store::read_series(&f, "Omega_1").unwrap();
    let o2 = shaker::store::read_series(&f, "Omega_2").unwrap();
    for i in [0, 1234, 299_999] {
        assert!((s.values[i] - o1.values[i] - o2.values[i]).abs() < 1e-15);
    }
    // the same seed gives the same file contents
    let g = dir.path().join("again.h5");
    let out = simulate_two_ou(g.to_str().unwrap());
    assert!(out.status.success());
    assert_eq!(
        shaker::store::read_series(&g, "omega").unwrap().values,
        s.values
    );

    let out = shaker(&[
        "fit",
        fs,
        "--model",
        "two-ou",
        "--json",
        "--exclude",
        "90:110",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for (name, truth) in [
        ("tau1", 0.011),
        ("q1", 1.4e-3),
        ("tau2", 5.0),
        ("q2", 9.9e-5),
    ] {
        let p = j["params"][name].as_f64().unwrap();
        let se = j["stderr"][name].as_f64().unwrap();
        assert!(
            (p - truth).abs() < 3.0 * se,
            "{name}: {p} +- {se}, true {truth}"
        );
    }
    for key in ["objective", "aic", "bic"] {
        assert!(j[key].as_f64().unwrap().is_finite(), "{key}");
    }
    let h = hdf5::File::open(&f).unwrap();
    let g = h.group("fits/omega/two-ou").unwrap();
    assert_eq!(
        g.dataset("params")
            .unwrap()
            .read_raw::<f64>()
            .unwrap()
            .len(),
        4
    );
    assert_eq!(
        g.dataset("covariance")
            .unwrap()
            .read_raw::<f64>()
            .unwrap()
            .len(),
        16
    );
    assert_eq!(
        g.dataset("frequency_range")
            .unwrap()
            .read_raw::<f64>()
            .unwrap()
            .len(),
        2
    );
    assert_eq!(
        shaker::store::read_attr_str(&g, "excluded")
            .unwrap()
            .unwrap(),
        "90:110"
    );
    let prov = shaker::store::Provenance::read(&h).unwrap();
    assert_eq!(
        prov.seed, 17,
        "the simulation's provenance survives the fit"
    );
    assert_eq!(prov.engine, "langevin");

    // the table form, with a fixed parameter
    let out = shaker(&[
        "fit",
        fs,
        "--model",
        "two-ou",
        "--fix",
        "q1=1.4e-3",
        "--fmin",
        "0.01",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let t = String::from_utf8_lossy(&out.stdout);
    assert!(
        t.contains("tau1") && t.contains("fixed") && t.contains("AIC"),
        "{t}"
    );
}

#[test]
fn bad_arguments_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.h5");
    let fs = f.to_str().unwrap();
    let err = |args: &[&str]| {
        let o = shaker(args);
        assert!(!o.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    let e = err(&[
        "simulate",
        "tracer3",
        "--param",
        "tau1=0.1",
        "--dt",
        "1e-3",
        "--duration",
        "1",
        "-o",
        fs,
    ]);
    assert!(e.contains("alpha") && e.contains("q2"), "{e}");
    let e = err(&[
        "simulate",
        "nope",
        "--dt",
        "1e-3",
        "--duration",
        "1",
        "-o",
        fs,
    ]);
    assert!(e.contains("ou, two-ou, tracer3"), "{e}");
    let e = err(&[
        "simulate",
        "ou",
        "--param",
        "tau=x",
        "--param",
        "q=1",
        "--dt",
        "1e-3",
        "--duration",
        "1",
        "-o",
        fs,
    ]);
    assert!(e.contains("tau=x"), "{e}");
    let e = err(&[
        "simulate",
        "tracer3",
        "--param",
        "tau1=0.1",
        "--param",
        "q1=1e-3",
        "--param",
        "tau2=10",
        "--param",
        "q2=1e-3",
        "--param",
        "tau=3e-3",
        "--param",
        "q=0.5",
        "--param",
        "alpha=-50",
        "--dt",
        "1e-3",
        "--duration",
        "1",
        "-o",
        fs,
    ]);
    assert!(e.contains("unstable"), "{e}");
    assert!(!f.exists(), "no file is left behind by a failed run");
    let ok = shaker(&[
        "simulate",
        "ou",
        "--param",
        "tau=0.01",
        "--param",
        "q=1",
        "--dt",
        "1e-3",
        "--duration",
        "2",
        "-o",
        fs,
    ]);
    assert!(ok.status.success());
    // `--fix q=var` holds q at the measured variance of the series
    let o = shaker(&["fit", fs, "--model", "ou", "--fix", "q=var", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let y = shaker::store::read_series(&f, "omega").unwrap().values;
    let m = y.iter().sum::<f64>() / y.len() as f64;
    let var = y.iter().map(|v| (v - m).powi(2)).sum::<f64>() / y.len() as f64;
    assert!((j["params"]["q"].as_f64().unwrap() - var).abs() < 1e-12 * var);
    assert_eq!(j["fixed"][0], "q");
    let e = err(&["fit", fs, "--model", "ou", "--series", "theta"]);
    assert!(
        e.contains("x.h5") && e.contains("/series/theta") && e.contains("omega"),
        "{e}"
    );
    let e = err(&["fit", fs, "--model", "ou", "--exclude", "5"]);
    assert!(e.contains("LO:HI"), "{e}");
    let e = err(&["fit", fs, "--model", "ou", "--fix", "alpha=1"]);
    assert!(e.contains("tau q"), "{e}");
}

/// A spiky series (an OU record with rare large kicks, as the paper's Omega when a grain passes
/// near the axis): `shaker fit` warns, as the fit stage does, and prints no `+-`, only
/// lower bounds of the errors.
#[test]
fn fit_of_a_far_from_gaussian_series_prints_lower_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("spiky.h5");
    let mut y = fixture::ou_record();
    fixture::add_spikes(&mut y);
    {
        let h = hdf5::File::create(&f).unwrap();
        shaker::store::Provenance::now().write(&h).unwrap();
        let meta = shaker::store::SeriesMeta {
            dt: 1e-3,
            ..Default::default()
        };
        shaker::store::write_series(&h, "omega", &y, &meta).unwrap();
    }
    let out = shaker(&["fit", f.to_str().unwrap(), "--model", "ou"]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains(shaker::fit::NON_GAUSSIAN) && stderr.contains("lower bounds"),
        "{stderr}"
    );
    assert!(!stdout.contains("+-"), "{stdout}");
    assert!(
        stdout.contains("s.e. >=") || stdout.contains("too narrow"),
        "{stdout}"
    );
}

//! `[[data]]` in a workflow: an h5py-written HDF5 series and a CSV encoder angle (wrapped,
//! with a time column and a comment) of the same simulated OU process are imported, analysed
//! and fitted like sweep points and give the same parameters; a table's errors name file,
//! line and column; the data file's content is part of its targets' stamps;
//! `shaker series FILE.csv` gives the series the workflow imports.

use shaker::fit::PointFits;
use shaker::store::read_series;
use std::path::Path;

fn shaker(args: &[&str]) -> std::process::Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .expect("run shaker")
}

fn ok(o: std::process::Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// sim.h5 (an OU of tau = 0.05 s, q = 2 s^-2 at dt = 1 ms) rewritten by h5py as
/// data/blade.h5 (/series/blade, attr dt only) and as data/encoder.csv (t, angle wrapped to
/// (-pi, pi], the trapezoid integral of omega).
fn write_data(dir: &Path) {
    let sim = dir.join("sim.h5");
    ok(shaker(&[
        "simulate",
        "ou",
        "--param",
        "tau=0.05",
        "--param",
        "q=2",
        "--dt",
        "1e-3",
        "--duration",
        "200",
        "--seed",
        "3",
        "-o",
        sim.to_str().unwrap(),
    ]));
    std::fs::create_dir_all(dir.join("data")).unwrap();
    let py = r##"
import sys, h5py, numpy as np
d = sys.argv[1]
with h5py.File(d + "/sim.h5", "r") as f:
    w = f["series/omega"][...]
    dt = float(f["series/omega"].attrs["dt"])
with h5py.File(d + "/data/blade.h5", "w") as g:
    g.create_group("series").create_dataset("blade", data=w).attrs["dt"] = dt
theta = np.concatenate([[0.0], np.cumsum(0.5 * dt * (w[1:] + w[:-1]))])
wrapped = np.angle(np.exp(1j * theta))
t = 5.0 + dt * np.arange(len(w))
with open(d + "/data/encoder.csv", "w") as f:
    f.write("# encoder of the blade, angle in rad\nt,angle\n")
    for a, b in zip(t, wrapped):
        f.write("%.12f,%.17g\n" % (a, b))
"##;
    let o = shaker::spawn::command("python3")
        .args(["-c", py, dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn workflow(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"))
        .unwrap()
        .replace("workspace = \"../runs/ci\"", "workspace = \"ws\"")
        .replace(
            "models = [\"ou\", \"two-ou\"]",
            // the data sets are an OU process recorded as the blade's series: fit it an OU
            // (the blade's default models are the tracer's)
            "models = [\"ou\"]\nper_series = { blade = [\"ou\"] }\nfmax = 20.0",
        )
        .replace("nperseg = 128", "nperseg = 4096")
        + r#"
[[data]]
name = "exp-h5"
path = "data/blade.h5"
series = "blade"
gamma = 39.8

[[data]]
name = "exp-csv"
path = "data/encoder.csv"
series = "blade"
gamma = 39.8
"#;
    let wf = dir.join("wf.toml");
    std::fs::write(&wf, text).unwrap();
    wf
}

fn ou_fit(dir: &Path, id: &str) -> (f64, f64, f64, f64) {
    let fits: PointFits = serde_json::from_str(
        &std::fs::read_to_string(dir.join("ws/points").join(id).join("fits.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(fits.gamma, 39.8);
    let f = fits
        .fits
        .iter()
        .find(|f| f.model == "ou" && f.series == "blade")
        .expect("an ou fit of the blade series");
    (
        f.params["tau"],
        f.params["q"],
        f.stderr["tau"].unwrap(),
        f.stderr["q"].unwrap(),
    )
}

#[test]
fn h5py_file_and_csv_encoder_angle_give_the_same_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    write_data(dir);
    let wf = workflow(dir);
    let wfs = wf.to_str().unwrap();
    ok(shaker(&["make", wfs, "exp-h5", "exp-csv"]));
    let (ta, qa, sta, sqa) = ou_fit(dir, "exp-h5");
    let (tb, qb, _, _) = ou_fit(dir, "exp-csv");
    // the truth within 4 standard errors
    assert!((ta - 0.05).abs() < 4.0 * sta, "tau {ta} +- {sta}");
    assert!((qa - 2.0).abs() < 4.0 * sqa, "q {qa} +- {sqa}");
    // the differentiated angle is the series up to the central difference's cos^2(pi f dt)
    // (1 - cos^2 < 0.4 % below the fitted band's 20 Hz): within 1 % and a quarter of a
    // standard error
    assert!(
        (ta - tb).abs() < (0.25 * sta).min(0.01 * ta),
        "tau {ta} vs {tb} (stderr {sta})"
    );
    assert!(
        (qa - qb).abs() < (0.25 * sqa).min(0.01 * qa),
        "q {qa} vs {qb} (stderr {sqa})"
    );
    let csv_series = read_series(&dir.join("ws/points/exp-csv/run/series.h5"), "blade").unwrap();
    assert!((csv_series.meta.dt - 1e-3).abs() < 1e-12);
    assert!((csv_series.meta.t0 - 5.0).abs() < 1e-9);

    // nothing to do again; a changed byte of the CSV reruns its targets only
    let dry = ok(shaker(&["make", wfs, "exp-h5", "exp-csv", "-n"]));
    assert!(!dry.contains("exp-csv") && !dry.contains("exp-h5"), "{dry}");
    let csv = dir.join("data/encoder.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    std::fs::write(&csv, text.replacen("# encoder", "# Encoder", 1)).unwrap();
    let dry = ok(shaker(&["make", wfs, "exp-h5", "exp-csv", "-n"]));
    assert!(dry.contains("exp-csv") && dry.contains("file"), "{dry}");
    assert!(!dry.contains("exp-h5"), "{dry}");

    // the same reader as a command
    let h5 = dir.join("enc.h5");
    ok(shaker(&[
        "series",
        csv.to_str().unwrap(),
        "--name",
        "blade",
        "-o",
        h5.to_str().unwrap(),
    ]));
    assert_eq!(read_series(&h5, "blade").unwrap().values, csv_series.values);
}

#[test]
fn table_errors_name_file_line_and_column() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("bad.csv");
    let h5 = tmp.path().join("bad.h5");
    let run = |text: &str, extra: &[&str]| {
        std::fs::write(&f, text).unwrap();
        let mut args = vec!["series", f.to_str().unwrap(), "-o", h5.to_str().unwrap()];
        args.extend(extra);
        let o = shaker(&args);
        assert!(!o.status.success());
        assert!(!h5.exists(), "no output file after an error");
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = run("# c\nt,omega\n0,1\n0.1,x2\n", &[]);
    assert!(e.contains("bad.csv:4:5: column `omega`: `x2`"), "{e}");
    let e = run("t,omega\n0,1\n0.1,2,3\n", &[]);
    assert!(e.contains("bad.csv:3:1: 3 fields"), "{e}");
    let e = run("t,omega\n0,1\n0.1,2\n0.3,2\n", &[]);
    assert!(e.contains("not evenly spaced"), "{e}");
    let e = run("0.5\n0.7\n", &["--columns", "omega"]);
    assert!(e.contains("give the sampling step dt"), "{e}");
    let e = run("t,speed\n0,1\n1,2\n", &[]);
    assert!(e.contains("exactly one of `angle`"), "{e}");
}

#[test]
fn data_entries_are_validated_with_their_line() {
    let tmp = tempfile::tempdir().unwrap();
    let wf = workflow(tmp.path());
    let text = std::fs::read_to_string(&wf).unwrap();
    // a valid workflow's check lists its data sets beside the points
    let o = shaker(&["config", "check", wf.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}");
    for name in ["exp-h5", "exp-csv"] {
        let line = out
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("data {name} ")))
            .unwrap_or_else(|| panic!("{name} not listed:\n{out}"));
        assert!(line.contains("blade at Gamma = 39.8"), "{line}");
    }
    let bad = text.replace("gamma = 39.8\n\n[[data]]", "gamma = -1\n\n[[data]]");
    let line = bad.lines().position(|l| l == "gamma = -1").unwrap() + 1;
    std::fs::write(&wf, &bad).unwrap();
    let o = shaker(&["config", "check", wf.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        e.contains(&format!("wf.toml:{line}:1: field `data[0].gamma`")),
        "{e}"
    );
    let bad = text.replace("name = \"exp-csv\"", "name = \"exp-h5\"");
    std::fs::write(&wf, &bad).unwrap();
    let e = String::from_utf8_lossy(&shaker(&["config", "check", wf.to_str().unwrap()]).stderr)
        .into_owned();
    assert!(e.contains("listed twice"), "{e}");
}

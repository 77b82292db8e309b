//! The paper's figures and Table I from a workflow with the blade off and on at two Gamma
//! values (tiny native runs) and one `[[data]]` set (a CSV encoder angle of a tracer3
//! simulation): every figure is written as a valid PNG and SVG with its data in STEM.json, the
//! blade-on and blade-off points are separate series, and the data behind the figures equals
//! the tables (summary.json's Table I, the points' fits.json) and the model curves.

use shaker::fit::Estimate;
use shaker::fit::PointFits;
use std::path::Path;

fn shaker(args: &[&str]) -> std::process::Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .expect("run shaker")
}

fn ok(o: std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn setup(dir: &Path) -> std::path::PathBuf {
    let sim = dir.join("sim.h5");
    ok(shaker(&[
        "simulate",
        "tracer3",
        "--param",
        "tau1=0.111",
        "--param",
        "q1=2e-3",
        "--param",
        "tau2=11",
        "--param",
        "q2=2.5e-3",
        "--param",
        "tau=4.2e-3",
        "--param",
        "q=0.95",
        "--param",
        "alpha=2.1",
        "--dt",
        "1e-3",
        "--duration",
        "20",
        "--seed",
        "5",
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
th = np.concatenate([[0.0], np.cumsum(0.5 * dt * (w[1:] + w[:-1]))])
with open(d + "/data/enc.csv", "w") as f:
    f.write("# encoder\nt,angle\n")
    for i, a in enumerate(np.angle(np.exp(1j * th))):
        f.write("%.9f,%.17g\n" % (i * dt, a))
"##;
    let o = shaker::spawn::command("python3")
        .args(["-c", py, dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"))
        .unwrap()
        .replace("workspace = \"../runs/ci\"", "workspace = \"ws\"")
        .replace("gamma = [20.0, 40.0]", "gamma = [19.5, 39.8]")
        .replace(
            "models = [\"ou\", \"two-ou\"]",
            "models = [\"two-ou\", \"tracer3\", \"itinerant\", \"baldovin\"]",
        )
        .replace(
            "series = [\"omega\", \"omega_i\"]",
            "series = [\"omega\", \"blade\"]",
        )
        + r#"
[system.blade]
length = 0.02
thickness = 0.004
height = 0.01
inertia = 2e-8
clearance = 0.006

[sweep]
axes = { "system.blade.enabled" = [false, true] }

[[data]]
name = "exp-39.8"
path = "data/enc.csv"
series = "blade"
gamma = 39.8
"#;
    let wf = dir.join("wf.toml");
    std::fs::write(&wf, text).unwrap();
    wf
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())),
    )
    .unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

/// Equal up to serde_json's float parsing (not exactly round-trip without its feature).
fn same(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-14 * a.abs().max(b.abs())
}

fn curve<'a>(fig: &'a serde_json::Value, label: &str) -> &'a serde_json::Value {
    fig["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["label"] == label)
        .unwrap_or_else(|| panic!("no curve `{label}` in {}", fig["title"]))
}

/// Where parameter `p` of fit `r` (group `group`, at `gamma`) is in a Fig. 7/8 sidecar: a
/// value (with its error or interval) in the "(this run)" curve, returned; a one-sided bound
/// as a triangle; nothing when it has none (checked, `None` returned).
fn drawn(
    fig: &serde_json::Value,
    group: &str,
    gamma: f64,
    r: &shaker::fit::FitRecord,
    p: &str,
) -> Option<f64> {
    let at = |label: String| -> Option<f64> {
        let c = fig["curves"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["label"] == label.as_str())?;
        let k = floats(&c["x"]).iter().position(|x| *x == gamma)?;
        Some(floats(&c["y"])[k])
    };
    let value = at(format!("{group} (this run)"));
    match &r.estimates[p] {
        Estimate::Undetermined { lower, upper, .. } => {
            assert_eq!(value, None, "{group} {p} at {gamma}: undetermined, drawn");
            for (what, b) in [("lower", lower), ("upper", upper)] {
                assert_eq!(
                    at(format!("{group}: undetermined, 95 % {what} bound")),
                    *b,
                    "{group} {p} at {gamma}: {what} bound"
                );
            }
            None
        }
        _ => {
            let y = value.unwrap_or_else(|| panic!("{group} {p} at {gamma}: not drawn"));
            assert!(same(y, r.params[p]), "{group} {p}: {y} vs {}", r.params[p]);
            Some(y)
        }
    }
}

#[test]
fn every_paper_figure_and_table_one() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let wf = setup(dir);
    ok(shaker(&["make", wf.to_str().unwrap(), "-j", "2"]));
    let rep = dir.join("ws/report");
    let figs = rep.join("figures");
    let on = ["gamma-19.5_enabled-true", "gamma-39.8_enabled-true"];
    let mut stems: Vec<String> = [
        "fig1b_blade.enabled_true",
        "fig1b_data",
        "fig2_5_exp-39.8",
        "fig3_blade.enabled_false",
        "fig3_blade.enabled_true",
        "fig4_blade.enabled_false",
        "fig4_blade.enabled_true",
        "fig6_tracer3_shapes",
        "fig7_tau1",
        "fig7_q1",
        "fig7_tau2",
        "fig7_q2",
        "fig8_tau",
        "fig8_q",
        "fig8_alpha",
        "fig8_tau1",
        "fig8_q1",
        "fig8_q_vs_var",
    ]
    .map(String::from)
    .to_vec();
    stems.extend(on.iter().map(|p| format!("fig2_5_{p}")));
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    for s in &stems {
        let png =
            std::fs::read(figs.join(format!("{s}.png"))).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{s}");
        let svg = std::fs::read_to_string(figs.join(format!("{s}.svg"))).unwrap();
        let fig = json(&figs.join(format!("{s}.json")));
        assert!(
            svg.contains("<svg") && svg.contains(fig["xlabel"].as_str().unwrap()),
            "{s}"
        );
        assert!(md.contains(&format!("figures/{s}.png")), "{s} in report.md");
    }
    // the run's own Table I names each row by Gamma and group: blade off and on at one Gamma
    // are two rows that must not read alike
    let cases: Vec<&str> = md
        .lines()
        .filter(|l| l.contains("(this run") && l.starts_with("| Gamma="))
        .map(|l| l.split(" | ").next().unwrap())
        .collect();
    for g in [19.5, 39.8] {
        for blade in [false, true] {
            let case = format!("| Gamma={g} omega (this run, blade.enabled={blade})");
            assert_eq!(cases.iter().filter(|&&c| c == case).count(), 1, "{case}");
        }
    }
    let summary = json(&rep.join("summary.json"));
    assert_eq!(
        summary["paper_figures"].as_array().unwrap().len(),
        stems.len()
    );
    let fits = |id: &str| -> PointFits {
        serde_json::from_str(
            &std::fs::read_to_string(dir.join("ws/points").join(id).join("fits.json")).unwrap(),
        )
        .unwrap()
    };
    // the data set is listed like a point, with its fits
    let points = summary["points"].as_array().unwrap();
    let exp = points
        .iter()
        .find(|p| p["fits"]["point"] == "exp-39.8")
        .unwrap();
    assert_eq!(exp["data_set"], true);
    assert_eq!(exp["group"], "data");
    let listed: PointFits = serde_json::from_value(exp["fits"].clone()).unwrap();
    let want = fits("exp-39.8");
    assert_eq!(listed.point, want.point);
    assert_eq!(listed.fits.len(), want.fits.len());
    for (a, b) in listed.fits.iter().zip(&want.fits) {
        assert_eq!((&a.series, &a.model), (&b.series, &b.model));
        for (k, v) in &b.params {
            assert!(same(a.params[k], *v), "{k}");
        }
        assert_eq!(a.stderr.len(), b.stderr.len());
    }

    // Fig. 7: blade off and on are separate series, their values those of Table I and fits.json
    let table = summary["table_one"].as_array().unwrap();
    let cell = |case: &str, gamma: f64, param: &str, point: &str| -> f64 {
        table
            .iter()
            .find(|r| {
                r["case"] == case
                    && r["gamma"] == gamma
                    && r["param"] == param
                    && r["point"] == point
            })
            .unwrap_or_else(|| panic!("no Table I row {case} {gamma} {param} {point}"))["value"]
            .as_f64()
            .unwrap()
    };
    for p in ["tau1", "q1", "tau2", "q2"] {
        let fig = json(&figs.join(format!("fig7_{p}.json")));
        for (group, case, blade) in [
            ("blade.enabled=false", "coll. var. sim.", "false"),
            ("blade.enabled=true", "coll. var. sim. with blade", "true"),
        ] {
            for g in [19.5, 39.8] {
                let id = format!("gamma-{g}_enabled-{blade}");
                let f = fits(&id);
                let r = f
                    .fits
                    .iter()
                    .find(|r| r.series == "omega" && r.model == "two-ou")
                    .unwrap();
                if let Some(y) = drawn(&fig, group, g, r, p) {
                    if (case, g) != ("coll. var. sim. with blade", 39.8) {
                        assert!(same(cell(case, g, p, &id), y), "{case} {p} {id}");
                    }
                }
            }
        }
        let paper = curve(&fig, "paper: coll. var. sim.");
        assert_eq!(floats(&paper["x"]), vec![19.5, 30.6, 39.8, 59.8]);
    }
    // Fig. 8: the data set's tracer3 parameters are Table I's tracer exp. row
    for p in ["tau", "q", "alpha", "tau1", "q1"] {
        let fig = json(&figs.join(format!("fig8_{p}.json")));
        let tracer = |id: &str| {
            fits(id)
                .fits
                .into_iter()
                .find(|r| r.series == "blade" && r.model == "tracer3")
                .unwrap()
        };
        if let Some(y) = drawn(&fig, "data", 39.8, &tracer("exp-39.8"), p) {
            assert!(same(y, cell("tracer exp.", 39.8, p, "exp-39.8")), "{p}");
        }
        if let Some(y) = drawn(&fig, "blade.enabled=true", 19.5, &tracer(on[0]), p) {
            assert!(same(y, cell("tracer sim.", 19.5, p, on[0])), "{p}");
        }
    }
    // Figs. 2/5: the tracer3 curve is the fitted model's sampled spectrum
    let fig = json(&figs.join("fig2_5_exp-39.8.json"));
    let c = curve(&fig, "tracer3 fit");
    let r = fits("exp-39.8");
    let r = r
        .fits
        .iter()
        .find(|r| r.series == "blade" && r.model == "tracer3")
        .unwrap();
    let m = shaker::langevin::by_name("tracer3").unwrap();
    let p = shaker::report::ordered_params(m.as_ref(), r).unwrap();
    let f = floats(&c["x"]);
    let want = shaker::report::figures::model::spectrum(m.as_ref(), &p, &f, Some(1e-3)).unwrap();
    // (parameters and grid went through JSON: 1e-9)
    for (y, w) in floats(&c["y"]).iter().zip(&want) {
        assert!(((y - w) / w).abs() < 1e-9, "{y} vs {w}");
    }
    assert_eq!(want.len(), f.len());
    // Fig. 6: the Table I row's curve is Eq. A7
    let fig = json(&figs.join("fig6_tracer3_shapes.json"));
    let c = &fig["curves"][0];
    let base = [1.11e-1, 2.0e-3, 1.1e1, 2.5e-3, 4.2e-3, 9.5e-1, 2.1];
    for (x, y) in floats(&c["x"]).iter().zip(floats(&c["y"])) {
        let a7 = m.closed_spectrum(&base, *x).unwrap();
        assert!(((y - a7) / a7).abs() < 1e-10, "{x}: {y} vs {a7}");
    }
    // Markdown tables: as many cells in every row as in the header
    for block in md.split("\n\n") {
        let rows: Vec<&str> = block.lines().filter(|l| l.starts_with('|')).collect();
        let cells = |l: &str| l.replace("\\|", "").matches('|').count();
        if let Some(h) = rows.first() {
            assert!(rows.iter().all(|r| cells(r) == cells(h)), "{block}");
        }
    }
}

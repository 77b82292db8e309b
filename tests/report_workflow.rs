//! `shaker make` on the CI workflow (2 points, native DEM, ~10 s), then the report: figures
//! (PNG and SVG), the self-contained HTML, the Markdown twin and summary.json, checked against
//! the points' fits.json and the series' provenance.

use shaker::fit::PointFits;
use std::path::{Path, PathBuf};

fn shaker(args: &[&str]) -> std::process::Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .expect("run shaker")
}

#[path = "fixture/mod.rs"]
mod fixture;

/// The CI workflow copied into a temporary directory (its workspace is `../runs/ci`).
fn workflow(tmp: &Path) -> PathBuf {
    fixture::ci_workflow_copy(tmp)
}

#[test]
fn make_writes_report_with_figures_fits_and_provenance() {
    let tmp = tempfile::tempdir().unwrap();
    let wf = workflow(tmp.path());
    let out = shaker(&["make", wf.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ws = tmp.path().join("runs/ci");
    let rep = ws.join("report");
    let html = std::fs::read_to_string(rep.join("report.html")).unwrap();
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rep.join("summary.json")).unwrap()).unwrap();
    assert!(rep.join("summary.md").is_file());
    // Self-contained: every image is a data URI, nothing is fetched.
    let imgs = html.matches("<img ").count();
    assert_eq!(imgs, html.matches("src=\"data:image/png;base64,").count());
    // 2 points x 2 series x (PSD, MSD) + 2 series x (timescales, amplitudes), and the paper's
    // figures without a blade: Figs. 3, 4, 6 and the four of Fig. 7.
    assert_eq!(summary["paper_figures"].as_array().unwrap().len(), 7);
    assert_eq!(imgs, 12 + 7, "figures in the HTML");
    for p in ["gamma-20", "gamma-40"] {
        for s in ["omega", "omega_i"] {
            for k in ["psd", "msd"] {
                let stem = rep.join("figures").join(format!("{p}_{s}_{k}"));
                let png = std::fs::read(stem.with_extension("png")).unwrap();
                assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", stem.display());
                let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
                let xlabel = if k == "psd" { "f [Hz]" } else { "t [s]" };
                assert!(
                    svg.contains(xlabel),
                    "{}: axis label {xlabel}",
                    stem.display()
                );
                assert!(md.contains(&format!("figures/{p}_{s}_{k}.png")));
            }
        }
    }
    // Provenance: the workflow hash and each run's seed and engine version from series.h5.
    let hash = summary["workflow_hash"].as_str().unwrap();
    assert_eq!(hash.len(), 64);
    assert!(html.contains(hash) && md.contains(hash));
    for (k, p) in summary["points"].as_array().unwrap().iter().enumerate() {
        let id = p["fits"]["point"].as_str().unwrap();
        let fits: PointFits = serde_json::from_str(
            &std::fs::read_to_string(ws.join("points").join(id).join("fits.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(
            p["provenance"]["seed"].as_u64().unwrap(),
            fits.seed,
            "seed of {id}"
        );
        assert_eq!(
            p["provenance"]["engine_version"].as_str().unwrap(),
            format!("shaker-dem {}", shaker::dem::VERSION)
        );
        assert!(md.contains(&fits.seed.to_string()));
        // Points sorted by Gamma; the two-OU tau1 in the Table-I-like rows is the fitted one.
        assert_eq!(fits.gamma, [20.0, 40.0][k]);
        let r = fits
            .fits
            .iter()
            .find(|r| r.series == "omega" && r.model == "two-ou")
            .unwrap();
        assert!(
            md.contains(&format!("{:.3e}", r.params["tau1"])),
            "tau1 of {id} in the table"
        );
        // Run length: 0.05 s at 1e-4 s.
        let (n, t) = (
            p["run_lengths"]["omega"][0].as_u64().unwrap(),
            p["run_lengths"]["omega"][1].as_f64().unwrap(),
        );
        assert_eq!(n, 500);
        assert!((t - 0.05).abs() < 1e-12);
    }
    // The paper's Table I collective rows are beside this run's.
    assert!(md.contains("Gamma=30.6 coll. var. sim. | 1.100e-2 | 1.400e-3 | 3.900e3 | 9.900e-5"));
}

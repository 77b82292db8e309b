//! `shaker report --validate` on the CI workflow: native DEM and stock LAMMPS (`lmp`, Debian
//! `lammps`) run the same 150-grain bed for 0.07 s (~10 s); it passes as configured and fails
//! (non-zero exit) when a disagreement is injected: the stock wall modulus E instead of the
//! E / (1 + nu) workaround (PITFALLS item 1), i.e. LAMMPS walls (1 + nu) times too stiff.

use std::path::Path;
use std::process::Command;

fn validate(tmp: &Path, inject: bool) -> (bool, String, serde_json::Value) {
    let dir = tmp.join("workflows");
    std::fs::create_dir_all(&dir).unwrap();
    let wf = dir.join("ci.toml");
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"),
        &wf,
    )
    .unwrap();
    let mut args = vec!["report", "--validate", wf.to_str().unwrap()];
    if inject {
        args.push("--inject-wall-modulus");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_shaker"))
        .args(&args)
        .output()
        .expect("run shaker");
    let json =
        std::fs::read_to_string(tmp.join("runs/ci/validate/validate.json")).expect("validate.json");
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
        serde_json::from_str(&json).unwrap(),
    )
}

fn check<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no check {name}"))
}

#[test]
fn validate_passes_and_catches_the_unpatched_wall_modulus() {
    let tmp = tempfile::tempdir().unwrap();
    let (ok, log, v) = validate(tmp.path(), false);
    assert!(ok, "{log}");
    for name in [
        "deck/wfloor/wall-modulus",
        "bulk/omega/variance",
        "bulk/omega/psd-ratio-low",
        "audit/lammps/angmom/granular",
        "audit/native/wall/static-overlap",
    ] {
        assert_eq!(check(&v, name)["pass"], true, "{name}\n{log}");
    }
    let tmp2 = tempfile::tempdir().unwrap();
    let (ok, log, v) = validate(tmp2.path(), true);
    assert!(!ok, "injected disagreement not caught:\n{log}");
    assert!(log.contains("validation failed"), "{log}");
    for wall in ["wfloor", "wside"] {
        let c = check(&v, &format!("deck/{wall}/wall-modulus"));
        assert_eq!(c["pass"], false);
        let ratio = c["measured"].as_f64().unwrap() / c["expected"].as_f64().unwrap();
        assert!(
            (ratio - 1.3).abs() < 1e-9,
            "walls 1 + nu stiffer, got {ratio}"
        );
    }
}

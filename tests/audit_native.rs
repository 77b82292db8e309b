//! The audit of the native DEM (crate::dem), in-process: every check passes.

use shaker::audit::{self, Target, Workdir};

#[test]
fn native_dem_passes_every_check() {
    let dir = Workdir::new(None).unwrap();
    let c = audit::run(&Target::Native, &dir.path).expect("native audit");
    let names: Vec<&str> = c.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "angmom/native",
            "wall/static-overlap",
            "restitution/native-hertz-tsuji",
            "wall/torque-lever-arm",
            "wall/moving-floor"
        ]
    );
    for x in &c {
        assert!(x.pass, "{x:?}");
    }
    assert!(c[0].measured < 1e-10, "{:?}", c[0]);
}

#[test]
fn cli_json_lists_name_measured_expected_pass() {
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["engine", "audit", "--engine", "native", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let list = v.as_array().expect("a list of checks");
    assert_eq!(list.len(), 5);
    for c in list {
        assert!(c["name"].is_string());
        assert!(c["measured"].is_f64() && c["expected"].is_f64());
        assert_eq!(c["pass"], serde_json::Value::Bool(true), "{c}");
    }
}

#[test]
fn cli_rejects_an_unknown_engine_path() {
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["engine", "audit", "--engine", "/nonexistent/lmp_x"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent/lmp_x"), "{err}");
}

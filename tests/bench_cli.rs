//! `shaker bench dem --json`: one object per case, whose median native rate lies within the
//! range of its repeats, with the machine's steal time over the case.

#[test]
fn the_median_native_rate_lies_within_the_range_of_the_repeats() {
    let cache = tempfile::tempdir().unwrap();
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["bench", "dem", "--json", "--no-lammps", "--n-grains", "500"])
        .args(["--cores", "1", "--repeat", "3", "--steps", "100", "--cache"])
        .arg(cache.path())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let cases: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(cases.len(), 1, "{text}");
    let c = &cases[0];
    let median = c["native_steps_per_s"].as_f64().unwrap();
    let range: Vec<f64> = c["native_steps_per_s_range"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(
        range.len() == 2 && range[0] > 0.0 && range[0] <= median && median <= range[1],
        "{c}"
    );
    // the particle rate is the median's
    let n = c["n_grains"].as_f64().unwrap();
    let per_particle = c["native_particle_steps_per_s"].as_f64().unwrap();
    assert!(
        (per_particle - median * n).abs() <= 1e-9 * per_particle,
        "{c}"
    );
    // the steal time is a share of the machine's CPU time (where Linux reports it)
    if std::path::Path::new("/proc/stat").is_file() {
        let st = c["steal_percent"].as_f64().expect("steal_percent");
        assert!((0.0..=100.0).contains(&st), "{c}");
    }
}

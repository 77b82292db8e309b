//! `omega_ring`: Omega over the grains whose distance from the axis lies in [r_min, r_max]
//! (mean over the grains in the ring at each sample, `series::omega_ring`). The native
//! sampler's on-the-fly series equals the same mean computed here, independently, from the
//! run's text dump, and `shaker series --ring` on that dump; the ring [0, R] is Omega itself;
//! the ring is validated with file:line errors (and allowed for every engine: the LAMMPS and
//! LIGGGHTS decks compute it too, tests/lammps_run.rs, tests/liggghts_run.rs); a workflow
//! without it keeps its hashes.

use shaker::config::{self, LoadedWorkflow};
use shaker::dump;
use shaker::engine::Engine;
use shaker::store::{read_series, Series};
use shaker::workflow::{Stage, Workspace};
use std::path::Path;

const TIMESTEP: f64 = 1e-6;
const RING: [f64; 2] = [0.004, 0.011];

fn ci_text() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml")).unwrap()
}

fn load(dir: &Path, text: &str) -> LoadedWorkflow {
    let path = dir.join("wf.toml");
    std::fs::write(&path, text).unwrap();
    config::parse(&path, text.to_string()).unwrap_or_else(|e| panic!("{e}"))
}

/// The error a workflow text is refused with, at parsing or at its points.
fn refused(dir: &Path, text: &str) -> config::ConfigError {
    let path = dir.join("wf.toml");
    std::fs::write(&path, text).unwrap();
    match config::parse(&path, text.to_string()) {
        Err(e) => e,
        Ok(w) => w.points().expect_err("the workflow should be refused"),
    }
}

fn with_ring(text: &str, ring: &str) -> String {
    text.replace(
        "tau_f = [0.005]",
        &format!("tau_f = [0.005]\nomega_ring = {ring}"),
    )
}

/// Value of a series at `step`, if sampled there.
fn at_step(s: &Series, step: u64) -> Option<f64> {
    let k = (step as f64 * TIMESTEP - s.meta.t0) / s.meta.dt;
    let kr = k.round();
    ((k - kr).abs() < 1e-6 && kr >= 0.0)
        .then(|| s.values.get(kr as usize).copied())
        .flatten()
}

#[test]
fn native_ring_series_equals_the_dump_and_the_cli() {
    let tmp = tempfile::tempdir().unwrap();
    let text = with_ring(
        &ci_text().replace("run_time = 0.05", "run_time = 0.005\ndump_interval = 5e-4"),
        "[0.004, 0.011]",
    );
    let w = load(tmp.path(), &text);
    let p = w.points().unwrap_or_else(|e| panic!("{e}"))[0].clone();
    let dir = tmp.path().join("native");
    let out = shaker::engine::native::Native::default()
        .run(&w, &p, &dir, &Default::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let ring = read_series(&out.series_file, "omega_ring").unwrap();
    let omega = read_series(&out.series_file, "omega").unwrap();
    assert_eq!(ring.values.len(), omega.values.len());
    assert_eq!(ring.meta.units, "rad/s");
    let dump_path = dir.join(shaker::engine::native::DUMP_FILE);
    let snaps = dump::read_file(&dump_path, None).into_result().unwrap();
    let mut compared = 0;
    for s in &snaps {
        let (x, y, vx, vy) = (
            s.column("x").unwrap(),
            s.column("y").unwrap(),
            s.column("vx").unwrap(),
            s.column("vy").unwrap(),
        );
        // the mean of (x v_y - y v_x) / r^2 over the grains with r_min <= r <= r_max now
        let inside: Vec<f64> = (0..x.len())
            .filter(|&i| {
                let r = x[i].hypot(y[i]);
                (RING[0]..=RING[1]).contains(&r)
            })
            .map(|i| (x[i] * vy[i] - y[i] * vx[i]) / (x[i] * x[i] + y[i] * y[i]))
            .collect();
        let Some(v) = at_step(&ring, s.timestep) else {
            continue;
        };
        assert!(!inside.is_empty() && inside.len() < x.len());
        let want = inside.iter().sum::<f64>() / inside.len() as f64;
        // the text dump holds 10 significant digits
        assert!(
            (v - want).abs() <= 1e-6 * want.abs().max(1e-3),
            "step {}: on the fly {v} vs dump {want}",
            s.timestep
        );
        compared += 1;
    }
    assert!(compared >= 9, "{compared} snapshots compared");

    // shaker series --ring on the same dump; the ring [0, R] of the container is Omega
    let h5 = tmp.path().join("dump.h5");
    let cli = |ring: &str, out: &Path| {
        let o = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
            .args([
                "series",
                dump_path.to_str().unwrap(),
                "--dt",
                "1e-6",
                "--ring",
                ring,
            ])
            .arg("-o")
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    cli("0.004:0.011", &h5);
    let from_dump = read_series(&h5, "omega_ring").unwrap();
    assert_eq!(from_dump.values.len(), snaps.len());
    for (s, v) in snaps.iter().zip(&from_dump.values) {
        if let Some(w) = at_step(&ring, s.timestep) {
            assert!((v - w).abs() <= 1e-6 * w.abs().max(1e-3), "{v} vs {w}");
        }
    }
    let whole = tmp.path().join("whole.h5");
    cli("0:0.015", &whole);
    assert_eq!(
        read_series(&whole, "omega_ring").unwrap().values,
        read_series(&whole, "omega").unwrap().values
    );
}

#[test]
fn ring_is_validated_with_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("[0.005, 0.02]", "outside the container"),
        ("[0.01, 0.005]", "0 <= r_min < r_max"),
        ("[-0.001, 0.005]", "0 <= r_min < r_max"),
    ];
    for (ring, why) in cases {
        let text = with_ring(&ci_text(), ring);
        let line = text
            .lines()
            .position(|l| l.starts_with("omega_ring"))
            .unwrap()
            + 1;
        let e = refused(tmp.path(), &text);
        assert_eq!(e.line, line, "{e}");
        assert!(e.to_string().contains(why), "{ring}: {e}");
        assert!(e.to_string().contains("analysis.omega_ring"), "{e}");
    }
    let text = ci_text().replace(
        "series = [\"omega\", \"omega_i\"]",
        "series = [\"omega\", \"omega_ring\"]",
    );
    let e = refused(tmp.path(), &text);
    assert!(
        e.to_string().contains("needs `[analysis] omega_ring"),
        "{e}"
    );
    // every engine computes it on the fly (tests/lammps_run.rs, tests/liggghts_run.rs)
    let text = with_ring(&ci_text(), "[0.004, 0.011]")
        .replace("engine = \"native\"", "engine = \"lammps\"");
    load(tmp.path(), &text)
        .points()
        .unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn the_ring_enters_the_run_hash_only_when_set() {
    let tmp = tempfile::tempdir().unwrap();
    let json = serde_json::to_string(&shaker::config::Analysis::default()).unwrap();
    assert!(!json.contains("omega_ring"), "{json}");
    let open = |text: &str| {
        let path = tmp.path().join("wf.toml");
        std::fs::write(&path, text).unwrap();
        Workspace::open(&path).unwrap()
    };
    let mut plain = open(&ci_text());
    let p = plain.points[0].clone();
    let base = plain.inputs(&p, Stage::Run);
    assert!(!base.contains_key("omega_ring"));
    let mut ringed = open(&with_ring(&ci_text(), "[0.004, 0.011]"));
    let q = ringed.points[0].clone();
    let with = ringed.inputs(&q, Stage::Run);
    assert!(with.contains_key("omega_ring"));
    let mut rest = with.clone();
    rest.remove("omega_ring");
    assert_eq!(rest, base, "only the ring differs");
}

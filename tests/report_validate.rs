//! `shaker report --validate` on the CI workflow (150 grains, Gamma = 20, validation runs of
//! 0.8 s of shaking with the first 0.3 s dropped, 20 blocks of whole drive periods, Z = 4):
//! - native DEM and LIGGGHTS agree in every bulk statistic and their contact-level audits pass;
//!   a physics fault injected into LIGGGHTS (its contacts restitute 0.928 instead of 0.9, what
//!   LAMMPS's `damping tsuji` does when given e unconverted, PITFALLS item 4) makes the run exit
//!   non-zero, naming the failing bulk statistics (kinetic energy, bed height);
//! - the LAMMPS deck's wall modulus and LAMMPS's contact audit pass, and the stock wall modulus
//!   E instead of the E / (1 + nu) workaround (PITFALLS item 1) is caught by the deck check;
//! - LAMMPS and the native DEM, started from the same state (the native insertion), agree in
//!   every bulk statistic.

use std::path::Path;

#[path = "fixture/mod.rs"]
mod fixture;

fn validate(tmp: &Path, extra: &[&str]) -> (bool, String, serde_json::Value) {
    let wf = fixture::ci_workflow_copy(tmp);
    let mut args = vec!["report", "--validate", wf.to_str().unwrap()];
    args.extend(extra);
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(&args)
        .output()
        .expect("run shaker");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let json = std::fs::read_to_string(tmp.join("runs/ci/validate/validate.json"))
        .unwrap_or_else(|e| panic!("validate.json: {e}\n{log}"));
    (
        out.status.success(),
        log,
        serde_json::from_str(&json).unwrap(),
    )
}

/// The bulk runs' length and dropped warm-up. The CI bed compacts for ~0.3 s after its
/// settling (0.1 s means of a 3.2 s run: bed height 7.1 -> 6.7 mm, KE 6.1e-4 -> 5.6e-4 J), and
/// a drift inside the statistics makes the tested block errors (report::validate::BatchMean)
/// grow x1.6-1.7 over longer blocks. With the default 0.4 s and 0.1 s the injected restitution
/// below sits at 0.9 of the KE band and 0.5 of the height band; with these it is caught at 2.4
/// and 2.2 band widths (the same series' prefixes, re-blocked).
const STATIONARY: [&str; 4] = ["--run-time", "0.8", "--warmup", "0.3"];

fn check<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap_or_else(|| panic!("no check {name}"))
}

fn names_with(v: &serde_json::Value, prefix: &str) -> Vec<String> {
    v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| c["name"].as_str())
        .filter(|n| n.starts_with(prefix))
        .map(String::from)
        .collect()
}

#[test]
fn liggghts_agrees_with_native_and_an_injected_restitution_is_caught_in_bulk() {
    let tmp = tempfile::tempdir().unwrap();
    let (ok, log, v) = validate(tmp.path(), &[&["--skip-lammps"][..], &STATIONARY].concat());
    assert!(ok, "{log}");
    // self-describing: the runs' engines, versions, seeds and lengths
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for r in runs {
        assert_eq!(r["run_time"], 0.8);
        assert_eq!(r["samples"], 8000, "{r}");
        assert!(r["seed"].as_u64().unwrap() > 0 && !r["version"].as_str().unwrap().is_empty());
    }
    assert_eq!(runs[0]["seed"], runs[1]["seed"]);
    assert_eq!(v["blocking"]["skip"], 3000);
    assert_eq!(v["blocking"]["block"], 250);
    let md = std::fs::read_to_string(tmp.path().join("runs/ci/validate/validate.md")).unwrap();
    assert!(
        md.contains(v["workflow_hash"].as_str().unwrap())
            && md.contains("liggghts: walls are STL meshes")
    );
    let bulk = names_with(&v, "bulk/liggghts/");
    assert_eq!(bulk.len(), 10, "{bulk:?}");
    for name in [
        "bulk/liggghts/omega/variance",
        "bulk/liggghts/omega/psd-ratio-low",
        "bulk/liggghts/omega/psd-ratio-high",
        "bulk/liggghts/omega_i/variance",
        "bulk/liggghts/ke/mean",
        "bulk/liggghts/bed_height/mean",
        "audit/liggghts/restitution/hertz-liggghts",
        "audit/native/restitution/native-hertz-tsuji",
    ] {
        assert_eq!(check(&v, name)["pass"], true, "{name}\n{log}");
    }
    // the tolerance comes from the statistical errors: a few per cent of the KE, not more
    let ke = check(&v, "bulk/liggghts/ke/mean");
    assert!(ke["tolerance"].as_f64().unwrap() < 0.1 * 6e-4, "{ke}");

    let tmp2 = tempfile::tempdir().unwrap();
    let fault = [
        "--skip-lammps",
        "--skip-audit",
        "--inject-restitution",
        "liggghts",
    ];
    let (ok, log, v) = validate(tmp2.path(), &[&fault[..], &STATIONARY].concat());
    assert!(!ok, "injected restitution not caught:\n{log}");
    assert!(log.contains("validation failed"), "{log}");
    for name in ["bulk/liggghts/ke/mean", "bulk/liggghts/bed_height/mean"] {
        let c = check(&v, name);
        assert_eq!(c["pass"], false, "{name}\n{log}");
        // less dissipation: a hotter, taller bed than the native one
        assert!(c["measured"].as_f64().unwrap() > 0.0, "{c}");
        assert!(log.contains(name), "the failure names {name}:\n{log}");
    }
    assert!(v["runs"][1]["changes"].to_string().contains("INJECTED"));
}

#[test]
fn lammps_deck_and_contacts_pass_and_the_unpatched_wall_modulus_is_caught() {
    // a short run: the deck check and the contact audit do not need the bulk statistics' length
    let short = ["--skip-liggghts", "--run-time", "0.06", "--warmup", "0.02"];
    let tmp = tempfile::tempdir().unwrap();
    let (_, log, v) = validate(tmp.path(), &short);
    for name in [
        "deck/wfloor/wall-modulus",
        "deck/wside/wall-modulus",
        "audit/lammps/angmom/granular",
        "audit/lammps/restitution/granular-hertz-tsuji",
        "audit/native/wall/static-overlap",
    ] {
        assert_eq!(check(&v, name)["pass"], true, "{name}\n{log}");
    }
    for c in v["checks"].as_array().unwrap() {
        let n = c["name"].as_str().unwrap();
        assert!(
            n.starts_with("bulk/lammps/") || c["pass"] == true,
            "{n}\n{log}"
        );
    }
    let tmp2 = tempfile::tempdir().unwrap();
    let mut args = short.to_vec();
    args.extend(["--skip-audit", "--inject-wall-modulus"]);
    let (ok, log, v) = validate(tmp2.path(), &args);
    assert!(!ok, "injected disagreement not caught:\n{log}");
    assert!(
        log.contains("validation failed") && log.contains("deck/wfloor/wall-modulus"),
        "{log}"
    );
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

#[test]
fn lammps_bulk_statistics_agree_with_native() {
    // every engine starts from the native engine's insertion; the LAMMPS deck continues its
    // settling run into the shaking run without a second setup (which left the bed 40 % colder)
    let tmp = tempfile::tempdir().unwrap();
    let bulk = ["--skip-liggghts", "--skip-audit"];
    let (ok, log, v) = validate(tmp.path(), &[&bulk[..], &STATIONARY].concat());
    assert!(ok, "{log}");
    assert_eq!(names_with(&v, "bulk/lammps/").len(), 10, "{log}");
    let init = v["initial_state"].as_str().unwrap();
    assert!(init.contains("native engine's insertion"), "{init}");
    let data = tmp.path().join("runs/ci/validate/initial_state.data");
    let deck = tmp.path().join("runs/ci/validate/lammps/initial.data");
    assert_eq!(
        std::fs::read(&data).unwrap(),
        std::fs::read(&deck).unwrap(),
        "LAMMPS reads the very state the native engine starts from"
    );
    // the tolerance of the kinetic energy is a few per cent of it
    let ke = check(&v, "bulk/lammps/ke/mean");
    assert!(ke["tolerance"].as_f64().unwrap() < 0.1 * 6e-4, "{ke}");
    // LAMMPS's contacts restituting 0.928 instead of 0.9 (damping tsuji given e unconverted):
    // a hotter, taller bed, caught in bulk from the same initial state
    let tmp2 = tempfile::tempdir().unwrap();
    let fault = [&bulk[..], &["--inject-restitution", "lammps"], &STATIONARY].concat();
    let (ok, log, v) = validate(tmp2.path(), &fault);
    assert!(!ok, "injected restitution not caught:\n{log}");
    for name in ["bulk/lammps/ke/mean", "bulk/lammps/bed_height/mean"] {
        let c = check(&v, name);
        assert_eq!(c["pass"], false, "{name}\n{log}");
        assert!(c["measured"].as_f64().unwrap() > 0.0, "{c}");
    }
}

#[test]
fn native_container_frame_kick_is_minus_a_omega_as_in_the_decks() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml")).unwrap();
    for (frame, kicked) in [("container", true), ("lab", false)] {
        let t = text.replace("frame = \"container\"", &format!("frame = \"{frame}\""));
        let w = shaker::config::parse(Path::new("ci.toml"), t).unwrap();
        let p = w.points().unwrap().remove(0);
        let params = shaker::engine::native::dem_params(&p).unwrap();
        let st = shaker::engine::native::initial_state(&p, &params).unwrap();
        let mut sim = shaker::dem::Simulation::new(params, st.clone(), 0.0).unwrap();
        shaker::engine::native::container_kick(&mut sim);
        let d = p.derived();
        let dv = if kicked {
            -d.amplitude * d.omega_drive
        } else {
            0.0
        };
        // -A w = -Gamma g / w: 0.156 m/s for Gamma = 20 at 200 Hz
        assert!(!kicked || (dv + p.gamma * 9.81 / d.omega_drive).abs() < 1e-3 * dv.abs());
        for (a, b) in sim.state.v.iter().zip(&st.v) {
            assert_eq!([a[0], a[1]], [b[0], b[1]]);
            assert!(
                (a[2] - b[2] - dv).abs() <= 1e-15,
                "{frame}: {} {}",
                a[2],
                b[2]
            );
        }
    }
}

/// `--resume` never throws a native checkpoint away: with an option that changes the run (the
/// wall lever), the earlier run's checkpoint cannot be continued, and the validation stops
/// before anything is removed, saying why; without `--resume` it starts over.
#[test]
fn resume_refuses_to_discard_a_native_checkpoint_it_cannot_continue() {
    let tmp = tempfile::tempdir().unwrap();
    let wf = fixture::ci_workflow_copy(tmp.path());
    let text = std::fs::read_to_string(&wf).unwrap();
    assert!(text.contains("run_time = 0.05\n"));
    std::fs::write(
        &wf,
        text.replace(
            "run_time = 0.05\n",
            "run_time = 0.05\nrestart_interval = 0.1\n",
        ),
    )
    .unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "report",
            "--validate",
            wf.to_str().unwrap(),
            "--skip-lammps",
            "--skip-liggghts",
            "--skip-audit",
            "--run-time",
            "0.4",
            "--warmup",
            "0.1",
        ];
        args.extend(extra);
        let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
            .args(&args)
            .output()
            .expect("run shaker");
        let log = String::from_utf8_lossy(&out.stdout).to_string()
            + &String::from_utf8_lossy(&out.stderr);
        (out.status.success(), log)
    };
    let (ok, log) = run(&[]);
    assert!(ok, "{log}");
    let ck = tmp.path().join("runs/ci/validate/native/checkpoint.dem");
    let before = std::fs::read(&ck).unwrap_or_else(|e| panic!("{}: {e}\n{log}", ck.display()));
    let (ok, log) = run(&["--resume", "--native-wall-lever", "0"]);
    assert!(
        !ok && log.contains("cannot continue") && log.contains("nothing was removed"),
        "{log}"
    );
    assert_eq!(
        std::fs::read(&ck).unwrap(),
        before,
        "the checkpoint was touched"
    );
    // the same options continue it
    let (ok, log) = run(&["--resume"]);
    let md = std::fs::read_to_string(tmp.path().join("runs/ci/validate/validate.md")).unwrap();
    assert!(ok && md.contains("resumed: continues"), "{log}\n{md}");
    let (ok, log) = run(&["--native-wall-lever", "0"]);
    assert!(ok, "{log}");
    assert_ne!(std::fs::read(&ck).unwrap(), before);
}

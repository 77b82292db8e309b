//! `shaker make` end to end on the native engine: nothing reruns twice, an edit reruns exactly
//! what depends on it, a kill -9 mid-run resumes to the same outputs, -k keeps going.

use shaker::store;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A tiny bed: 30 grains, 12 ms shaken, series every 0.1 ms.
fn workflow(dir: &Path, gammas: &str, run_extra: &str, tail: &str) -> PathBuf {
    let path = dir.join("wf.toml");
    let text = format!(
        "[workflow]\nname = \"t\"\nworkspace = \"ws\"\n\
         [system.container]\nradius = 0.012\nheight = 0.05\ncone_apex_height = 0.002\ncap_radius = 0.003\n\
         [drive]\ngamma = [{gammas}]\n\
         [run]\nn_grains = 30\nsettle_time = 0.004\nrun_time = 0.012\noutput_interval = 1e-4\nseed = 11\n{run_extra}\n\
         [analysis]\nseries = [\"omega\", \"omega_i\"]\nnperseg = 32\nlog_bins = 8\ntau_f = [0.001]\n\
         [fit]\nmodels = [\"ou\"]\n{tail}\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// `shaker CMD [FLAGS...] WORKFLOW [TARGETS...]`: flags start with `-`, the rest are targets.
/// `shaker make WF run` in the background (to be stopped or killed mid-run).
fn spawn_make_run(wf: &Path) -> std::process::Child {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .arg("make")
        .arg(wf)
        .arg("run")
        .spawn()
        .unwrap()
}

fn shaker(args: &[&str], wf: &Path) -> Output {
    let (flags, targets): (Vec<&str>, Vec<&str>) =
        args[1..].iter().partition(|a| a.starts_with('-'));
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .arg(args[0])
        .args(flags)
        .arg(wf)
        .args(targets)
        .output()
        .unwrap()
}

fn ok(out: Output) -> String {
    let s =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{s}");
    s
}

/// `wf` with `run.run_time = t` instead of [`workflow`]'s 0.012 s.
fn with_run_time(wf: PathBuf, t: &str) -> PathBuf {
    let text = std::fs::read_to_string(&wf).unwrap();
    let (a, rest) = text.split_once("run_time = ").unwrap();
    let (_, b) = rest.split_once('\n').unwrap();
    std::fs::write(&wf, format!("{a}run_time = {t}\n{b}")).unwrap();
    wf
}

/// A temporary directory with two empty subdirectories `a` and `b` (two workspaces to compare).
fn two_dirs(a: &str, b: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join(a), dir.path().join(b));
    std::fs::create_dir_all(&a).unwrap();
    std::fs::create_dir_all(&b).unwrap();
    (dir, a, b)
}

fn omega(ws: &Path, id: &str) -> Vec<f64> {
    store::read_series(&ws.join("points").join(id).join("run/series.h5"), "omega")
        .unwrap()
        .values
}

#[test]
fn make_twice_runs_nothing_and_edits_rerun_exactly_their_targets() {
    let dir = tempfile::tempdir().unwrap();
    let wf = workflow(dir.path(), "20.0, 40.0", "", "");
    let first = ok(shaker(&["make", "run"], &wf));
    assert!(first.contains("ran 4 target(s), 0 failed"), "{first}");
    let second = ok(shaker(&["make", "run"], &wf));
    assert!(second.contains("nothing to do"), "{second}");
    let before = omega(&dir.path().join("ws"), "gamma-20");
    // one Gamma edited: only that point runs
    let wf = workflow(dir.path(), "20.0, 45.0", "", "");
    let dry = ok(shaker(&["make", "-n", "run"], &wf));
    assert_eq!(
        dry.lines().filter(|l| l.starts_with("would run")).count(),
        2,
        "{dry}"
    );
    assert!(
        dry.contains("would run gamma-45 deck: never built"),
        "{dry}"
    );
    assert!(dry.contains("would run gamma-45 run: never built"), "{dry}");
    ok(shaker(&["make", "run"], &wf));
    assert_eq!(
        omega(&dir.path().join("ws"), "gamma-20"),
        before,
        "untouched point kept its output"
    );
    // the status table shows both points done up to run
    let st = ok(shaker(&["status"], &wf));
    assert!(
        st.lines()
            .any(|l| l.starts_with("gamma-45") && l.contains("done         done")),
        "{st}"
    );
}

#[test]
fn kill_minus_9_during_a_run_resumes_to_identical_outputs() {
    let extra = "restart_interval = 0.002";
    let (_dir, reference, killed) = two_dirs("ref", "killed");
    // long enough (100k steps) to be killed mid-run, after the first checkpoints
    let lengthen = |wf: PathBuf| with_run_time(wf, "0.1");
    let wf_ref = lengthen(workflow(&reference, "30.0", extra, ""));
    ok(shaker(&["make", "run"], &wf_ref));
    let wf = lengthen(workflow(&killed, "30.0", extra, ""));
    let mut child = spawn_make_run(&wf);
    let marker = killed.join("ws/points/gamma-30/.state/run.running");
    let checkpoint = killed.join("ws/points/gamma-30/run/checkpoint.dem");
    let progress = killed.join("ws/points/gamma-30/run/progress.json");
    let checkpointed = || {
        std::fs::read_to_string(&progress)
            .is_ok_and(|t| t.contains("\"checkpoint_time\":") && !t.contains("null"))
    };
    let t0 = std::time::Instant::now();
    while !(marker.exists() && checkpoint.exists() && checkpointed()) && t0.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // stopped (not ended): status sees a running point and says where it is
    let pid = child.id().to_string();
    assert!(shaker::spawn::command("kill")
        .args(["-STOP", &pid])
        .status()
        .unwrap()
        .success());
    let status = ok(shaker(&["status"], &wf));
    assert!(status.contains("running"), "{status}");
    assert!(
        status.contains("/0.10 s simulated"),
        "simulated time against the run's end (settle 0.004 s + 0.1 s, the last sample): {status}"
    );
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let series = killed.join("ws/points/gamma-30/run/series.h5");
    assert!(!series.exists(), "the run was killed before it finished");
    let status = ok(shaker(&["status"], &wf));
    assert!(status.contains("interrupted"), "{status}");
    assert!(
        status.contains("resumes from the checkpoint at"),
        "an interrupted run says where it resumes: {status}"
    );
    let resumed = ok(shaker(&["make", "run"], &wf));
    assert!(resumed.contains("ran"), "{resumed}");
    assert!(
        !progress.exists(),
        "a finished run removes its progress record"
    );
    assert_eq!(
        omega(&killed.join("ws"), "gamma-30"),
        omega(&reference.join("ws"), "gamma-30")
    );
    let a = store::read_series(&series, "omega_i").unwrap().values;
    let b = store::read_series(
        &reference.join("ws/points/gamma-30/run/series.h5"),
        "omega_i",
    )
    .unwrap()
    .values;
    assert_eq!(a, b);
}

/// A longer `run.run_time` extends each finished native run from its last checkpoint (bit for
/// bit the run made at that length from the start, its first samples those of the shorter
/// run); a shorter one is refused, naming the checkpoint, and nothing is lost.
#[test]
fn a_longer_run_time_extends_the_finished_runs_bit_for_bit() {
    let extra = "restart_interval = 0.002";
    let (_dir, grown, fresh) = two_dirs("grown", "fresh");
    let wf = workflow(&grown, "20.0, 30.0", extra, "");
    ok(shaker(&["make", "run"], &wf));
    let ws = grown.join("ws");
    let short = omega(&ws, "gamma-20");
    assert_eq!(short.len(), 120);
    let wf = with_run_time(wf, "0.025");
    let dry = ok(shaker(&["make", "-n", "run"], &wf));
    assert!(dry.contains("would run gamma-20 run"), "{dry}");
    let out = ok(shaker(&["make", "run"], &wf));
    for id in ["gamma-20", "gamma-30"] {
        assert!(
            out.contains(&format!("{id} run extends its earlier 0.012 s run")),
            "{out}"
        );
    }
    let long = omega(&ws, "gamma-20");
    assert_eq!(long.len(), 250);
    assert_eq!(
        long[..120],
        short[..],
        "the first 12 ms are the shorter run's"
    );
    ok(shaker(
        &["make", "run"],
        &with_run_time(workflow(&fresh, "20.0, 30.0", extra, ""), "0.025"),
    ));
    for (id, series) in [("gamma-20", "omega"), ("gamma-30", "omega_i")] {
        let read = |ws: &Path| {
            store::read_series(&ws.join("points").join(id).join("run/series.h5"), series)
                .unwrap()
                .values
        };
        assert_eq!(read(&ws), read(&fresh.join("ws")), "{id} {series}");
    }
    let again = ok(shaker(&["make", "run"], &wf));
    assert!(again.contains("nothing to do"), "{again}");
    // shorter: refused (a run is never cut back silently), the longer run's series kept
    let wf = with_run_time(wf, "0.008");
    let out = shaker(&["make", "run"], &wf);
    let text = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(!out.status.success(), "{text}");
    assert!(
        text.contains("checkpoint.dem") && text.contains("remove it to start this run over"),
        "{text}"
    );
    assert_eq!(omega(&ws, "gamma-20"), long);
}

#[test]
fn keep_going_past_a_failed_point() {
    let dir = tempfile::tempdir().unwrap();
    // the lammps point fails (no such binary); the native point completes with -k
    let wf = workflow(dir.path(), "20.0", "", "[sweep]\naxes = { \"run.engine\" = [\"native\", \"lammps\"] }\n[engines]\nlammps = \"/nonexistent/lmp\"");
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["make", "-k"])
        .arg(&wf)
        .arg("run")
        .env_remove("SHAKER_LMP")
        .output()
        .unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{text}");
    assert!(text.contains("FAILED gamma-20_engine-lammps run"), "{text}");
    assert!(
        dir.path()
            .join("ws/points/gamma-20_engine-native/run/series.h5")
            .exists(),
        "{text}"
    );
    let st = ok(shaker(&["status"], &wf));
    let row = st
        .lines()
        .find(|l| l.starts_with("gamma-20_engine-lammps"))
        .unwrap();
    assert!(row.contains("failed"), "{st}");
    assert!(row.contains("run: "), "the first error line is shown: {st}");
}

#[test]
fn full_chain_and_a_fit_band_edit_reruns_only_fits_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let wf = workflow(dir.path(), "20.0, 40.0", "", "");
    let first = ok(shaker(&["make", "-j2"], &wf));
    assert!(first.contains("ran 9 target(s), 0 failed"), "{first}");
    let ws = dir.path().join("ws");
    for id in ["gamma-20", "gamma-40"] {
        let a = ws.join("points").join(id).join("analysis.h5");
        let listing = store::inspect(&a).unwrap();
        for g in [
            "/spectra/omega/S",
            "/msd/omega/msd",
            "/spectra/omega_i/f",
            "/msd/omega_s0.001/msd",
        ] {
            assert!(listing.contains(g), "{g} missing in {listing}");
        }
        let fits: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(ws.join("points").join(id).join("fits.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(
            fits["fits"].as_array().unwrap().len(),
            2,
            "ou on omega and omega_i"
        );
        assert!(fits["fits"][0]["params"]["tau"].as_f64().unwrap() > 0.0);
    }
    let summary = std::fs::read_to_string(ws.join("report/summary.md")).unwrap();
    assert!(
        summary.contains("## All fits") && summary.contains("| gamma-40 | omega | ou | q = "),
        "{summary}"
    );
    assert!(ok(shaker(&["make"], &wf)).contains("nothing to do"));
    // the fit band changes: fits and the report rerun, nothing upstream
    let text = std::fs::read_to_string(&wf)
        .unwrap()
        .replace("[fit]\n", "[fit]\nfmin = 10.0\n");
    std::fs::write(&wf, text).unwrap();
    let dry = ok(shaker(&["make", "-n"], &wf));
    let planned: Vec<&str> = dry.lines().filter(|l| l.starts_with("would run")).collect();
    assert_eq!(planned.len(), 3, "{dry}");
    assert!(
        planned
            .iter()
            .take(2)
            .all(|l| l.contains(" fit: changed: fit")),
        "{dry}"
    );
    assert!(planned[2].starts_with("would run - report"), "{dry}");
    let again = ok(shaker(&["make"], &wf));
    assert!(again.contains("ran 3 target(s), 0 failed"), "{again}");
}

/// A run killed mid-way, then asked for a shorter `run.run_time` in the workflow, continues
/// from its checkpoint (it lies within the shorter run) instead of refusing or starting over,
/// bit for bit the shorter run made in one go.
#[test]
fn an_interrupted_run_continues_to_a_changed_run_time() {
    let extra = "restart_interval = 0.002";
    let (_dir, fresh, killed) = two_dirs("fresh", "killed");
    let wf = with_run_time(workflow(&killed, "30.0", extra, ""), "0.1");
    let mut child = spawn_make_run(&wf);
    let progress = killed.join("ws/points/gamma-30/run/progress.json");
    // killed after its first checkpoint in the first 20 ms
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&progress).is_ok_and(|t| {
        serde_json::from_str::<serde_json::Value>(&t)
            .is_ok_and(|v| v["checkpoint_time"].as_f64().is_some_and(|c| c > 0.0))
    }) && t0.elapsed().as_secs() < 60
    {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let at: f64 =
        serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&progress).unwrap())
            .unwrap()["checkpoint_time"]
            .as_f64()
            .unwrap();
    assert!(
        at < 0.02,
        "checkpoint at {at} s: not within the shorter run"
    );
    let wf = with_run_time(wf, "0.02");
    let out = ok(shaker(&["make", "run"], &wf));
    assert!(
        out.contains("gamma-30 run continues its interrupted 0.1 s run"),
        "{out}"
    );
    ok(shaker(
        &["make", "run"],
        &with_run_time(workflow(&fresh, "30.0", extra, ""), "0.02"),
    ));
    let (a, b) = (
        omega(&killed.join("ws"), "gamma-30"),
        omega(&fresh.join("ws"), "gamma-30"),
    );
    assert_eq!(a.len(), 200);
    assert_eq!(a, b);
}

//! Workflow driver without an engine run: stamps, staleness, locks, interrupted markers,
//! the Slurm scripts (golden file) and the submit/status path with fake sbatch/sacct.

use shaker::workflow::{self, MakeOptions, Owner, Stage, TargetState, Workspace, WorkspaceLock};
use std::path::{Path, PathBuf};

fn write_workflow(dir: &Path, extra: &str) -> PathBuf {
    let path = dir.join("wf.toml");
    let text = format!(
        "[workflow]\nname = \"t\"\nworkspace = \"ws\"\n[system.container]\nradius = 0.015\nheight = 0.06\n\
         cone_apex_height = 0.002\ncap_radius = 0.003\n[run]\nn_grains = 50\nsettle_time = 0.001\nrun_time = 0.002\n{extra}"
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn make(path: &Path, targets: &[&str]) -> workflow::MakeSummary {
    let mut ws = Workspace::open(path).unwrap();
    let opts = MakeOptions {
        targets: targets.iter().map(|s| s.to_string()).collect(),
        jobs: 2,
        ..Default::default()
    };
    workflow::make(&mut ws, &opts).unwrap()
}

#[test]
fn second_make_runs_nothing_and_one_gamma_edit_reruns_one_point() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[drive]\ngamma = [20.0, 30.0, 40.0]\n");
    let s = make(&wf, &["deck"]);
    assert_eq!(s.ran.len(), 3);
    assert!(
        make(&wf, &["deck"]).planned.is_empty(),
        "second make has nothing to do"
    );
    // touching an output or editing an unrelated field (the fit band) reruns nothing upstream
    let out = dir.path().join("ws/points/gamma-20/point.toml");
    let text = std::fs::read(&out).unwrap();
    std::fs::write(&out, &text).unwrap();
    let wf2 = write_workflow(
        dir.path(),
        "[drive]\ngamma = [20.0, 30.0, 40.0]\n[fit]\nfmin = 0.5\n",
    );
    assert!(make(&wf2, &["deck"]).planned.is_empty());
    // changing one Gamma value: exactly that point is new
    let wf3 = write_workflow(dir.path(), "[drive]\ngamma = [20.0, 35.0, 40.0]\n");
    let s = make(&wf3, &["deck"]);
    assert_eq!(s.ran, vec![("gamma-35".to_string(), Stage::Deck)]);
    // changing a run field reruns every deck, and says why
    let text = std::fs::read_to_string(&wf3)
        .unwrap()
        .replace("run_time = 0.002", "run_time = 0.003");
    std::fs::write(&wf3, text).unwrap();
    let mut ws = Workspace::open(&wf3).unwrap();
    let plan = workflow::make(
        &mut ws,
        &MakeOptions {
            targets: vec!["deck".into()],
            dry_run: true,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(plan.planned.len(), 3);
    assert!(
        plan.planned.iter().all(|(_, _, why)| why == "changed: run"),
        "{:?}",
        plan.planned
    );
}

#[test]
fn damaged_output_is_stale_and_status_reports_it() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[drive]\ngamma = 20.0\n");
    make(&wf, &["deck"]);
    std::fs::write(
        dir.path().join("ws/points/gamma-20/point.toml"),
        "truncated",
    )
    .unwrap();
    let mut ws = Workspace::open(&wf).unwrap();
    let p = ws.points[0].clone();
    match ws.state(Some(&p), Stage::Deck) {
        TargetState::Stale(why) => assert_eq!(why, ["output point.toml missing or changed"]),
        other => panic!("{other:?}"),
    }
    let table = workflow::status_table(&mut ws);
    assert!(table.contains("gamma-20  stale"), "{table}");
    let json = workflow::status_json(&mut ws);
    assert_eq!(json["points"][0]["stages"]["deck"], "stale");
    assert_eq!(json["points"][0]["stages"]["run"], "missing");
}

#[test]
fn lock_refuses_a_second_make_and_takes_over_a_dead_one() {
    let dir = tempfile::tempdir().unwrap();
    let held = WorkspaceLock::acquire(dir.path()).unwrap();
    let e = WorkspaceLock::acquire(dir.path()).unwrap_err().to_string();
    assert!(
        e.contains(&format!("in use by shaker pid {}", std::process::id())),
        "{e}"
    );
    assert!(e.contains("--wait"), "{e}");
    drop(held);
    // a lock left by a dead process (pid of a finished child) is stale
    let child = shaker::spawn::command("true").spawn().unwrap();
    let pid = child.id();
    let mut child = child;
    child.wait().unwrap();
    let dead = Owner {
        pid,
        host: workflow::hostname(),
        started: "then".into(),
        start_ticks: None,
        boot_id: None,
    };
    std::fs::write(
        dir.path().join(".shaker.lock"),
        serde_json::to_string(&dead).unwrap(),
    )
    .unwrap();
    assert!(!dead.alive());
    WorkspaceLock::acquire(dir.path()).expect("stale lock taken over");
}

#[test]
fn a_dead_running_marker_reads_as_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[drive]\ngamma = 20.0\n");
    let mut ws = Workspace::open(&wf).unwrap();
    let p = ws.points[0].clone();
    let mut child = shaker::spawn::command("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    let marker = ws.state_path(Some(&p), Stage::Run, "running");
    let dead = Owner {
        pid,
        host: workflow::hostname(),
        started: "2026-01-01T00:00:00Z".into(),
        start_ticks: None,
        boot_id: None,
    };
    workflow::write_atomic(&marker, serde_json::to_string(&dead).unwrap().as_bytes()).unwrap();
    assert!(matches!(
        ws.state(Some(&p), Stage::Run),
        TargetState::Interrupted(_)
    ));
    let live = Owner::me();
    workflow::write_atomic(&marker, serde_json::to_string(&live).unwrap().as_bytes()).unwrap();
    assert!(matches!(
        ws.state(Some(&p), Stage::Run),
        TargetState::Running(_)
    ));
    let table = workflow::status_table(&mut ws);
    assert!(table.contains("running"), "{table}");
}

#[test]
fn unknown_targets_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[drive]\ngamma = 20.0\n");
    let mut ws = Workspace::open(&wf).unwrap();
    let e = workflow::make(
        &mut ws,
        &MakeOptions {
            targets: vec!["gamma-99".into()],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("no point `gamma-99` in this workflow (points: gamma-20)"),
        "{e}"
    );
    let e = workflow::make(
        &mut ws,
        &MakeOptions {
            targets: vec!["gamma-20:plot".into()],
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("unknown stage `plot`"), "{e}");
}

#[test]
fn slurm_script_matches_golden_file_and_fake_sbatch_sacct_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[drive]\ngamma = [20.0, 40.0]\n");
    let text = std::fs::read_to_string(&wf).unwrap().replace("n_grains = 50", "n_grains = 50\nmpi_ranks = 4\nengine = \"lammps\"")
        + "[scheduler]\npartition = \"compute\"\naccount = \"granular-lab\"\ntime_limit = \"2-00:00:00\"\n";
    std::fs::write(&wf, text).unwrap();
    let ws = Workspace::open(&wf).unwrap();
    let exe = Path::new("/opt/shaker/bin/shaker");
    let script = workflow::sbatch_script(&ws, &ws.points[1], exe);
    let root = std::path::absolute(dir.path())
        .unwrap()
        .display()
        .to_string();
    let normalised = script
        .replace(&root, "<ROOT>")
        .replace(env!("CARGO_PKG_VERSION"), "<VERSION>");
    let golden = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/job.sbatch"),
    )
    .unwrap();
    assert_eq!(normalised, golden);

    // fake sbatch/sacct that behave like the real ones (print "Submitted batch job N", "N|STATE")
    let log = dir.path().join("sbatch.log");
    let sbatch = format!(
        "echo \"$@\" >> '{}'\nn=$(wc -l < '{}')\necho \"Submitted batch job $((1000 + n))\"",
        log.display(),
        log.display()
    );
    let sacct = "for a in \"$@\"; do last=$a; done\necho \"$last\" | tr ',' '\\n' | while read id; do\n  if [ \"$id\" = 1001 ]; then echo \"$id|RUNNING\"; else echo \"$id|PENDING\"; fi\ndone";
    let path = fake_bin(dir.path(), &[("sbatch", &sbatch), ("sacct", sacct)]);
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["make", "--scheduler", "slurm"])
        .arg(&wf)
        .env("PATH", &path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("gamma-20: submitted job 1001"), "{stdout}");
    assert!(stdout.contains("gamma-40: submitted job 1002"), "{stdout}");
    let calls = std::fs::read_to_string(&log).unwrap();
    assert!(
        calls.lines().next().unwrap().starts_with("--chdir "),
        "{calls}"
    );
    let st = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .arg("status")
        .arg(&wf)
        .env("PATH", &path)
        .output()
        .unwrap();
    let table = String::from_utf8_lossy(&st.stdout);
    assert!(table.contains("1001 running"), "{table}");
    assert!(table.contains("1002 pending"), "{table}");
    // the report job waits for both, and is cancelled should one of them fail
    assert!(stdout.contains("report: submitted job 1003"), "{stdout}");
    let report = std::fs::read_to_string(dir.path().join("ws/report.sbatch")).unwrap();
    assert!(
        report.contains(
            "#SBATCH --dependency=afterok:1001:1002\n#SBATCH --kill-on-invalid-dep=yes\n"
        ),
        "{report}"
    );
    assert!(report.contains("make --wait "), "{report}");
    assert!(
        table.contains("report: missing (slurm job 1003 pending)"),
        "{table}"
    );
    // a second submission leaves the queued jobs alone
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["make", "--scheduler", "slurm"])
        .arg(&wf)
        .env("PATH", &path)
        .output()
        .unwrap();
    let again = String::from_utf8_lossy(&out.stdout);
    assert!(
        again.contains("gamma-20: slurm job 1001 running, not submitted again"),
        "{again}"
    );
    assert!(!again.contains("submitted job"), "{again}");
    // --no-submit writes scripts without calling sbatch
    let out = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(["make", "--scheduler", "slurm", "--no-submit"])
        .arg(&wf)
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("gamma-20: wrote"));
}

#[test]
fn a_native_point_asks_for_one_task_with_a_cpu_per_thread_and_its_memory() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(
        dir.path(),
        "[scheduler]\nmemory = \"4G\"\ntime_limit = \"30\"\n",
    );
    let text = std::fs::read_to_string(&wf)
        .unwrap()
        .replace("n_grains = 50", "n_grains = 2000\nmpi_ranks = 2")
        .replace("radius = 0.015", "radius = 0.03");
    std::fs::write(&wf, text).unwrap();
    let ws = Workspace::open(&wf).unwrap();
    let script = workflow::sbatch_script(&ws, &ws.points[0], Path::new("/bin/shaker"));
    for want in [
        "#SBATCH --ntasks=1\n",
        "#SBATCH --cpus-per-task=2\n",
        "#SBATCH --time=30\n",
        "#SBATCH --mem=4G\n",
    ] {
        assert!(script.contains(want), "{want} not in\n{script}");
    }
    assert!(!script.contains("--partition") && !script.contains("--account"));
}

#[test]
fn scheduler_values_are_checked_before_reaching_a_script() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[scheduler]\npartition = \"x; rm -rf /\"\n");
    let e = shaker::config::load(&wf).unwrap_err();
    assert_eq!(e.field, "scheduler.partition");
    let wf = write_workflow(dir.path(), "[scheduler]\ntime_limit = \"tomorrow\"\n");
    assert_eq!(
        shaker::config::load(&wf).unwrap_err().field,
        "scheduler.time_limit"
    );
    for bad in ["4GB", "G", "4G\n#SBATCH --x", "-1", "1.5G"] {
        let wf = write_workflow(dir.path(), &format!("[scheduler]\nmemory = {bad:?}\n"));
        assert_eq!(
            shaker::config::load(&wf).unwrap_err().field,
            "scheduler.memory",
            "{bad}"
        );
    }
    let wf = write_workflow(dir.path(), "[scheduler]\nmemory = \"500M\"\n");
    assert!(shaker::config::load(&wf).is_ok());
}

/// A fake Slurm client on PATH: `name` prints `body` (a shell script).
fn fake_bin(dir: &Path, scripts: &[(&str, &str)]) -> String {
    use std::os::unix::fs::PermissionsExt;
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    for (name, body) in scripts {
        let p = bin.join(name);
        std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

#[test]
fn a_marker_left_on_another_node_by_an_ended_job_reads_interrupted_and_is_cleared() {
    let dir = tempfile::tempdir().unwrap();
    let wf = write_workflow(dir.path(), "[drive]\ngamma = [20.0]\n");
    let path = fake_bin(
        dir.path(),
        &[
            ("sacct", "echo '1001|CANCELLED by 0'"),
            ("squeue", "exit 0"),
            ("sbatch", "echo 'Submitted batch job 2001'"),
        ],
    );
    let point = dir.path().join("ws/points/gamma-20");
    std::fs::create_dir_all(point.join(".state")).unwrap();
    let owner = r#"{"pid":4242,"host":"node7","started":"2026-01-01T00:00:00Z"}"#;
    std::fs::write(point.join(".state/run.running"), owner).unwrap();
    std::fs::write(point.join(".shaker.lock"), owner).unwrap();
    std::fs::write(point.join(".state/run.slurm"), "1001").unwrap();
    let shaker = |args: &[&str]| {
        let o = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
            .args(args)
            .arg(&wf)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let run_state = |status: &str| {
        let v: serde_json::Value = serde_json::from_str(status).unwrap();
        v["points"][0]["stages"]["run"]
            .as_str()
            .unwrap()
            .to_string()
    };
    // the marker is another process's (another pid on node7): it may well be running
    std::fs::write(point.join(".state/run.slurm-node"), "1001 node7 4243\n").unwrap();
    assert_eq!(run_state(&shaker(&["status", "--json"])), "running");
    // the job's own pid on node7, and Slurm says the job ended: stale
    std::fs::write(point.join(".state/run.slurm-node"), "1001 node7 4242\n").unwrap();
    let status = shaker(&["status", "--json"]);
    assert_eq!(run_state(&status), "interrupted", "{status}");
    assert!(
        status.contains("\"1001 cancelled\"")
            && status.contains("slurm job 1001: a resubmission starts the run again"),
        "{status}"
    );
    let out = shaker(&["make", "--scheduler", "slurm"]);
    assert!(out.contains("gamma-20: submitted job 2001"), "{out}");
    assert!(!point.join(".state/run.running").exists());
    assert!(!point.join(".shaker.lock").exists());
}

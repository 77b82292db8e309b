//! Issue 16: no panic on any input, no silent wrong result, nothing lost. One test per example
//! of the issue's six classes (and more of each class), driving the real binary on real files.
//! `SHAKER_TEST_BIN` runs them against another build (how the failures of 0.2.1 were shown).

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

fn bin() -> PathBuf {
    std::env::var_os("SHAKER_TEST_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_shaker")))
}

fn shaker(args: &[&str]) -> Output {
    shaker::spawn::command(bin())
        .args(args)
        .output()
        .expect("run shaker")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The command failed with an error message (no panic, no abort) that contains every `needles`.
fn refused(o: &Output, needles: &[&str]) -> String {
    let t = text(o);
    assert!(!o.status.success(), "should fail: {t}");
    // 1: an error of the command; 2: a usage error found by the argument parser
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "an error exit, not a crash ({:?}): {t}",
        o.status
    );
    assert!(!t.contains("panicked"), "panic: {t}");
    assert!(t.contains("error: "), "no message: {t}");
    for n in needles {
        assert!(t.contains(n), "`{n}` missing from: {t}");
    }
    t
}

fn ok(o: &Output) -> String {
    let t = text(o);
    assert!(o.status.success(), "should succeed: {t}");
    t
}

fn tmp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("shaker-rel-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn ci() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml")).unwrap()
}

/// ci.toml with `from` replaced by `to` (each must occur), written into `dir`.
fn ci_with(dir: &Path, edits: &[(&str, &str)]) -> PathBuf {
    let mut s = ci();
    for (from, to) in edits {
        assert!(s.contains(from), "{from}");
        s = s.replacen(from, to, 1);
    }
    s = s.replace("workspace = \"../runs/ci\"", "workspace = \"ws\"");
    let p = dir.join("wf.toml");
    std::fs::write(&p, s).unwrap();
    p
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// An OU series file (tau = 0.01 s, q = 1 s^-2, dt = 1 ms, 10 s).
fn ou_series(dir: &Path) -> PathBuf {
    let f = dir.join("ou.h5");
    ok(&shaker(&[
        "simulate",
        "ou",
        "--param",
        "tau=0.01",
        "--param",
        "q=1",
        "--dt",
        "1e-3",
        "--duration",
        "10",
        "--seed",
        "3",
        "-o",
        p(&f),
    ]));
    f
}

// ---- class 1: silent wrong numbers --------------------------------------------------------

#[test]
fn c1_sampling_interval_not_a_whole_number_of_steps_is_refused_with_nearest_values() {
    let d = tmp("c1a");
    let wf = ci_with(
        &d,
        &[
            ("timestep = 1e-6", "timestep = 4e-6"),
            ("output_interval = 1e-4", "output_interval = 1e-5"),
        ],
    );
    refused(
        &shaker(&["config", "check", p(&wf)]),
        &[
            "run.output_interval",
            "2.5 time steps",
            "would be 1.2e-5 s",
            "nearest valid values: 8e-6 s (2 time steps) or 1.2e-5 s (3 time steps)",
        ],
    );
    // and `make` refuses it too (the 200 Hz drive would appear at 240 Hz)
    refused(&shaker(&["make", p(&wf), "-n"]), &["run.output_interval"]);
}

#[test]
fn c1_every_schedule_time_must_be_a_whole_number_of_steps() {
    let d = tmp("c1b");
    for (edit, field) in [
        (
            ("settle_time = 0.02", "settle_time = 0.0200005"),
            "run.settle_time",
        ),
        (("run_time = 0.05", "run_time = 0.0500005"), "run.run_time"),
        (("run_time = 0.05", "run_time = 0.05005"), "run.run_time"),
        (
            ("seed = 7", "seed = 7\ndump_interval = 2.5e-6"),
            "run.dump_interval",
        ),
        (
            ("seed = 7", "seed = 7\nrestart_interval = 1.0000005e-3"),
            "run.restart_interval",
        ),
    ] {
        let wf = ci_with(&d, &[edit]);
        refused(
            &shaker(&["config", "check", p(&wf)]),
            &[field, "nearest valid"],
        );
    }
    // whole numbers pass
    let wf = ci_with(
        &d,
        &[(
            "seed = 7",
            "seed = 7\ndump_interval = 1e-3\nrestart_interval = 1e-2",
        )],
    );
    ok(&shaker(&["config", "check", p(&wf)]));
}

#[test]
fn c1_non_finite_results_and_steps_are_never_written() {
    let d = tmp("c1c");
    // a series of 1e300: its spectrum overflows; nothing of it may be written
    let huge = d.join("huge.h5");
    {
        let f = hdf5::File::create(&huge).unwrap();
        let meta = shaker::store::SeriesMeta {
            dt: 1e-3,
            ..Default::default()
        };
        let v: Vec<f64> = (0..4096).map(|i| 1e300 * (i as f64 * 0.37).sin()).collect();
        shaker::store::write_series(&f, "omega", &v, &meta).unwrap();
    }
    refused(&shaker(&["spectra", p(&huge), "--max-lag", "0"]), &["inf"]);
    let f = hdf5::File::open(&huge).unwrap();
    assert!(
        !f.link_exists("spectra"),
        "a non-finite spectrum was written"
    );
    // dt = 1e-320 (subnormal): refused on reading, and never written by the tool
    let tiny = d.join("tiny.h5");
    {
        let f = hdf5::File::create(&tiny).unwrap();
        let g = f.create_group("series").unwrap();
        let ds = g
            .new_dataset_builder()
            .with_data(&vec![0.5f64; 4096])
            .create("omega")
            .unwrap();
        shaker::store::write_attr_f64(&ds, "dt", 1e-320).unwrap();
    }
    refused(&shaker(&["spectra", p(&tiny)]), &["dt = 1e-320"]);
    let f = hdf5::File::create(d.join("w.h5")).unwrap();
    let meta = shaker::store::SeriesMeta {
        dt: 1e-320,
        ..Default::default()
    };
    assert!(shaker::store::write_series(&f, "omega", &[1.0, 2.0], &meta).is_err());
    let meta = shaker::store::SeriesMeta {
        dt: 1e-3,
        ..Default::default()
    };
    assert!(shaker::store::write_series(&f, "omega", &[1.0, f64::NAN], &meta).is_err());
}

#[test]
fn c1_cli_values_are_checked_and_named() {
    let d = tmp("c1d");
    let f = ou_series(&d);
    refused(
        &shaker(&[
            "series",
            "nothing.dump",
            "-o",
            p(&d.join("o.h5")),
            "--axis",
            "nan,0",
        ]),
        &["nan"],
    );
    refused(
        &shaker(&["fit", p(&f), "--model", "ou", "--fix", "tau=var"]),
        &["tau=var", "not a variance"],
    );
    refused(
        &shaker(&["fit", p(&f), "--model", "ou", "--fix", "tau=-1"]),
        &["tau=-1", "-1"],
    );
    refused(
        &shaker(&[
            "fit",
            p(&f),
            "--model",
            "ou",
            "--fix",
            "tau=0.01",
            "--fix",
            "tau=0.02",
        ]),
        &["tau=0.02", "more than once"],
    );
    refused(
        &shaker(&[
            "simulate",
            "ou",
            "--param",
            "tau=1",
            "--param",
            "tau=2",
            "--param",
            "q=1",
            "--dt",
            "0.1",
            "--duration",
            "1",
            "-o",
            p(&d.join("s.h5")),
        ]),
        &["tau=2", "more than once"],
    );
    refused(
        &shaker(&[
            "simulate",
            "ou",
            "--param",
            "tau=1",
            "--param",
            "q=inf",
            "--dt",
            "0.1",
            "--duration",
            "1",
            "-o",
            p(&d.join("s.h5")),
        ]),
        &["q=inf"],
    );
    // q=var is the paper's practice and still works
    ok(&shaker(&["fit", p(&f), "--model", "ou", "--fix", "q=var"]));
}

// ---- class 2: panics and aborts ----------------------------------------------------------

#[test]
fn c2_log_lsq_with_zero_bins_is_an_error() {
    let d = tmp("c2a");
    let f = ou_series(&d);
    refused(
        &shaker(&[
            "fit",
            p(&f),
            "--model",
            "ou",
            "--objective",
            "log-lsq",
            "--log-bins",
            "0",
        ]),
        &["--log-bins"],
    );
}

#[test]
fn c2_simulate_with_a_tiny_step_is_an_error() {
    let d = tmp("c2b");
    refused(
        &shaker(&[
            "simulate",
            "ou",
            "--param",
            "tau=1",
            "--param",
            "q=1",
            "--dt",
            "1e-300",
            "--duration",
            "1",
            "-o",
            p(&d.join("s.h5")),
        ]),
        &["--duration 1 at --dt 1e-300", "2^53"],
    );
    assert!(!d.join("s.h5").exists());
}

#[test]
fn c2_simulate_streams_a_long_series_in_bounded_memory() {
    // 3e7 samples of omega: 240 MB whole; the address space is limited to 200 MB more than an
    // idle start needs, so only a streamed series fits
    let d = tmp("c2c");
    let out = d.join("long.h5");
    let cmd = format!(
        "ulimit -v 500000; exec '{}' simulate ou --param tau=0.01 --param q=1 --dt 1e-4 --duration 3000 -o '{}'",
        bin().display(),
        out.display()
    );
    let o = shaker::spawn::command("sh")
        .arg("-c")
        .arg(&cmd)
        .output()
        .unwrap();
    ok(&o);
    let s = shaker::store::SeriesChunks::open(&out, "omega", 1).unwrap();
    assert_eq!(s.len, 30_000_000);
    // the same numbers as the whole-array simulation
    let x = shaker::langevin::by_name("ou")
        .unwrap()
        .build(&[0.01, 1.0])
        .unwrap()
        .simulate(1e-4, 100_000, 0)
        .unwrap();
    assert_eq!(s.read_range(0, 100_000).unwrap(), x[0]);
}

/// Run `args` with stdout read for a few bytes and then closed: the command ends quietly
/// (SIGPIPE or success), with nothing on stderr.
fn closed_pipe(args: &[&str]) {
    use std::io::Read;
    let mut c = shaker::spawn::command(bin())
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut buf = [0u8; 16];
    c.stdout.take().unwrap().read_exact(&mut buf).unwrap();
    // stdout dropped: the pipe is closed
    let o = c.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.is_empty(),
        "{args:?}: stderr after a closed pipe: {err}"
    );
    use std::os::unix::process::ExitStatusExt;
    assert!(
        o.status.success() || o.status.signal() == Some(libc_sigpipe()),
        "{args:?}: {:?}",
        o.status
    );
}

fn libc_sigpipe() -> i32 {
    13
}

#[test]
fn c2_a_closed_stdout_pipe_ends_quietly() {
    let d = tmp("c2d");
    // 300 points: far more output than a pipe buffer holds
    let gammas: Vec<String> = (0..300).map(|i| format!("{}.0", 10 + i)).collect();
    let wf = ci_with(
        &d,
        &[(
            "gamma = [20.0, 40.0]",
            &format!("gamma = [{}]", gammas.join(", ")),
        )],
    );
    closed_pipe(&["config", "show", p(&wf)]);
    closed_pipe(&["make", p(&wf), "-n"]);
}

// ---- class 5: checks that disagree with runs ----------------------------------------------

#[test]
fn c5_check_refuses_what_the_insertion_refuses() {
    let d = tmp("c5a");
    let wf = ci_with(&d, &[("n_grains = 150", "n_grains = 400")]);
    refused(
        &shaker(&["config", "check", p(&wf)]),
        &["only 384 insertion sites fit"],
    );
    // the LAMMPS deck's insertion layers are the check's too
    let wf = ci_with(
        &d,
        &[
            ("n_grains = 150", "n_grains = 700"),
            ("engine = \"native\"", "engine = \"lammps\""),
        ],
    );
    refused(
        &shaker(&["config", "check", p(&wf)]),
        &["raise system.container.height"],
    );
}

#[test]
fn c5_absurd_schedules_are_refused_with_reasons() {
    let d = tmp("c5b");
    let wf = ci_with(&d, &[("timestep = 1e-6", "timestep = 1e-300")]);
    refused(
        &shaker(&["config", "check", p(&wf)]),
        &["run.timestep", "2^53"],
    );
    let wf = ci_with(&d, &[("run_time = 0.05", "run_time = 1e30")]);
    refused(
        &shaker(&["config", "check", p(&wf)]),
        &["run.run_time", "2^53"],
    );
    refused(&shaker(&["make", p(&wf), "-n"]), &["run.run_time"]);
}

#[test]
fn c5_show_of_an_unknown_point_is_an_error() {
    refused(
        &shaker(&[
            "config",
            "show",
            concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"),
            "--point",
            "nope",
        ]),
        &["no point `nope`", "gamma-20"],
    );
}

#[test]
fn c5_an_absent_timestep_is_the_contact_time_over_50_dividing_the_output_interval() {
    let d = tmp("c5c");
    let wf = ci_with(&d, &[("timestep = 1e-6\n", "")]);
    let w = shaker::config::load(&wf).unwrap();
    for pt in w.points().unwrap() {
        let dv = pt.derived();
        let k = 1e-4 / dv.timestep;
        assert!((k - k.round()).abs() < 1e-9, "{k}");
        assert!(dv.timestep <= dv.contact_time / 50.0 * (1.0 + 1e-12));
        // the largest such step: one step fewer per interval would exceed t_c / 50
        assert!(1e-4 / (k.round() - 1.0) > dv.contact_time / 50.0);
    }
    ok(&shaker(&["config", "check", p(&wf)]));
}

// ---- class 6: locks and states ----------------------------------------------------------------

fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .unwrap()
        .trim()
        .to_string()
}

/// Start ticks of a pid (field 22 of /proc/PID/stat).
fn start_ticks(pid: u32) -> u64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    let rest = s.rsplit_once(')').unwrap().1;
    rest.split_whitespace().nth(19).unwrap().parse().unwrap()
}

#[test]
fn c6_a_lock_naming_a_live_pid_of_another_process_does_not_block() {
    let d = tmp("c6a");
    let wf = ci_with(&d, &[]);
    let ws = d.join("ws");
    std::fs::create_dir_all(&ws).unwrap();
    let lock = ws.join(".shaker.lock");
    // 0.2.1's format naming pid 1 (init, alive forever)
    std::fs::write(
        &lock,
        format!(
            r#"{{"pid":1,"host":"{}","started":"2026-01-01T00:00:00Z"}}"#,
            host()
        ),
    )
    .unwrap();
    ok(&shaker(&["make", p(&wf), "gamma-20:deck"]));
    // the new format naming pid 1 with another start time
    std::fs::write(
        &lock,
        format!(
            r#"{{"pid":1,"host":"{}","started":"2026-01-01T00:00:00Z","start_ticks":{}}}"#,
            host(),
            start_ticks(1) + 17
        ),
    )
    .unwrap();
    ok(&shaker(&["make", p(&wf), "gamma-40:deck"]));
    assert!(!lock.exists(), "the lock is released");
    // a lock of a live process with its real identity blocks
    let me = std::process::id();
    std::fs::write(
        &lock,
        format!(
            r#"{{"pid":{me},"host":"{}","started":"2026-01-01T00:00:00Z","start_ticks":{}}}"#,
            host(),
            start_ticks(me)
        ),
    )
    .unwrap();
    refused(
        &shaker(&["make", p(&wf), "deck"]),
        &["is in use by shaker pid"],
    );
    std::fs::remove_file(&lock).unwrap();
}

#[test]
fn c6_the_lock_is_written_whole_and_leaves_nothing_behind() {
    use shaker::workflow::WorkspaceLock;
    let d = tmp("c6b");
    {
        let _l = WorkspaceLock::acquire(&d).unwrap();
        let text = std::fs::read_to_string(d.join(".shaker.lock")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["pid"], std::process::id());
        assert_eq!(v["start_ticks"], start_ticks(std::process::id()));
        assert!(WorkspaceLock::acquire(&d).is_err(), "a second holder");
    }
    let left: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn c6_a_run_failing_on_a_full_disk_is_failed_not_missing() {
    let d = tmp("c6c");
    let ws = d.join("ws");
    std::fs::create_dir_all(&ws).unwrap();
    let mounted = shaker::spawn::command("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs", p(&ws)])
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a small tmpfs here (needs root)");
        return;
    }
    // dumps of every sample: megabytes, far more than the 256 KiB disk
    let wf = ci_with(&d, &[("seed = 7", "seed = 7\ndump_interval = 1e-4")]);
    let o = shaker(&["make", p(&wf), "gamma-20:run"]);
    let status = shaker(&["status", p(&wf), "--json"]);
    let _ = shaker::spawn::command("umount").arg(&ws).status();
    assert!(!o.status.success(), "{}", text(&o));
    let v: serde_json::Value = serde_json::from_slice(&status.stdout).unwrap();
    let row = &v["points"][0];
    assert_eq!(row["stages"]["run"], "failed", "{v}");
}

// ---- class 3: data lost or overwritten -----------------------------------------------------------

#[test]
fn c3_clean_removes_only_what_the_tool_made_and_nothing_outside() {
    let d = tmp("c3a");
    let wf = ci_with(&d, &[]);
    ok(&shaker(&["make", p(&wf), "gamma-20:deck"]));
    let pt = d.join("ws/points/gamma-20");
    assert!(pt.join("point.toml").is_file());
    std::fs::write(pt.join("notes.txt"), "mine").unwrap();
    std::fs::create_dir_all(d.join("ws/report")).unwrap();
    std::fs::write(d.join("ws/report/mine.txt"), "mine").unwrap();
    // a run directory that is a link to a folder outside the workspace
    let outside = d.join("outside");
    std::fs::create_dir_all(&outside).unwrap();
    std::fs::write(outside.join("series.h5"), "not the tool's").unwrap();
    std::os::unix::fs::symlink(&outside, pt.join("run")).unwrap();
    ok(&shaker(&["clean", p(&wf), "--stage", "run"]));
    assert!(
        outside.join("series.h5").is_file(),
        "removed outside the workspace"
    );
    ok(&shaker(&["clean", p(&wf)]));
    assert!(
        pt.join("notes.txt").is_file(),
        "a file the tool did not write"
    );
    assert!(d.join("ws/report/mine.txt").is_file());
    assert!(outside.join("series.h5").is_file());
    assert!(!pt.join("point.toml").exists());
    assert!(!pt.join("deck").exists(), "the deck the tool wrote stays");
    assert!(!pt.join(".stamps/deck.json").exists());
}

/// A text dump of `steps` (10 atoms, positions and velocities of a rigid rotation).
fn text_dump(steps: &[u64]) -> String {
    text_dump_cols(steps, "id type x y z vx vy vz")
}

fn text_dump_cols(steps: &[u64], cols: &str) -> String {
    let mut s = String::new();
    for &t in steps {
        s += &format!(
            "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF ATOMS\n10\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n0 1\nITEM: ATOMS {cols}\n"
        );
        for i in 0..10 {
            let a = i as f64 * 0.6 + t as f64 * 1e-4;
            let (x, y) = (0.5 * a.cos(), 0.5 * a.sin());
            s += &format!("{} 1 {x} {y} 0.5 {} {} 0\n", i + 1, -2.0 * y, 2.0 * x);
        }
    }
    s
}

#[test]
fn c3_series_refuses_to_replace_its_input() {
    let d = tmp("c3b");
    let dump = d.join("d.dump");
    let body = text_dump(&[0, 100, 200]);
    std::fs::write(&dump, &body).unwrap();
    refused(
        &shaker(&["series", p(&dump), "-o", p(&dump), "--dt", "1e-6"]),
        &["refusing to replace an input"],
    );
    let link = d.join("link.h5");
    std::os::unix::fs::symlink(&dump, &link).unwrap();
    refused(
        &shaker(&["series", p(&dump), "-o", p(&link), "--dt", "1e-6"]),
        &["refusing to replace an input"],
    );
    assert_eq!(std::fs::read_to_string(&dump).unwrap(), body);
}

#[test]
fn c3_concurrent_spectra_and_fit_keep_each_others_groups() {
    let d = tmp("c3c");
    let src = ou_series(&d);
    for k in 0..4 {
        let f = d.join(format!("f{k}.h5"));
        std::fs::copy(&src, &f).unwrap();
        let a = shaker::spawn::command(bin())
            .args(["spectra", p(&f)])
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let b = shaker::spawn::command(bin())
            .args(["fit", p(&f), "--model", "ou"])
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        assert!(a.wait_with_output().unwrap().status.success());
        assert!(b.wait_with_output().unwrap().status.success());
        let h = hdf5::File::open(&f).unwrap();
        assert!(h.link_exists("spectra/omega"), "round {k}: /spectra lost");
        assert!(h.link_exists("fits/omega/ou"), "round {k}: /fits lost");
    }
}

#[test]
fn c3_temporary_files_of_killed_commands_are_removed() {
    let d = tmp("c3d");
    let f = ou_series(&d);
    let mut c = shaker::spawn::command("true").spawn().unwrap();
    let dead = c.id();
    c.wait().unwrap();
    let orphan = d.join(format!(".ou.h5.tmp-{dead}"));
    let live = d.join(format!(".ou.h5.tmp-{}", std::process::id()));
    std::fs::write(&orphan, vec![0u8; 1 << 20]).unwrap();
    std::fs::write(&live, b"busy").unwrap();
    ok(&shaker(&["spectra", p(&f), "--max-lag", "0"]));
    assert!(!orphan.exists(), "the killed command's copy is left");
    assert!(live.exists(), "a live command's temporary file was removed");
}

// ---- class 4: readers that drop data -----------------------------------------------------------

/// `shaker series` of `dumps` (written into `dir`) at dt = 1e-6 s: (output, stderr).
fn series_of(dir: &Path, dumps: &[(&str, String)]) -> (PathBuf, String) {
    let mut args = vec!["series".to_string()];
    for (name, body) in dumps {
        let f = dir.join(name);
        std::fs::write(&f, body).unwrap();
        args.push(f.display().to_string());
    }
    let out = dir.join("out.h5");
    args.extend([
        "-o".into(),
        out.display().to_string(),
        "--dt".into(),
        "1e-6".into(),
    ]);
    let o = shaker::spawn::command(bin()).args(&args).output().unwrap();
    ok(&o);
    (out, String::from_utf8_lossy(&o.stderr).to_string())
}

fn series_len(f: &Path, name: &str) -> usize {
    shaker::store::read_series(f, name).unwrap().values.len()
}

#[test]
fn c4_a_first_timestep_of_9000_keeps_every_snapshot() {
    let d = tmp("c4a");
    let (out, _) = series_of(
        &d,
        &[("a.dump", text_dump(&[9000, 9100, 9200, 9300, 9400]))],
    );
    let s = shaker::store::read_series(&out, "omega").unwrap();
    assert_eq!(s.values.len(), 5);
    assert!((s.meta.t0 - 9000e-6).abs() < 1e-15 && (s.meta.dt - 1e-4).abs() < 1e-15);
}

#[test]
fn c4_steps_going_backwards_start_a_new_segment_with_a_warning() {
    let d = tmp("c4b");
    let body = text_dump(&[0, 100, 200, 0, 100, 200]);
    let third = body.match_indices("ITEM: TIMESTEP").nth(3).unwrap().0;
    let (out, err) = series_of(&d, &[("b.dump", body.clone())]);
    assert_eq!(series_len(&out, "omega"), 3);
    assert_eq!(series_len(&out, "omega_seg2"), 3);
    assert_eq!(series_len(&out, "omega_i_seg2"), 3);
    assert!(
        err.contains(&format!("byte {third}, snapshot 3 (step 0)")),
        "{err}"
    );
    // a repeated step too
    let (out, err) = series_of(&d, &[("c.dump", text_dump(&[0, 100, 200, 200, 300]))]);
    assert_eq!(
        series_len(&out, "omega") + series_len(&out, "omega_seg2"),
        5
    );
    assert!(err.contains("snapshot 3 (step 200)"), "{err}");
}

#[test]
fn c4_a_damaged_later_snapshot_loses_only_itself() {
    let d = tmp("c4c");
    let body = text_dump(&[0, 100, 200])
        + &text_dump_cols(&[300], "id type x y z vx wy vz")
        + &text_dump(&[400, 500]);
    let (out, err) = series_of(&d, &[("d.dump", body)]);
    assert_eq!(series_len(&out, "omega"), 3);
    assert_eq!(series_len(&out, "omega_seg2"), 2);
    assert!(err.contains("snapshot 3 (step 300): skipped"), "{err}");
}

#[test]
fn c4_a_second_file_cut_in_its_first_snapshot_keeps_the_first_file() {
    let d = tmp("c4d");
    let cut = text_dump(&[300, 400])[..300].to_string();
    let (out, err) = series_of(
        &d,
        &[("e1.dump", text_dump(&[0, 100, 200])), ("e2.dump", cut)],
    );
    assert_eq!(series_len(&out, "omega"), 3);
    assert!(err.contains("e2.dump: byte 300, snapshot 0"), "{err}");
    // a resumed run's second file repeating the last step: skipped with a warning
    let (out, err) = series_of(
        &d,
        &[
            ("f1.dump", text_dump(&[0, 100, 200])),
            ("f2.dump", text_dump(&[200, 300])),
        ],
    );
    assert_eq!(series_len(&out, "omega"), 4);
    assert!(
        err.contains("f2.dump: byte 0, snapshot 0: 1 snapshot(s)"),
        "{err}"
    );
}

#[test]
fn c4_fit_of_a_2d_dataset_is_refused() {
    let d = tmp("c4e");
    let f = d.join("2d.h5");
    {
        let h = hdf5::File::create(&f).unwrap();
        let g = h.create_group("series").unwrap();
        let a = ndarray::Array2::<f64>::from_shape_fn((500, 2), |(i, j)| (i * 2 + j) as f64);
        let ds = g
            .new_dataset_builder()
            .with_data(&a)
            .create("omega")
            .unwrap();
        shaker::store::write_attr_f64(&ds, "dt", 1e-3).unwrap();
    }
    refused(
        &shaker(&["fit", p(&f), "--model", "ou"]),
        &["1-d", "[500, 2]"],
    );
}

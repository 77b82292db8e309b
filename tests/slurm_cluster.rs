//! `shaker make --scheduler slurm` and `shaker status` against a real Slurm: a private
//! single-node cluster (see `slurm_support`) without accounting, tiny native-engine sweeps.
//! Submit, pending, running, done, failed (its first error line), cancelled, timed out, the
//! report job that waits for the points, resubmission of what is not done, and the resume of a
//! killed run from its checkpoint to the same bits as an uninterrupted run.

mod slurm_support;

use shaker::store;
use slurm_support::{with_cluster, Cluster};
use std::path::{Path, PathBuf};
use std::process::Output;

/// A tiny bed (30 grains) with `gammas`, extra `[run]` lines and a `[scheduler]` section.
fn workflow(dir: &Path, gammas: &str, run_extra: &str, scheduler: &str) -> PathBuf {
    let path = dir.join("wf.toml");
    let text = format!(
        "[workflow]\nname = \"t\"\nworkspace = \"ws\"\n\
         [system.container]\nradius = 0.012\nheight = 0.05\ncone_apex_height = 0.002\ncap_radius = 0.003\n\
         [drive]\ngamma = [{gammas}]\n\
         [run]\nn_grains = 30\nsettle_time = 0.004\noutput_interval = 1e-4\nseed = 11\n{run_extra}\n\
         [analysis]\nseries = [\"omega\", \"omega_i\"]\nnperseg = 32\nlog_bins = 8\ntau_f = [0.001]\n\
         [fit]\nmodels = [\"ou\"]\n\
         [scheduler]\n{scheduler}\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn ok(o: Output) -> String {
    assert!(
        o.status.success(),
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The job id in `WHO: submitted job ID`.
fn job_id(out: &str, who: &str) -> String {
    let tag = format!("{who}: submitted job ");
    let l = out
        .lines()
        .find_map(|l| l.strip_prefix(&tag))
        .unwrap_or_else(|| panic!("no `{tag}` in:\n{out}"));
    l.split_whitespace().next().unwrap().to_string()
}

/// `ID state` of a point's job in `status --json`.
fn job(v: &serde_json::Value, i: usize) -> String {
    v["points"][i]["job"].as_str().unwrap_or("").to_string()
}

fn stage(v: &serde_json::Value, i: usize, st: &str) -> String {
    v["points"][i]["stages"][st].as_str().unwrap().to_string()
}

fn report_job(v: &serde_json::Value) -> String {
    v["report_job"].as_str().unwrap_or("").to_string()
}

fn omega(ws: &Path, point: &str) -> Vec<f64> {
    let f = ws.join("points").join(point).join("run/series.h5");
    store::read_series(&f, "omega").unwrap().values
}

fn make(c: &Cluster, wf: &Path) -> String {
    ok(c.shaker(&["make", "--scheduler=slurm"], wf))
}

#[test]
fn a_sweep_is_one_job_per_point_and_a_report_job_that_waits_for_them() {
    with_cluster("a_sweep_is_one_job_per_point", |c| {
        let dir = tempfile::tempdir().unwrap();
        // ~4 s of run per point: the report job is still waiting when it is looked at
        let wf = workflow(
            dir.path(),
            "20.0, 40.0",
            "run_time = 1.0",
            "partition = \"debug\"\ntime_limit = \"10\"\nmemory = \"100M\"",
        );
        let out = make(c, &wf);
        let (a, b, r) = (
            job_id(&out, "gamma-20"),
            job_id(&out, "gamma-40"),
            job_id(&out, "report"),
        );
        assert!(out.contains(&format!("after {a}, {b} succeed")), "{out}");
        let show = c.run("scontrol", &["show", "job", &r]);
        assert!(
            show.contains(&format!("afterok:{a}")) && show.contains(&format!("afterok:{b}")),
            "{show}"
        );
        assert!(show.contains("JobState=PENDING"), "{show}");
        // the point's resources reached Slurm
        let show = c.run("scontrol", &["show", "job", &a]);
        for want in [
            "TimeLimit=00:10:00",
            "Partition=debug",
            "NumTasks=1",
            "CPUs/Task=1",
            "MinMemoryNode=100M",
        ] {
            assert!(show.contains(want), "{want} not in:\n{show}");
        }
        let v = c.wait_status(&wf, 5, |_| true);
        assert!(
            report_job(&v).contains(&format!("slurm job {r} pending")),
            "{v:#}"
        );
        assert!(report_job(&v).contains("Dependency"), "{v:#}");
        // no accounting on this cluster: the states come from squeue and the records
        let sacct = c.cmd("sacct").args(["-j", &a]).output().unwrap();
        assert!(
            String::from_utf8_lossy(&sacct.stderr).contains("accounting storage is disabled"),
            "{sacct:?}"
        );
        let v = c.wait_status(&wf, 90, |v| v["report"] == "done");
        for i in 0..2 {
            assert!(job(&v, i).ends_with(" done"), "{v:#}");
            assert_eq!(stage(&v, i, "fit"), "done");
        }
        assert!(
            report_job(&v).contains(&format!("slurm job {r} done")),
            "{v:#}"
        );
        assert!(dir.path().join("ws/report/summary.md").is_file());
        let table = ok(c.shaker(&["status"], &wf));
        assert!(
            table.contains("job") && table.contains(&format!("{a} done")),
            "{table}"
        );
        // once Slurm has forgotten the jobs, the records still say done
        let t0 = std::time::Instant::now();
        while !c.run("squeue", &["-h", "-t", "all"]).trim().is_empty() {
            assert!(t0.elapsed().as_secs() < 30, "jobs not purged");
            std::thread::sleep(std::time::Duration::from_millis(500));
        }
        let v = c.wait_status(&wf, 1, |_| true);
        assert!(
            job(&v, 0).ends_with(" done") && report_job(&v).contains(" done"),
            "{v:#}"
        );
        // everything is done: nothing is submitted again
        let again = make(c, &wf);
        assert!(!again.contains("submitted"), "{again}");
        assert!(
            again.contains("gamma-20: done, nothing to submit"),
            "{again}"
        );
        assert!(again.contains("report: done, nothing to submit"), "{again}");
    });
}

#[test]
fn a_failed_point_shows_its_first_error_line_and_a_resubmission_submits_only_it() {
    with_cluster("a_failed_point", |c| {
        let dir = tempfile::tempdir().unwrap();
        let wf = workflow(
            dir.path(),
            "20.0, 40.0",
            "run_time = 0.2",
            "time_limit = \"10\"",
        );
        // a directory where gamma-40's analysis file goes: its spectra stage fails
        let blocker = dir.path().join("ws/points/gamma-40/analysis.h5");
        std::fs::create_dir_all(blocker.join("x")).unwrap();
        let out = make(c, &wf);
        let (a, b, r) = (
            job_id(&out, "gamma-20"),
            job_id(&out, "gamma-40"),
            job_id(&out, "report"),
        );
        let v = c.wait_status(&wf, 60, |v| {
            job(v, 0).ends_with(" done")
                && job(v, 1).ends_with(" failed")
                && report_job(v).contains(" cancelled")
        });
        assert_eq!(job(&v, 0), format!("{a} done"));
        assert_eq!(stage(&v, 1, "run"), "done", "{v:#}");
        assert_eq!(stage(&v, 1, "spectra"), "failed", "{v:#}");
        let detail = v["points"][1]["detail"].as_str().unwrap();
        let log =
            std::fs::read_to_string(dir.path().join(format!("ws/points/gamma-40/slurm-{b}.out")))
                .unwrap();
        let first = log
            .lines()
            .find(|l| l.contains("FAILED") || l.to_lowercase().contains("error"))
            .unwrap();
        assert!(first.contains("analysis.h5"), "{log}");
        assert!(
            detail.contains(&format!("slurm job {b}: {}", first.trim())),
            "{detail}\n{log}"
        );
        assert!(
            report_job(&v).contains(&format!("slurm job {r} cancelled")),
            "{v:#}"
        );
        let table = ok(c.shaker(&["status"], &wf));
        assert!(table.contains(&format!("{b} failed")), "{table}");

        // fixed: only gamma-40 is submitted, and its job runs only what is not done
        std::fs::remove_dir_all(&blocker).unwrap();
        let out = make(c, &wf);
        assert!(out.contains("gamma-20: done, nothing to submit"), "{out}");
        let b2 = job_id(&out, "gamma-40");
        assert!(out.contains(&format!("after {b2} succeed")), "{out}");
        let v = c.wait_status(&wf, 60, |v| v["report"] == "done");
        assert_eq!(job(&v, 1), format!("{b2} done"), "{v:#}");
        let log = std::fs::read_to_string(
            dir.path()
                .join(format!("ws/points/gamma-40/slurm-{b2}.out")),
        )
        .unwrap();
        assert!(log.contains("gamma-40 spectra done"), "{log}");
        assert!(log.contains("gamma-40 fit done"), "{log}");
        assert!(
            !log.contains("run done") && !log.contains("deck done"),
            "{log}"
        );
    });
}

#[test]
fn cancelled_and_timed_out_jobs_leave_their_points_resumable_from_the_checkpoint() {
    with_cluster("cancelled_and_timed_out_jobs", |c| {
        let root = tempfile::tempdir().unwrap();
        let sub = |n: &str| {
            let d = root.path().join(n);
            std::fs::create_dir_all(&d).unwrap();
            d
        };
        // a job past its time limit (1 min) with a run of several minutes (30 grains run at
        // ~1.5 M steps/s: 1000 s at the default step of ~1.8e-6 s is 5.6e8 steps)
        let wf_t = workflow(
            &sub("timeout"),
            "30.0",
            "run_time = 1000.0\nrestart_interval = 0.01",
            "time_limit = \"1\"",
        );
        let t = job_id(&make(c, &wf_t), "gamma-30");
        // a run of ~10 s, cancelled after its first checkpoints, against an uninterrupted one
        let run = "run_time = 2.0\nrestart_interval = 0.05";
        let wf_c = workflow(&sub("cancel"), "30.0", run, "time_limit = \"10\"");
        let wf_ref = workflow(&sub("ref"), "30.0", run, "");
        let reference =
            std::thread::spawn(move || ok(slurm_support::local(&["make", "run"], &wf_ref)));
        let job_c = job_id(&make(c, &wf_c), "gamma-30");
        let ck = root
            .path()
            .join("cancel/ws/points/gamma-30/run/checkpoint.dem");
        let v = c.wait_status(&wf_c, 60, |v| {
            ck.exists() && job(v, 0).ends_with(" running")
        });
        assert_eq!(stage(&v, 0, "run"), "running", "{v:#}");
        c.run("scancel", &[&job_c]);
        let v = c.wait_status(&wf_c, 30, |v| job(v, 0).ends_with(" cancelled"));
        assert_eq!(stage(&v, 0, "run"), "interrupted", "{v:#}");
        let detail = v["points"][0]["detail"].as_str().unwrap();
        assert!(
            detail.contains("a resubmission resumes the run from run/checkpoint.dem"),
            "{detail}"
        );
        // forgotten by Slurm (MinJobAge), the job's log still tells what happened
        let t0 = std::time::Instant::now();
        while c
            .run("squeue", &["-h", "-t", "all", "-j", &job_c])
            .contains(&job_c)
        {
            assert!(t0.elapsed().as_secs() < 30, "job {job_c} not purged");
            std::thread::sleep(std::time::Duration::from_millis(500));
        }
        let v = c.wait_status(&wf_c, 1, |_| true);
        assert_eq!(job(&v, 0), format!("{job_c} cancelled"), "{v:#}");

        let out = make(c, &wf_c);
        let c2 = job_id(&out, "gamma-30");
        let v = c.wait_status(&wf_c, 90, |v| v["report"] == "done");
        assert_eq!(job(&v, 0), format!("{c2} done"), "{v:#}");
        let log = std::fs::read_to_string(
            root.path()
                .join(format!("cancel/ws/points/gamma-30/slurm-{c2}.out")),
        )
        .unwrap();
        assert!(log.contains("gamma-30 run resumes from"), "{log}");
        reference.join().unwrap();
        let (got, want) = (
            omega(&root.path().join("cancel/ws"), "gamma-30"),
            omega(&root.path().join("ref/ws"), "gamma-30"),
        );
        assert_eq!(got.len(), want.len());
        assert!(
            got == want,
            "the resumed run differs from the uninterrupted one"
        );

        let v = c.wait_status(&wf_t, 180, |v| job(v, 0).ends_with(" timed out"));
        assert_eq!(job(&v, 0), format!("{t} timed out"));
        let detail = v["points"][0]["detail"].as_str().unwrap();
        assert!(
            detail.contains(
                "past its time limit 1 min; a resubmission resumes the run from run/checkpoint.dem"
            ),
            "{detail}"
        );
        assert!(root
            .path()
            .join("timeout/ws/points/gamma-30/run/checkpoint.dem")
            .is_file());
        let table = ok(c.shaker(&["status"], &wf_t));
        assert!(table.contains(&format!("{t} timed out")), "{table}");
    });
}

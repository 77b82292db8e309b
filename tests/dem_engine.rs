//! The native engine end to end on a small bed (from workflows/ci.toml, shortened): series
//! written, the same seed gives bitwise-identical output, 1 and 2 threads agree bitwise, and a
//! run resumed from a checkpoint equals the uninterrupted run.

use shaker::config::{self, LoadedWorkflow, Point};
use shaker::dem::{checkpoint, Simulation};
use shaker::engine::native::{self, Native};
use shaker::engine::{Engine, RunOptions};
use shaker::store::Provenance;
use std::path::Path;

fn workflow(dir: &Path, extra_run: &str) -> LoadedWorkflow {
    let src =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("workflows/ci.toml"))
            .expect("ci.toml");
    // shorten: keep the [run] table's keys we override out of the copy
    let mut out = String::new();
    let mut in_run = false;
    for line in src.lines() {
        if line.starts_with('[') {
            in_run = line.trim() == "[run]";
            out += line;
            out += "\n";
            if in_run {
                out += extra_run;
                out += "\n";
            }
            continue;
        }
        let key = line.split('=').next().unwrap_or("").trim();
        if in_run
            && [
                "settle_time",
                "run_time",
                "n_grains",
                "restart_interval",
                "mpi_ranks",
                "dump_interval",
            ]
            .contains(&key)
        {
            continue;
        }
        if line.trim_start().starts_with("gamma") {
            out += "gamma = 40.0\n";
            continue;
        }
        out += line;
        out += "\n";
    }
    let path = dir.join("wf.toml");
    std::fs::write(&path, out).expect("write");
    config::load(&path).expect("valid workflow")
}

fn point(w: &LoadedWorkflow) -> Point {
    w.points().expect("points").remove(0)
}

const RUN: &str = "n_grains = 120\nsettle_time = 0.01\nrun_time = 0.004\n";

fn prov() -> Provenance {
    Provenance::now().with_engine("native", "test")
}

/// Every series of a file, by name, as bits (and the root provenance).
fn series_bits(path: &Path) -> Vec<(String, Vec<u64>)> {
    let f = hdf5::File::open(path).expect("open series");
    let mut names = f
        .group("series")
        .expect("series")
        .member_names()
        .expect("names");
    names.sort();
    names
        .into_iter()
        .map(|n| {
            let s = shaker::store::read_series(path, &n).expect("series");
            (n, s.values.iter().map(|x| x.to_bits()).collect())
        })
        .collect()
}

#[test]
fn same_seed_same_bits_and_threads_do_not_matter() {
    let dir = tempfile::tempdir().expect("tmp");
    let w1 = workflow(
        dir.path(),
        &format!("{RUN}mpi_ranks = 1\ndump_interval = 0.002"),
    );
    let p1 = point(&w1);
    let out = Native::default()
        .run(&w1, &p1, &dir.path().join("a"), &RunOptions::default())
        .expect("run a");
    let a = shaker::store::read_series(&out.series_file, "omega").expect("omega");
    assert_eq!(a.values.len(), 40);
    assert!(a.values.iter().all(|v| v.is_finite()));
    assert!(a.values.iter().any(|v| *v != 0.0), "bed did not move");
    assert_eq!(a.meta.units, "rad/s");
    assert_eq!(a.meta.dt, p1.config.run.output_interval);
    assert_eq!(a.meta.t0, p1.config.run.settle_time);
    let zw = shaker::store::read_series(&out.series_file, "z_wall").expect("z_wall");
    assert_eq!(zw.meta.units, "m");
    let amp = p1.derived().amplitude;
    assert!(zw.values.iter().all(|z| z.abs() <= amp * (1.0 + 1e-12)));
    // provenance as for every file the tool writes; no in-progress file is left behind
    let pv = shaker::store::Provenance::read(&hdf5::File::open(&out.series_file).expect("open"))
        .expect("provenance");
    assert_eq!(pv.engine, "native");
    assert_eq!(pv.workflow_hash, w1.hash());
    assert_eq!(pv.config_hash, p1.config_hash());
    assert!(!shaker::store::partial_path(&out.series_file).exists());
    // the dump is LAMMPS text: header and one line per grain per snapshot (t_s, t_s + 2 ms, t_s + 4 ms)
    let dump = std::fs::read_to_string(dir.path().join("a").join(native::DUMP_FILE)).expect("dump");
    assert_eq!(dump.matches("ITEM: TIMESTEP").count(), 2);
    assert!(dump.contains("ITEM: ATOMS id type radius x y z vx vy vz"));
    // same seed again, and with 2 threads
    let r1 = native::run_point(
        &p1,
        &dir.path().join("b"),
        &RunOptions::default(),
        "t",
        &prov(),
    )
    .expect("run b");
    let w2 = workflow(dir.path(), &format!("{RUN}mpi_ranks = 2"));
    let p2 = point(&w2);
    let r2 = native::run_point(
        &p2,
        &dir.path().join("c"),
        &RunOptions::default(),
        "t",
        &prov(),
    )
    .expect("run c");
    let b1 = series_bits(r1.series_file.as_ref().expect("b file"));
    let b2 = series_bits(r2.series_file.as_ref().expect("c file"));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let omega = b1
        .iter()
        .find(|s| s.0 == "omega")
        .expect("omega in the file");
    assert_eq!(bits(&a.values), omega.1);
    assert_eq!(b1, b2, "1 and 2 threads differ");
}

#[test]
fn resumed_run_equals_uninterrupted_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let w = workflow(
        dir.path(),
        &format!("{RUN}restart_interval = 0.003\ndump_interval = 0.001"),
    );
    let p = point(&w);
    let tag = native::checkpoint_tag(&p);
    let full_dir = dir.path().join("full");
    let full =
        native::run_point(&p, &full_dir, &RunOptions::default(), &tag, &prov()).expect("full run");
    let full_series = series_bits(full.series_file.as_ref().expect("file"));
    // omega, omega_i, z_wall, ke, bed_height (no blade)
    assert_eq!(full_series.len(), 5);
    assert!(full_series.iter().all(|(_, v)| v.len() == 40));
    // the run left checkpoints behind (the last at 0.012 s); resuming from it must reproduce
    // the end state and every sample bit for bit
    assert!(full_dir.join(native::CHECKPOINT_FILE).exists());
    let dump_full = std::fs::read_to_string(full_dir.join(native::DUMP_FILE)).expect("dump");
    assert_eq!(dump_full.matches("ITEM: TIMESTEP").count(), 4);
    let resume = RunOptions {
        resume: true,
        progress: false,
        bar: None,
    };
    let resumed = native::run_point(&p, &full_dir, &resume, &tag, &prov()).expect("resumed run");
    assert_eq!(
        full_series,
        series_bits(resumed.series_file.as_ref().expect("file"))
    );
    // the dump was cut back to the checkpoint and continued: the same file
    let dump_resumed = std::fs::read_to_string(full_dir.join(native::DUMP_FILE)).expect("dump");
    assert_eq!(dump_full, dump_resumed);
    assert_eq!(full.sim.state, resumed.sim.state);
    assert_eq!(full.sim.nbr.hist, resumed.sim.nbr.hist);

    // a run killed after its second checkpoint (t = 0.006 s, settling) leaves no series.h5,
    // only the in-progress file; resuming it loses nothing
    let kill_dir = dir.path().join("killed");
    let killed = native::run_point_limited(
        &p,
        &kill_dir,
        &RunOptions::default(),
        &tag,
        &prov(),
        native::RunLimits {
            stop_after_checkpoints: Some(2),
            ..Default::default()
        },
    )
    .expect("killed run");
    assert!(killed.series_file.is_none());
    assert_eq!(killed.sim.step, 6_000);
    let target = kill_dir.join(shaker::engine::SERIES_FILE);
    assert!(!target.exists(), "a partial run must not leave series.h5");
    assert!(shaker::store::partial_path(&target).exists());
    let res = native::run_point(&p, &kill_dir, &resume, &tag, &prov()).expect("resume killed");
    assert_eq!(full_series, series_bits(&target));
    assert_eq!(full.sim.state, res.sim.state);
    assert_eq!(
        dump_full,
        std::fs::read_to_string(kill_dir.join(native::DUMP_FILE)).expect("dump")
    );
    // killed during shaking (fourth checkpoint, 0.012 s: 21 samples in the file; a real crash
    // may have flushed more after it): the resumed file is cut back and continued exactly
    let kill2 = dir.path().join("killed2");
    let k2 = native::run_point_limited(
        &p,
        &kill2,
        &RunOptions::default(),
        &tag,
        &prov(),
        native::RunLimits {
            stop_after_checkpoints: Some(4),
            ..Default::default()
        },
    )
    .expect("killed run 2");
    assert_eq!(k2.samples, 21);
    assert_eq!(k2.sim.step, 12_000);
    // simulate samples written after the checkpoint by the crashed process
    {
        let f = hdf5::File::open_rw(shaker::store::partial_path(&kill2.join("series.h5")))
            .expect("partial");
        let ds = f.dataset("series/omega").expect("omega");
        ds.resize(25).expect("grow");
        ds.write_slice(&[9.0; 4][..], 21..25).expect("junk");
    }
    native::run_point(&p, &kill2, &resume, &tag, &prov()).expect("resume killed 2");
    assert_eq!(full_series, series_bits(&kill2.join("series.h5")));

    // and the checkpoint refuses another configuration
    let mut sim2 =
        Simulation::new(full.sim.params.clone(), full.sim.state.clone(), 0.0).expect("sim");
    let err =
        checkpoint::load(&full_dir.join(native::CHECKPOINT_FILE), &mut sim2, "other").unwrap_err();
    assert!(err.contains("another run configuration"), "{err}");
}

/// A finished run extended to a longer run time (`shaker report --validate --resume` with a
/// longer `--run-time`) continues from its last checkpoint and equals the longer run made in
/// one go, bit for bit; a checkpoint of a run of another length than the one named, or of a
/// longer run, is not taken.
#[test]
fn a_run_extended_to_a_longer_run_time_equals_the_longer_run() {
    let dir = tempfile::tempdir().expect("tmp");
    let w = workflow(
        dir.path(),
        "n_grains = 120\nsettle_time = 0.01\nrun_time = 0.004\nrestart_interval = 0.003",
    );
    let short = point(&w);
    let mut long = short.clone();
    long.config.run.run_time = 0.009;
    let quiet = RunOptions::default();
    let resume = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    let whole = Native::default()
        .run(&w, &long, &dir.path().join("whole"), &quiet)
        .expect("the long run");
    let ext_dir = dir.path().join("extended");
    Native::default()
        .run(&w, &short, &ext_dir, &quiet)
        .expect("the short run");
    // the short run's checkpoint is taken for an extension of it, and only of it
    let (step, extends) = Native::default()
        .resumable(&long, &ext_dir, Some(0.004))
        .expect("resumable");
    assert_eq!((step, extends), (12_000, Some(0.004)));
    assert!(Native::default()
        .resumable(&long, &ext_dir, Some(0.005))
        .is_err());
    assert!(Native::default().resumable(&long, &ext_dir, None).is_err());
    let shorter = {
        let mut q = short.clone();
        q.config.run.run_time = 0.002;
        q
    };
    assert!(Native::default()
        .resumable(&shorter, &ext_dir, Some(0.004))
        .is_err());
    let extended = Native {
        extends_run_time: extends,
        ..Native::default()
    }
    .run(&w, &long, &ext_dir, &resume)
    .expect("the extension");
    let (a, b) = (
        series_bits(&whole.series_file),
        series_bits(&extended.series_file),
    );
    assert!(a.iter().all(|(_, v)| v.len() == 90), "{:?}", a[0].1.len());
    assert_eq!(a, b);
    // and the extended run's own checkpoint is now the long run's
    assert_eq!(
        Native::default()
            .resumable(&long, &ext_dir, None)
            .map(|r| r.1),
        Ok(None)
    );
}

/// A run interrupted at a checkpoint is continued, not started over, by a run of the same
/// point with a shorter or a longer run time (its progress record names the interrupted run's
/// length, its checkpoint's tag confirms it), and equals that run made in one go, bit for bit;
/// a checkpoint beyond the shorter run's end is refused, in words.
#[test]
fn an_interrupted_run_continues_as_a_shorter_or_a_longer_one() {
    let dir = tempfile::tempdir().expect("tmp");
    let w = workflow(
        dir.path(),
        "n_grains = 120\nsettle_time = 0.01\nrun_time = 0.009\nrestart_interval = 0.003",
    );
    let long = point(&w);
    let with_run_time = |t: f64| {
        let mut q = long.clone();
        q.config.run.run_time = t;
        q
    };
    let quiet = RunOptions::default();
    let resume = RunOptions {
        resume: true,
        ..RunOptions::default()
    };
    // the long run stopped after its fourth checkpoint (t = 0.012 s, 2 ms into shaking)
    let cut = |name: &str| {
        let d = dir.path().join(name);
        let r = native::run_point_limited(
            &long,
            &d,
            &quiet,
            &Native::default().tag(&long),
            &native::provenance(&w, &long, &native::engine_version()),
            native::RunLimits {
                stop_after_checkpoints: Some(4),
                ..Default::default()
            },
        )
        .expect("the interrupted long run");
        assert!(r.series_file.is_none() && r.sim.step == 12_000);
        d
    };
    for (t, samples) in [(0.004, 40), (0.012, 120)] {
        let other = with_run_time(t);
        let whole = Native::default()
            .run(&w, &other, &dir.path().join(format!("whole-{t}")), &quiet)
            .expect("the run in one go");
        let d = cut(&format!("cut-{t}"));
        let (step, extends) = Native::default()
            .resumable(&other, &d, None)
            .expect("resumable");
        assert_eq!((step, extends), (12_000, Some(0.009)));
        let continued = Native {
            extends_run_time: extends,
            ..Native::default()
        }
        .run(&w, &other, &d, &resume)
        .expect("the continued run");
        let (a, b) = (
            series_bits(&whole.series_file),
            series_bits(&continued.series_file),
        );
        assert!(
            a.iter().all(|(_, v)| v.len() == samples),
            "{t}: {}",
            a[0].1.len()
        );
        assert_eq!(a, b, "{t}");
    }
    // a run that ends before the checkpoint (1 ms of shaking: last step 10 950) cannot
    // continue from it
    let d = cut("cut2");
    let err = Native::default()
        .resumable(&with_run_time(0.001), &d, None)
        .unwrap_err();
    assert!(err.contains("beyond this run's last step"), "{err}");
}

#[test]
fn interrupted_library_run_resumes_bit_for_bit() {
    // a grain bed mid-flight: checkpoint at an arbitrary step, restore into a fresh simulation
    let dir = tempfile::tempdir().expect("tmp");
    let w = workflow(dir.path(), RUN);
    let p = point(&w);
    let params = native::dem_params(&p).expect("params");
    let state = native::initial_state(&p, &params).expect("state");
    let mut a = Simulation::new(params.clone(), state.clone(), 0.0).expect("a");
    a.run(3_337).expect("run");
    let ck = dir.path().join("ck.dem");
    checkpoint::save(&ck, &a, "x", &[&[1.5, 2.5]]).expect("save");
    a.run(2_000).expect("run");
    let mut b = Simulation::new(params, state, 0.0).expect("b");
    let extra = checkpoint::load(&ck, &mut b, "x").expect("load");
    assert_eq!(extra, vec![vec![1.5, 2.5]]);
    assert_eq!(b.step, 3_337);
    b.run(2_000).expect("run");
    assert_eq!(a.state, b.state);
    assert_eq!(a.nbr.pairs, b.nbr.pairs);
    assert_eq!(a.nbr.hist, b.nbr.hist);
    assert_eq!(a.wall_hist, b.wall_hist);
    // a corrupted checkpoint is refused with the file named
    let mut bytes = std::fs::read(&ck).expect("read");
    bytes[100] ^= 1;
    std::fs::write(&ck, bytes).expect("write");
    let err = checkpoint::load(&ck, &mut b, "x").unwrap_err();
    assert!(err.contains("ck.dem") && err.contains("checksum"), "{err}");
}

#[test]
fn reordering_grains_changes_storage_not_physics() {
    // same bed with and without the cell-order re-sort: over a short stretch (before chaos
    // amplifies rounding differences) every grain, found by id, is where it should be
    let dir = tempfile::tempdir().expect("tmp");
    let w = workflow(dir.path(), RUN);
    let p = point(&w);
    let params = native::dem_params(&p).expect("params");
    let state = native::initial_state(&p, &params).expect("state");
    let mut a = Simulation::new(params.clone(), state.clone(), 0.0).expect("a");
    let mut plain = params;
    plain.reorder = false;
    let mut b = Simulation::new(plain, state, 0.0).expect("b");
    a.run(6_000).expect("a");
    b.run(6_000).expect("b");
    assert!(a.nbr.builds > 2, "no rebuild happened");
    assert_ne!(a.state.id, b.state.id, "the grains were not reordered");
    for (ia, &id) in a.state.id.iter().enumerate() {
        let ib = b.state.id.iter().position(|&x| x == id).expect("id");
        for k in 0..3 {
            assert!(
                (a.state.x[ia][k] - b.state.x[ib][k]).abs() < 1e-12,
                "grain {id}"
            );
            assert!(
                (a.state.v[ia][k] - b.state.v[ib][k]).abs() < 1e-9,
                "grain {id}"
            );
        }
    }
}

#[test]
fn checkpoint_tag_follows_the_run_not_the_analysis() {
    let dir = tempfile::tempdir().expect("tmp");
    let w = workflow(dir.path(), RUN);
    let p = point(&w);
    let tag = native::checkpoint_tag(&p);
    // the analysis and the fit are not read by the run: a checkpoint survives their change
    let mut q = p.clone();
    q.config.fit.fmin *= 2.0;
    q.config.analysis.nperseg *= 2;
    assert_ne!(p.config_hash(), q.config_hash());
    assert_eq!(tag, native::checkpoint_tag(&q));
    // the drive, the run settings, the seed and the sampled ring are
    let mut r = p.clone();
    r.config.drive.frequency *= 1.01;
    assert_ne!(tag, native::checkpoint_tag(&r));
    let mut r = p.clone();
    r.config.run.timestep = Some(r.config.run.timestep.unwrap_or(1e-6) * 0.5);
    assert_ne!(tag, native::checkpoint_tag(&r));
    let mut r = p.clone();
    r.seed ^= 1;
    assert_ne!(tag, native::checkpoint_tag(&r));
    let mut r = p.clone();
    r.config.analysis.omega_ring = Some([0.01, 0.04]);
    assert_ne!(tag, native::checkpoint_tag(&r));
}

//! The kinetic-energy and bed-height series each engine writes to series.h5 (`ke`, J;
//! `bed_height`, m) equal an independent computation from the dumps of the same run:
//! KE = sum (1/2) m |v|^2 + (1/2)(2/5) m r^2 |w|^2 (container frame, m = rho (4/3) pi r^3),
//! height = mean z - floor top. LAMMPS and LIGGGHTS: binary dump (x, v) and spin dump
//! (radius, omega) at every dump step; native (its dump has no spins): the height and the
//! translational part at every dump step, and the full KE at the last sample from the final
//! in-memory state. ci.toml's bed (150 grains, Gamma = 20), 5 ms of shaking.

use shaker::config::{self, LoadedWorkflow, Point};
use shaker::dump::{self, Snapshot};
use shaker::engine::Engine;
use shaker::store::{read_series, Series};
use std::path::Path;

const DIAMETER: f64 = 4e-3;
const DENSITY: f64 = 7850.0;
const FLOOR_TOP: f64 = 0.002;
const TIMESTEP: f64 = 1e-6;

fn workflow(dir: &Path) -> (LoadedWorkflow, Point) {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"))
        .unwrap()
        .replace("run_time = 0.05", "run_time = 0.005\ndump_interval = 5e-4");
    assert!(text.contains("dump_interval"));
    let path = dir.join("wf.toml");
    std::fs::write(&path, &text).unwrap();
    let w = config::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let p = w.points().unwrap_or_else(|e| panic!("{e}"));
    (w, p[0].clone())
}

fn mass(r: f64) -> f64 {
    DENSITY * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// (translational KE, height) of a snapshot with grains of radius `r`.
fn trans_and_height(s: &Snapshot, radius: &[f64]) -> (f64, f64) {
    let (vx, vy, vz) = (
        s.column("vx").unwrap(),
        s.column("vy").unwrap(),
        s.column("vz").unwrap(),
    );
    let z = s.column("z").unwrap();
    let ke = (0..vx.len())
        .map(|i| 0.5 * mass(radius[i]) * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]))
        .sum();
    (ke, z.iter().sum::<f64>() / z.len() as f64 - FLOOR_TOP)
}

/// Value of a series at `step` (the sample k with t0 + k dt = step * TIMESTEP), if sampled.
fn at_step(s: &Series, step: u64) -> Option<f64> {
    let k = (step as f64 * TIMESTEP - s.meta.t0) / s.meta.dt;
    let kr = k.round();
    ((k - kr).abs() < 1e-6 && kr >= 0.0)
        .then(|| s.values.get(kr as usize).copied())
        .flatten()
}

fn close(a: f64, b: f64, rel: f64, what: &str) {
    assert!(
        (a - b).abs() <= rel * b.abs().max(1e-300),
        "{what}: series {a:e} vs dump {b:e}"
    );
}

/// Compare an external engine's series with its position dump and spin dump.
fn check_external(out: &Path, pos: Vec<Snapshot>, spin: Vec<Snapshot>, n_grains: usize) {
    let ke = read_series(out, "ke").unwrap();
    let h = read_series(out, "bed_height").unwrap();
    assert_eq!(ke.meta.units, "J");
    assert_eq!(h.meta.units, "m");
    assert_eq!(pos.len(), spin.len());
    let mut compared = 0;
    for (mut p, mut w) in pos.into_iter().zip(spin) {
        assert_eq!(p.timestep, w.timestep);
        assert_eq!(p.natoms(), n_grains);
        p.sort_by_id();
        w.sort_by_id();
        let r = w.column("radius").unwrap();
        assert!(r.iter().all(|r| (r - DIAMETER / 2.0).abs() < 1e-15));
        let (wx, wy, wz) = (
            w.column("omegax").unwrap(),
            w.column("omegay").unwrap(),
            w.column("omegaz").unwrap(),
        );
        let rot: f64 = (0..r.len())
            .map(|i| {
                0.2 * mass(r[i]) * r[i] * r[i] * (wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i])
            })
            .sum();
        let (tr, height) = trans_and_height(&p, &r);
        let (Some(k), Some(hs)) = (at_step(&ke, p.timestep), at_step(&h, p.timestep)) else {
            continue;
        };
        assert!(rot > 0.0 && tr > 0.0);
        close(k, tr + rot, 1e-9, &format!("KE at step {}", p.timestep));
        close(hs, height, 1e-9, &format!("height at step {}", p.timestep));
        compared += 1;
    }
    assert!(compared >= 9, "{compared} snapshots compared");
}

#[test]
fn lammps_ke_and_height_equal_the_dump() {
    let tmp = tempfile::tempdir().unwrap();
    let (w, p) = workflow(tmp.path());
    let mut e = shaker::engine::lammps::Lammps::new(&w.workflow.engines);
    e.deck.text_dump = true;
    let dir = tmp.path().join("lammps");
    let out = e
        .run(&w, &p, &dir, &Default::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let pos = dump::read_file(&dir.join("dump.0.bin"), None)
        .into_result()
        .unwrap();
    let spin = dump::read_file(&dir.join("spin.0.txt"), None)
        .into_result()
        .unwrap();
    check_external(&out.series_file, pos, spin, 150);
}

#[test]
fn liggghts_ke_and_height_equal_the_dump() {
    use shaker::deck::liggghts::{DUMP_BIN, DUMP_COLUMNS, SPIN_TXT};
    let tmp = tempfile::tempdir().unwrap();
    let (w, mut p) = workflow(tmp.path());
    p.config.run.engine = shaker::config::EngineKind::Liggghts;
    let mut e = shaker::engine::liggghts::Liggghts::new(&w.workflow.engines);
    e.deck.text_dump = true;
    let dir = tmp.path().join("liggghts");
    let out = e
        .run(&w, &p, &dir, &Default::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    let cols: Vec<String> = DUMP_COLUMNS.iter().map(|c| c.to_string()).collect();
    let pos = dump::read_file(&dir.join(DUMP_BIN), Some(&cols))
        .into_result()
        .unwrap();
    let spin = dump::read_file(&dir.join(SPIN_TXT), None)
        .into_result()
        .unwrap();
    check_external(&out.series_file, pos, spin, 150);
}

#[test]
fn native_ke_and_height_equal_the_dump_and_the_final_state() {
    use shaker::engine::native::{provenance, run_point, DUMP_FILE};
    let tmp = tempfile::tempdir().unwrap();
    let (w, p) = workflow(tmp.path());
    let dir = tmp.path().join("native");
    let report = run_point(
        &p,
        &dir,
        &Default::default(),
        "t",
        &provenance(&w, &p, "test"),
    )
    .unwrap();
    let series_file = report.series_file.expect("finished run");
    let sim = report.sim;
    let ke = read_series(&series_file, "ke").unwrap();
    let h = read_series(&series_file, "bed_height").unwrap();
    assert_eq!(ke.values.len(), report.samples);
    let snaps = dump::read_file(&dir.join(DUMP_FILE), None)
        .into_result()
        .unwrap();
    let radius = vec![DIAMETER / 2.0; 150];
    let mut compared = 0;
    for s in &snaps {
        let (tr, height) = trans_and_height(s, &radius);
        let (Some(k), Some(hs)) = (at_step(&ke, s.timestep), at_step(&h, s.timestep)) else {
            continue;
        };
        // the text dump's %.10g-or-better positions and velocities
        close(hs, height, 1e-8, &format!("height at step {}", s.timestep));
        assert!(
            k > tr * (1.0 - 1e-8),
            "step {}: KE {k} below its translational part {tr}",
            s.timestep
        );
        compared += 1;
    }
    assert!(compared >= 9, "{compared} snapshots compared");
    // the full KE of the last sample from the final state (the loop stops at the last sample)
    let st = &sim.state;
    let full: f64 = (0..st.len())
        .map(|i| {
            let (v, o, m, r) = (st.v[i], st.omega[i], st.mass[i], st.radius[i]);
            0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
                + 0.2 * m * r * r * (o[0] * o[0] + o[1] * o[1] + o[2] * o[2])
        })
        .sum();
    close(*ke.values.last().unwrap(), full, 1e-12, "native final KE");
    let zm = st.x.iter().map(|x| x[2]).sum::<f64>() / st.len() as f64 - FLOOR_TOP;
    close(*h.values.last().unwrap(), zm, 1e-12, "native final height");
    assert!((mass(DIAMETER / 2.0) - st.mass[0]).abs() < 1e-12 * st.mass[0]);
}

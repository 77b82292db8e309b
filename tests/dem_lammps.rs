//! The native DEM against the real LAMMPS (`lmp`, Debian 20220106 = stable 29Sep2021) on two-
//! and few-sphere setups: the decks in `tests/lammps/` are run with the same initial state and
//! time step, and every dumped position, velocity and spin must agree to 1e-8 relative.
//!
//! Alignment: LAMMPS step k is native step k (both start at t = 0 with forces computed once in
//! a setup pass without history update; velocity Verlet as `fix nve/sphere`). Damping: LAMMPS
//! `tsuji` with input e_in is native `Damping::tsuji_from_input(e_in)`. Walls: LAMMPS's wall
//! E* is Ew/(2(1-nu)) and its Mindlin coefficient is given below; the torque lever of its walls
//! is the full radius (`wall_lever_overlap = 0`). Set SHAKER_LMP to use another binary.

mod dem_support;
use dem_support::*;
use shaker::dem::contact::damping::Damping;
use shaker::dem::{ContactLaw, Container, Drive, Simulation};
use std::path::Path;

type Snap = (u64, Vec<[f64; 9]>);

fn lmp() -> String {
    std::env::var("SHAKER_LMP").unwrap_or_else(|_| "lmp".into())
}

/// Run a deck from tests/lammps with `vars`, return its dump snapshots.
fn run_lammps(deck: &str, vars: &[(&str, String)], extra_files: &[(&str, &str)]) -> Vec<Snap> {
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, text) in extra_files {
        std::fs::write(dir.path().join(name), text).expect("write");
    }
    let deck_path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/lammps")
        .join(deck);
    let mut cmd = shaker::spawn::command(lmp());
    cmd.current_dir(dir.path())
        .arg("-in")
        .arg(&deck_path)
        .args(["-log", "log.lammps", "-screen", "none"]);
    for (k, v) in vars {
        cmd.args(["-var", k, v]);
    }
    cmd.args(["-var", "dump", "dump.txt"]);
    let out = cmd.output().unwrap_or_else(|e| {
        panic!(
            "cannot run {} ({e}); install LAMMPS or set SHAKER_LMP",
            lmp()
        )
    });
    let log = std::fs::read_to_string(dir.path().join("log.lammps")).unwrap_or_default();
    assert!(
        out.status.success(),
        "lmp failed: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        log
    );
    let text = std::fs::read_to_string(dir.path().join("dump.txt")).expect("dump");
    parse_dump(&text)
}

fn parse_dump(text: &str) -> Vec<Snap> {
    let mut snaps = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step: u64 = lines.next().expect("step").trim().parse().expect("step");
            lines.next();
            let n: usize = lines.next().expect("n").trim().parse().expect("n");
            for _ in 0..5 {
                lines.next();
            }
            let mut rows = Vec::new();
            for _ in 0..n {
                let v: Vec<f64> = lines
                    .next()
                    .expect("row")
                    .split_whitespace()
                    .map(|s| s.parse().expect("num"))
                    .collect();
                let mut r = [0.0; 9];
                r.copy_from_slice(&v[1..10]);
                rows.push(r);
            }
            snaps.push((step, rows));
        }
    }
    snaps
}

/// Advance `sim` through the snapshots and compare; returns the worst relative deviation.
fn compare(sim: &mut Simulation, snaps: &[Snap]) -> f64 {
    let scale = |k: usize| {
        snaps
            .iter()
            .flat_map(|(_, rows)| {
                rows.iter()
                    .map(move |r| r[k..k + 3].iter().map(|a| a * a).sum::<f64>().sqrt())
            })
            .fold(0.0, f64::max)
    };
    let (sx, sv, sw) = (scale(0), scale(3), scale(6));
    let mut worst: f64 = 0.0;
    for (step, rows) in snaps {
        sim.run(step - sim.step).expect("native run");
        for (i, r) in rows.iter().enumerate() {
            let s = &sim.state;
            let native = [s.x[i], s.v[i], s.omega[i]].concat();
            for k in 0..9 {
                let sc = [sx, sv, sw][k / 3];
                let d = if sc > 0.0 {
                    (native[k] - r[k]).abs() / sc
                } else {
                    (native[k] - r[k]).abs()
                };
                assert!(
                    d < 1e-8,
                    "step {step}, grain {}, component {k}: native {} vs lammps {} (rel {d:e})",
                    i + 1,
                    native[k],
                    r[k]
                );
                worst = worst.max(d);
            }
        }
    }
    worst
}

fn pair_case(atoms: &[([f64; 3], [f64; 3], [f64; 3])], nrun: u64) {
    let (e_in, mu, dt) = (0.7, 0.5, 1e-7);
    let mut data = String::new();
    for (x, _, _) in atoms {
        data += &format!(
            "create_atoms 1 single {:e} {:e} {:e} units box\n",
            x[0], x[1], x[2]
        );
    }
    data += "set atom * diameter 0.004\nset atom * density 7800\n";
    for (i, (_, v, w)) in atoms.iter().enumerate() {
        data += &format!(
            "set atom {} vx {:e} vy {:e} vz {:e}\n",
            i + 1,
            v[0],
            v[1],
            v[2]
        );
        data += &format!(
            "set atom {} omega {:e} {:e} {:e}\n",
            i + 1,
            w[0],
            w[1],
            w[2]
        );
    }
    let vars = [
        ("data", "atoms.in".to_string()),
        ("E", format!("{E:e}")),
        ("e", format!("{e_in}")),
        ("mu", format!("{mu}")),
        ("dt", format!("{dt:e}")),
        ("nrun", format!("{nrun}")),
        ("every", "50".to_string()),
    ];
    let snaps = run_lammps("pair.in", &vars, &[("atoms.in", &data)]);
    assert!(snaps.len() as u64 == nrun / 50 + 1);
    let mut p = params(
        dt,
        mu,
        Damping::tsuji_from_input(e_in),
        Container::none(),
        Drive::gravity(0.0),
    );
    p.pair = ContactLaw::pair(E, NU, mu, Damping::tsuji_from_input(e_in));
    let mut s = dem_support::sim(p, &[]);
    let mut st = shaker::dem::State::default();
    for (x, v, w) in atoms {
        st.push(*x, *v, *w, R, 7800.0);
    }
    s = Simulation::new(s.params.clone(), st, 0.0).expect("setup");
    let worst = compare(&mut s, &snaps);
    eprintln!("worst relative deviation from LAMMPS: {worst:e}");
    // the run really had contacts: count the pairs that touched in some snapshot
    let mut touched = std::collections::BTreeSet::new();
    for (_, rows) in &snaps {
        for i in 0..rows.len() {
            for j in i + 1..rows.len() {
                let d2: f64 = (0..3).map(|k| (rows[i][k] - rows[j][k]).powi(2)).sum();
                if d2 < (2.0 * R).powi(2) {
                    touched.insert((i, j));
                }
            }
        }
    }
    assert!(
        touched.len() >= atoms.len() - 1,
        "only {} pairs touched: {touched:?}",
        touched.len()
    );
}

#[test]
fn oblique_spinning_pair_matches_lammps() {
    pair_case(
        &[
            ([0.010, 0.020, 0.030], [0.5, 0.0, 0.0], [30.0, -20.0, 50.0]),
            (
                [0.0132, 0.0224, 0.0312],
                [-0.5, 0.0, 0.0],
                [-10.0, 40.0, -60.0],
            ),
        ],
        4000,
    );
}

#[test]
fn four_sphere_cluster_matches_lammps() {
    pair_case(
        &[
            ([0.010, 0.020, 0.030], [0.5, 0.0, 0.0], [30.0, -20.0, 50.0]),
            (
                [0.0132, 0.0224, 0.0312],
                [-0.5, 0.0, 0.0],
                [-10.0, 40.0, -60.0],
            ),
            (
                [0.0116, 0.0262, 0.0306],
                [0.0, -0.6, 0.0],
                [5.0, 0.0, -20.0],
            ),
            ([0.0100, 0.0200, 0.0341], [0.5, 0.0, -1.0], [0.0, 15.0, 0.0]),
        ],
        6000,
    );
}

fn wall_case(vx: f64, vz: f64, wy: f64, mu: f64) -> f64 {
    let (e_in, dt, nrun) = (0.7, 1e-7, 4000u64);
    // the wall modulus LAMMPS is given; its walls use E* = Ew/(2(1-nu))
    let ew = E;
    let z0 = R + 1e-5;
    let vars = [
        ("z0", format!("{z0:e}")),
        ("vx", format!("{vx:e}")),
        ("vz", format!("{vz:e}")),
        ("wy", format!("{wy:e}")),
        ("E", format!("{E:e}")),
        ("Ew", format!("{ew:e}")),
        ("e", format!("{e_in}")),
        ("mu", format!("{mu}")),
        ("dt", format!("{dt:e}")),
        ("nrun", format!("{nrun}")),
        ("every", "50".to_string()),
    ];
    let snaps = run_lammps("wall.in", &vars, &[]);
    let mut p = params(
        dt,
        mu,
        Damping::tsuji_from_input(e_in),
        Container::floor_only(),
        Drive::gravity(9.81),
    );
    p.wall = ContactLaw {
        e_star: ew / (2.0 * (1.0 - NU)),
        kt_coeff: ew * (2.0 - NU) * (1.0 + NU) / 4.0,
        friction: mu,
        damping: Damping::tsuji_from_input(e_in),
    };
    p.wall_lever_overlap = 0.0;
    let mut st = shaker::dem::State::default();
    st.push([0.0, 0.0, z0], [vx, 0.0, vz], [0.0, wy, 0.0], R, 7800.0);
    let mut s = Simulation::new(p, st, 0.0).expect("setup");
    // the bounce happened
    let last = &snaps.last().expect("snap").1[0];
    assert!(last[5] > 0.0, "no rebound in the LAMMPS run");
    compare(&mut s, &snaps)
}

#[test]
fn normal_wall_bounce_matches_lammps() {
    let worst = wall_case(0.0, -0.5, 0.0, 0.3);
    assert!(worst < 1e-8);
    eprintln!("worst relative deviation from LAMMPS: {worst:e}");
}

#[test]
fn oblique_spinning_wall_bounce_matches_lammps() {
    let worst = wall_case(0.3, -0.5, 40.0, 0.3);
    eprintln!("worst relative deviation from LAMMPS: {worst:e}");
}

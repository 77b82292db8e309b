//! The beds of `shaker bench dem` (engine::bed): the scaled container keeps the paper's bed
//! depth, the data file carries the state bit for bit, and LAMMPS (the tool's own deck reading
//! that file) sees the same initial state and computes the same forces and energies at step 0
//! and after one step as the native engine.

use shaker::dem::{Simulation, State};
use shaker::engine::bed;
use std::collections::HashMap;

const N: u64 = 300;

/// Per id: x, v, omega, force, torque from a `%.17g` LAMMPS dump, for each snapshot step.
type Snap = HashMap<u64, [f64; 15]>;

fn read_dump(text: &str) -> Vec<(u64, Snap)> {
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step: u64 = lines.next().expect("step").trim().parse().expect("step");
            out.push((step, HashMap::new()));
        } else if l.starts_with("ITEM:") {
            continue;
        } else if let Some((_, snap)) = out.last_mut() {
            let f: Vec<f64> = l
                .split_whitespace()
                .map(|s| s.parse().expect("number"))
                .collect();
            if f.len() == 16 {
                let mut a = [0.0; 15];
                a.copy_from_slice(&f[1..]);
                snap.insert(f[0] as u64, a);
            }
        }
    }
    out
}

/// (step, translational KE, rotational KE) from the thermo lines of the log.
fn read_thermo(log: &str) -> Vec<(u64, f64, f64)> {
    let mut out = Vec::new();
    let mut on = false;
    for l in log.lines() {
        let w: Vec<&str> = l.split_whitespace().collect();
        if w.first() == Some(&"Step") {
            on = true;
            continue;
        }
        if w.first() == Some(&"Loop") {
            on = false;
        }
        if on && w.len() == 3 {
            if let (Ok(s), Ok(a), Ok(b)) = (w[0].parse(), w[1].parse(), w[2].parse()) {
                out.push((s, a, b));
            }
        }
    }
    out
}

fn energies(s: &State) -> (f64, f64) {
    let mut t = 0.0;
    let mut r = 0.0;
    for i in 0..s.len() {
        let v2: f64 = s.v[i].iter().map(|a| a * a).sum();
        let w2: f64 = s.omega[i].iter().map(|a| a * a).sum();
        t += 0.5 * s.mass[i] * v2;
        r += 0.5 * 0.4 * s.mass[i] * s.radius[i] * s.radius[i] * w2;
    }
    (t, r)
}

#[test]
fn bench_bed_gives_both_engines_the_same_state_and_forces() {
    let dir = tempfile::tempdir().expect("tmp");
    let base = bed::builtin_workflow()
        .expect("built-in bench config")
        .points()
        .expect("points")
        .remove(0);
    let point = bed::scaled_point(&base, N, 1).expect("scaled point");
    // bed depth of the paper's bed: the floor area scales with N
    let r0 = base.config.system.container.radius;
    let r = point.config.system.container.radius;
    assert!((r * r / (r0 * r0) - N as f64 / 2600.0).abs() < 1e-12);
    assert_eq!(point.config.run.n_grains, N);

    // a short preparation (the bench's own is longer and shaken)
    let prep = bed::Prep {
        relax_steps: 3_000,
        shake_periods: 0.0,
    };
    let cache = dir.path().join("cache");
    let (data, state) = bed::prepare(&point, &prep, &cache, 1).expect("bed");
    assert_eq!(state.len() as u64, N);
    let stamp = std::fs::metadata(&data)
        .expect("meta")
        .modified()
        .expect("mtime");
    // cached: the second call reads the same file without rebuilding it
    let (data2, state2) = bed::prepare(&point, &prep, &cache, 2).expect("bed again");
    assert_eq!(data, data2);
    assert_eq!(state, state2);
    assert_eq!(
        stamp,
        std::fs::metadata(&data)
            .expect("meta")
            .modified()
            .expect("mtime")
    );
    // a dense bed resting in the container: grains inside, in contact, no deep overlap
    // in the container, at most the grain count of the paper's bed depth above the floor
    let c = &bed::bench_params(&point, 1).expect("params").container;
    let d = 2.0 * state.radius[0];
    for x in &state.x {
        assert!(x[0].hypot(x[1]) < c.radius && x[2] > 0.0 && x[2] < 0.05);
    }
    // the data file round-trips the state bit for bit
    let again = dir.path().join("again.data");
    let plan = shaker::deck::lammps::plan(&point).expect("plan");
    shaker::deck::data::write_lammps_data(&again, &state, 7800.0, plan.box_lo, plan.box_hi)
        .expect("write");
    assert_eq!(
        shaker::deck::data::read_lammps_data(&again).expect("read"),
        state
    );

    // the re-sort only permutes storage: the same grains by id, in the engine's own order
    // (which its sort at a list rebuild then keeps: the identity permutation)
    let skin = bed::bench_params(&point, 1).expect("params").skin;
    let mut sorted = state.clone();
    bed::spatial_order(&mut sorted, skin);
    assert_ne!(sorted.id, state.id, "no permutation");
    for (i, id) in sorted.id.iter().enumerate() {
        let j = state.id.iter().position(|x| x == id).expect("id");
        assert_eq!((sorted.x[i], sorted.v[i]), (state.x[j], state.v[j]));
    }
    let mut perm = Vec::new();
    shaker::dem::neighbor::Neighbor::new(skin, sorted.max_radius())
        .cell_order(&sorted.x, &mut perm);
    assert!(
        perm.iter().enumerate().all(|(i, &p)| p as usize == i),
        "not the engine's order"
    );
    // a moment when many grains touch the walls, under plain gravity: the state the engines
    // are compared on, written and read back as the bench does
    let mut rest = bed::bench_params(&point, 1).expect("params");
    rest.drive.start = f64::INFINITY;
    let mut pre = Simulation::new(rest, state, 0.0).expect("sim");
    let touching = |sim: &Simulation| {
        (0..sim.state.len())
            .filter(|&i| {
                sim.faces
                    .iter()
                    .any(|f| f.hit(sim.state.x[i], sim.state.radius[i]).is_some())
            })
            .count()
    };
    while touching(&pre) < N as usize / 6 {
        assert!(pre.step < 80_000, "the bed never rests on its walls");
        pre.run(50).expect("run");
    }
    let data = dir.path().join("probe.data");
    shaker::deck::data::write_lammps_data(&data, &pre.state, 7800.0, plan.box_lo, plan.box_hi)
        .expect("write");
    let state = shaker::deck::data::read_lammps_data(&data).expect("read");
    for i in 0..pre.state.len() {
        let j = state
            .id
            .iter()
            .position(|&id| id == pre.state.id[i])
            .expect("id");
        assert_eq!(
            (
                state.x[j],
                state.v[j],
                state.omega[j],
                state.radius[j],
                state.mass[j]
            ),
            (
                pre.state.x[i],
                pre.state.v[i],
                pre.state.omega[i],
                pre.state.radius[i],
                pre.state.mass[i]
            )
        );
    }

    // LAMMPS: the bench deck, with a dump of forces and thermo of the energies added
    let run_dir = dir.path().join("lammps");
    let deck = bed::bench_deck(&point, "bench.data", 1).expect("deck");
    deck.write_to(&run_dir).expect("deck files");
    std::fs::copy(&data, run_dir.join("bench.data")).expect("data");
    let main_path = run_dir.join(bed::BENCH_MAIN);
    let main = std::fs::read_to_string(&main_path).expect("main");
    assert!(main.contains("read_data   bench.data") && !main.contains("create_atoms"));
    let probe = "compute     ket grains ke\n\
                 compute     ker grains erotate/sphere\n\
                 thermo_style custom step c_ket c_ker\n\
                 thermo_modify format float %.17g\n\
                 thermo      1\n\
                 dump        fd grains custom 1 forces.txt id x y z vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz\n\
                 dump_modify fd format float %.17g sort id\n\
                 run         1\n";
    std::fs::write(&main_path, main.replace("run         1\n", probe)).expect("probe deck");
    let out = shaker::spawn::command("lmp")
        .current_dir(&run_dir)
        .args([
            "-in",
            bed::BENCH_MAIN,
            "-log",
            "log.lammps",
            "-screen",
            "none",
        ])
        .output()
        .expect("run lmp");
    let log = std::fs::read_to_string(run_dir.join("log.lammps")).unwrap_or_default();
    assert!(out.status.success(), "lmp failed: {log}");
    let snaps = read_dump(&std::fs::read_to_string(run_dir.join("forces.txt")).expect("dump"));
    assert_eq!(snaps.iter().map(|s| s.0).collect::<Vec<_>>(), vec![0, 1]);
    let thermo = read_thermo(&log);
    assert_eq!(thermo.len(), 2, "{log}");

    // native: the same file, the same parameters
    let mut sim =
        Simulation::new(bed::bench_params(&point, 1).expect("params"), state, 0.0).expect("sim");
    let mut fmax: f64 = 0.0;
    let mut tmax: f64 = 0.0;
    for i in 0..sim.state.len() {
        fmax = fmax.max(sim.state.f[i].iter().fold(0.0, |m, a| m.max(a.abs())));
        tmax = tmax.max(sim.state.torque[i].iter().fold(0.0, |m, a| m.max(a.abs())));
    }
    let weight = sim.state.mass[0] * 9.81;
    assert!(
        fmax > 10.0 * weight,
        "no contact forces: {fmax} vs weight {weight}"
    );
    assert!(tmax > 0.0, "no torques");
    // LAMMPS's region walls give a grain-wall contact the effective radius R rw / (R + rw) with
    // rw = -2 R_cyl (side) or the cone's +-2 r_local (fix_wall_gran.cpp, region_cone.cpp): a
    // curvature term the native walls (locally flat, R* = R) leave out. Grains touching a wall
    // are compared loosely, the others (pairs, gravity) to rounding; after one step the wall
    // difference has reached every velocity only through dt.
    // worst: [x/d, v m/s, F/Fmax off the walls, F/Fmax at the walls, KE rel, rot KE rel]
    let mut worst = [0.0f64; 6];
    let mut at_wall = 0;
    for (k, (step, snap)) in snaps.iter().enumerate() {
        if k == 1 {
            sim.run(1).expect("one step");
        }
        assert_eq!(sim.step, *step);
        let s = &sim.state;
        assert_eq!(snap.len(), s.len());
        for i in 0..s.len() {
            let l = snap.get(&s.id[i]).expect("id in dump");
            let wall = sim
                .faces
                .iter()
                .any(|f| f.hit(s.x[i], s.radius[i]).is_some());
            at_wall += usize::from(wall && k == 0);
            for a in 0..3 {
                if k == 0 {
                    // the initial state read by both: identical to the last bit of %.17g
                    assert_eq!(l[a], s.x[i][a], "x of grain {}", s.id[i]);
                    assert_eq!(l[3 + a], s.v[i][a], "v of grain {}", s.id[i]);
                    assert_eq!(l[6 + a], s.omega[i][a], "omega of grain {}", s.id[i]);
                } else {
                    worst[0] = worst[0].max((l[a] - s.x[i][a]).abs() / d);
                    worst[1] = worst[1].max((l[3 + a] - s.v[i][a]).abs());
                }
                let df = (l[9 + a] - s.f[i][a]).abs() / fmax;
                let dt = (l[12 + a] - s.torque[i][a]).abs() / tmax;
                let w = if wall { 3 } else { 2 };
                if k == 0 {
                    worst[w] = worst[w].max(df.max(dt));
                }
            }
        }
        let (t, r) = energies(s);
        let (_, lt, lr) = thermo[k];
        if k == 0 {
            assert!((t - lt).abs() <= 1e-13 * t, "KE {t} vs LAMMPS {lt}");
            assert!((r - lr).abs() <= 1e-13 * r, "rot KE {r} vs LAMMPS {lr}");
        } else {
            worst[4] = (t - lt).abs() / t;
            worst[5] = (r - lr).abs() / r;
        }
    }
    eprintln!("{at_wall} grains at walls; worst deviations {worst:?}");
    assert!(
        at_wall > 0 && at_wall < N as usize / 2,
        "{at_wall} grains at walls"
    );
    // off the walls: forces and torques to rounding
    assert!(worst[2] < 1e-9, "{worst:?}");
    // at the walls: the curvature term, a few per cent of the contact force
    assert!(worst[3] < 0.05, "{worst:?}");
    // one step on, the wall difference dF <= 0.05 Fmax has moved the velocities by at most
    // dt dF / m and the positions by dt^2 dF / m
    let dt = sim.params.dt;
    let dv = dt * 0.05 * fmax / sim.state.mass[0];
    assert!(
        worst[1] < dv && worst[0] < dt * dv / d,
        "{worst:?} (dv {dv})"
    );
    assert!(worst[4] < 1e-4 && worst[5] < 1e-4, "{worst:?}");
}

//! The native DEM against the real LIGGGHTS 3.8.0 (`pair_style gran model hertz tangential
//! history`, restitution damping) on a single grain bouncing on a plane and two grains in an
//! oblique contact. Both start from the same state at t = 0 with the same time step; LIGGGHTS
//! step k is native step k (both compute the forces once in a setup pass, then velocity
//! Verlet as `fix nve/sphere`). LIGGGHTS's binary dump (old header, full double precision) is
//! compared with the native state at every dumped step.
//!
//! Conventions: native `Damping::Restitution { beta(e) }` is LIGGGHTS's
//! gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* sqrt(R* delta). The LIGGGHTS plane
//! `primitive type 1` has the grains' material, so its E* = E / (2 (1 - nu^2)) and 8 G* =
//! 2 E / ((2 - nu)(1 + nu)) (the pair values; R* = R, m* = m): the native wall law is set to
//! those. Known differences in the tangential force (read in LIGGGHTS's
//! tangential_model_history.h): LIGGGHTS damps the tangential force with
//! gamma_t = sqrt(S_t / S_n) gamma_n = sqrt(4 G* / E*) gamma_n (0.907 gamma_n at nu = 0.3) where
//! the native law uses eta_t = eta_n, and LIGGGHTS applies the Coulomb cap to the spring force
//! alone (damping dropped while sliding) where the native law caps spring plus damping.
//! So a frictionless oblique contact must agree to round-off, a frictional one to the stated
//! tolerance on the tangential velocities and spins.

mod dem_support;
use dem_support::*;
use shaker::deck::restitution;
use shaker::dem::contact::damping::Damping;
use shaker::dem::{ContactLaw, Container, Drive, Simulation, State};
use shaker::dump;

const E_REST: f64 = 0.9;
const DT: f64 = 1e-7;
const COLS: [&str; 10] = [
    "id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
];

type Grain = ([f64; 3], [f64; 3], [f64; 3]);

/// Run LIGGGHTS on `grains` (with a plane z = 0 when `wall`, gravity `g`) for `nrun` steps,
/// dumping every `every`; returns (step, per-grain [x v omega]) snapshots.
fn run_liggghts(
    grains: &[Grain],
    mu: f64,
    wall: bool,
    g: f64,
    nrun: u64,
    every: u64,
) -> Vec<(u64, Vec<[f64; 9]>)> {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut data = format!(
        "two\n\n{} atoms\n1 atom types\n\n-5e-2 5e-2 xlo xhi\n-5e-2 5e-2 ylo yhi\n-1e-2 9e-2 zlo zhi\n\nAtoms\n\n",
        grains.len()
    );
    for (i, (x, _, _)) in grains.iter().enumerate() {
        data += &format!(
            "{} 1 {:e} {:e} {:e} {:e} {:e}\n",
            i + 1,
            2.0 * R,
            RHO,
            x[0],
            x[1],
            x[2]
        );
    }
    data += "\nVelocities\n\n";
    for (i, (_, v, w)) in grains.iter().enumerate() {
        data += &format!(
            "{} {:e} {:e} {:e} {:e} {:e} {:e}\n",
            i + 1,
            v[0],
            v[1],
            v[2],
            w[0],
            w[1],
            w[2]
        );
    }
    std::fs::write(dir.path().join("atoms.data"), data).expect("write data");
    let wall_fix = if wall {
        "fix wall all wall/gran model hertz tangential history primitive type 1 zplane 0.0\n"
    } else {
        ""
    };
    let deck = format!(
        "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\n\
         communicate single vel yes\nunits si\nhard_particles yes\nread_data atoms.data\n\
         fix m1 all property/global youngsModulus peratomtype {E:e}\n\
         fix m2 all property/global poissonsRatio peratomtype {NU:e}\n\
         fix m3 all property/global coefficientRestitution peratomtypepair 1 {E_REST:e}\n\
         fix m4 all property/global coefficientFriction peratomtypepair 1 {mu:e}\n\
         pair_style gran model hertz tangential history\npair_coeff * *\n\
         neighbor 1e-3 bin\nneigh_modify delay 0\ntimestep {DT:e}\n\
         fix grav all gravity {g:e} vector 0 0 -1\n{wall_fix}fix integr all nve/sphere\n\
         dump d all custom {every} dump.bin {}\ndump_modify d sort id\nrun {nrun}\n",
        COLS.join(" ")
    );
    std::fs::write(dir.path().join("in.test"), deck).expect("write deck");
    let bin = std::env::var("SHAKER_LIGGGHTS").unwrap_or_else(|_| "liggghts".into());
    // stdout captured, never `-screen none` (segfaults with meshes in 3.8.0)
    let out = shaker::spawn::command(&bin)
        .current_dir(dir.path())
        .args(["-in", "in.test", "-log", "log.test"])
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run {bin} ({e}); install LIGGGHTS or set SHAKER_LIGGGHTS")
        });
    let log = std::fs::read_to_string(dir.path().join("log.test")).unwrap_or_default();
    assert!(
        out.status.success() && !log.contains("ERROR"),
        "liggghts failed:\n{log}"
    );
    let cols: Vec<String> = COLS.iter().map(|c| c.to_string()).collect();
    let snaps = dump::read_file(&dir.path().join("dump.bin"), Some(&cols))
        .into_result()
        .expect("dump");
    snaps
        .iter()
        .map(|s| {
            let rows = (0..s.natoms())
                .map(|i| {
                    let r = &s.data[i * 10..(i + 1) * 10];
                    let mut a = [0.0; 9];
                    a.copy_from_slice(&r[1..10]);
                    a
                })
                .collect();
            (s.timestep, rows)
        })
        .collect()
}

fn native(grains: &[Grain], mu: f64, wall: bool, g: f64) -> Simulation {
    let damping = Damping::restitution(E_REST);
    let container = if wall {
        Container::floor_only()
    } else {
        Container::none()
    };
    let mut p = params(DT, mu, damping, container, Drive::gravity(g));
    p.pair = ContactLaw::pair(E, NU, mu, damping);
    // a wall of the grains' material, as LIGGGHTS's `primitive type 1`
    p.wall = ContactLaw::pair(E, NU, mu, damping);
    let mut st = State::default();
    for (x, v, w) in grains {
        st.push(*x, *v, *w, R, RHO);
    }
    Simulation::new(p, st, 0.0).expect("setup")
}

/// Largest deviation of each of x, v, omega (per grain and snapshot), relative to the largest
/// magnitude of that quantity in the LIGGGHTS run.
fn deviations(sim: &mut Simulation, snaps: &[(u64, Vec<[f64; 9]>)]) -> [f64; 3] {
    let scale = |k: usize| {
        snaps
            .iter()
            .flat_map(|(_, rows)| {
                rows.iter()
                    .map(move |r| r[k..k + 3].iter().map(|a| a * a).sum::<f64>().sqrt())
            })
            .fold(0.0, f64::max)
    };
    let sc = [scale(0), scale(3), scale(6)];
    let mut worst = [0.0f64; 3];
    for (step, rows) in snaps {
        sim.run(step - sim.step).expect("native run");
        for (i, r) in rows.iter().enumerate() {
            let s = &sim.state;
            let nat = [s.x[i], s.v[i], s.omega[i]].concat();
            for k in 0..9 {
                let d = (nat[k] - r[k]).abs() / sc[k / 3].max(1e-300);
                worst[k / 3] = worst[k / 3].max(d);
            }
        }
    }
    worst
}

#[test]
fn single_grain_bounce_matches_liggghts() {
    // no gravity: the rebound speed is the restitution's alone
    let z0 = R + 1e-5;
    let grains = [([0.0, 0.0, z0], [0.0, 0.0, -0.5], [0.0; 3])];
    let snaps = run_liggghts(&grains, 0.3, true, 0.0, 4000, 50);
    let last = &snaps.last().expect("snapshot").1[0];
    assert!(
        last[5] > 0.0 && last[2] > R,
        "no rebound in the LIGGGHTS run"
    );
    // LIGGGHTS's law for e = 0.9 restitutes what the reduced Hertz ODE gives (0.9000004;
    // measured 0.90002 here, not the 0.9003 PITFALLS item 4 quotes)
    let want = restitution::hertz_restitution(restitution::liggghts_alpha(E_REST));
    let e_meas = last[5] / 0.5;
    eprintln!("bounce restitution: LIGGGHTS {e_meas}, reduced ODE {want}");
    assert!(
        (e_meas - want).abs() < 1e-4,
        "measured {e_meas}, ODE {want}"
    );
    let mut sim = native(&grains, 0.3, true, 0.0);
    let w = deviations(&mut sim, &snaps);
    eprintln!("bounce: worst relative deviation x {:e} v {:e}", w[0], w[1]);
    assert!(w[0] < 1e-9 && w[1] < 1e-8, "{w:?}");
}

#[test]
fn bounce_under_gravity_matches_liggghts() {
    // a grain dropped from 50 um above the plane: fall, bounce, rise under g
    let grains = [([0.0, 0.0, R + 5e-5], [0.0, 0.0, 0.0], [0.0; 3])];
    let snaps = run_liggghts(&grains, 0.3, true, 9.81, 80_000, 1000);
    let vmax = snaps.iter().map(|s| s.1[0][5]).fold(f64::MIN, f64::max);
    assert!(vmax > 0.0, "no rebound in the LIGGGHTS run");
    let mut sim = native(&grains, 0.3, true, 9.81);
    let w = deviations(&mut sim, &snaps);
    eprintln!(
        "bounce under gravity: worst relative deviation x {:e} v {:e}",
        w[0], w[1]
    );
    assert!(w[0] < 1e-9 && w[1] < 1e-8, "{w:?}");
}

fn oblique() -> [Grain; 2] {
    [
        ([0.010, 0.020, 0.030], [0.5, 0.0, 0.0], [30.0, -20.0, 50.0]),
        (
            [0.0132, 0.0224, 0.0312],
            [-0.5, 0.0, 0.0],
            [-10.0, 40.0, -60.0],
        ),
    ]
}

#[test]
fn frictionless_oblique_contact_matches_liggghts() {
    let g = oblique();
    let snaps = run_liggghts(&g, 0.0, false, 0.0, 4000, 50);
    let mut sim = native(&g, 0.0, false, 0.0);
    let w = deviations(&mut sim, &snaps);
    eprintln!("frictionless oblique: worst relative deviation {w:?}");
    // the grains touched and separated: the x velocities changed
    let last = &snaps.last().expect("snapshot").1;
    assert!(last[0][3] < 0.4, "no collision: {}", last[0][3]);
    assert!(w[0] < 1e-9 && w[1] < 1e-8 && w[2] < 1e-12, "{w:?}");
}

#[test]
fn frictional_oblique_contact_agrees_with_liggghts() {
    let g = oblique();
    let snaps = run_liggghts(&g, 0.5, false, 0.0, 4000, 50);
    let mut sim = native(&g, 0.5, false, 0.0);
    let w = deviations(&mut sim, &snaps);
    eprintln!("frictional oblique: worst relative deviation {w:?}");
    // measured: x 5.3e-6, v 5.7e-3, omega 1.7e-2 (the tangential-law differences above);
    // the frictionless case shows the rest agrees to round-off
    assert!(w[0] < 2e-5 && w[1] < 1e-2 && w[2] < 3e-2, "{w:?}");
    // and friction mattered: the spins changed by far more than the tolerance
    let (first, last) = (&snaps[0].1, &snaps.last().expect("snapshot").1);
    let dw: f64 = (6..9)
        .map(|k| (last[0][k] - first[0][k]).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(dw > 10.0, "spin change {dw} rad/s");
}

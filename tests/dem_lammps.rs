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
    run_lammps_dumps(deck, vars, extra_files, &["dump.txt"]).remove(0)
}

/// [`run_lammps`] returning the snapshots of each of the deck's dump files `dumps` (the first
/// is the one it is given as `dump`).
fn run_lammps_dumps(
    deck: &str,
    vars: &[(&str, String)],
    extra_files: &[(&str, &str)],
    dumps: &[&str],
) -> Vec<Vec<Snap>> {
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
    dumps
        .iter()
        .map(|d| parse_dump(&std::fs::read_to_string(dir.path().join(d)).expect("dump")))
        .collect()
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
    deviations(sim, snaps, 1e-8).into_iter().fold(0.0, f64::max)
}

/// Advance `sim` through the snapshots, asserting every relative deviation below `tol`;
/// returns the worst one of each snapshot.
fn deviations(sim: &mut Simulation, snaps: &[Snap], tol: f64) -> Vec<f64> {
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
    let mut out = Vec::new();
    for (step, rows) in snaps {
        let mut worst: f64 = 0.0;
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
                    d < tol,
                    "step {step}, grain {}, component {k}: native {} vs lammps {} (rel {d:e})",
                    i + 1,
                    native[k],
                    r[k]
                );
                worst = worst.max(d);
            }
        }
        out.push(worst);
    }
    out
}

/// `create_atoms` and `set` lines of 4 mm grains of `density` with positions, velocities and
/// spins (shortest round-trip formatting: LAMMPS reads the very same doubles).
fn atoms_input(atoms: &[([f64; 3], [f64; 3], [f64; 3])], density: f64) -> String {
    let mut data = String::new();
    for (x, _, _) in atoms {
        data += &format!(
            "create_atoms 1 single {:e} {:e} {:e} units box\n",
            x[0], x[1], x[2]
        );
    }
    data += &format!("set atom * diameter 0.004\nset atom * density {density}\n");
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
    data
}

/// The pairs of grains that overlap in some snapshot.
fn touched_pairs(snaps: &[Snap]) -> std::collections::BTreeSet<(usize, usize)> {
    let mut touched = std::collections::BTreeSet::new();
    for (_, rows) in snaps {
        for i in 0..rows.len() {
            for j in i + 1..rows.len() {
                let d2: f64 = (0..3).map(|k| (rows[i][k] - rows[j][k]).powi(2)).sum();
                if d2 < (2.0 * R).powi(2) {
                    touched.insert((i, j));
                }
            }
        }
    }
    touched
}

/// LAMMPS's stock plane wall (`fix wall/gran ... zplane`) given the modulus `ew`: E* =
/// Ew/(2(1-nu)) and Mindlin coefficient Ew (2-nu)(1+nu)/4 (PITFALLS items 1 and 4b).
fn stock_plane_wall(ew: f64, mu: f64, damping: Damping) -> ContactLaw {
    ContactLaw {
        e_star: ew / (2.0 * (1.0 - NU)),
        kt_coeff: ew * (2.0 - NU) * (1.0 + NU) / 4.0,
        friction: mu,
        damping,
    }
}

/// The contact law's deck variables (grain and wall modulus, restitution, friction, time step,
/// steps) and the snapshot interval; a deck ignores those it does not use.
fn law_vars(e_in: f64, mu: f64, dt: f64, nrun: u64, every: u64) -> Vec<(&'static str, String)> {
    vec![
        ("E", format!("{E:e}")),
        ("Ew", format!("{E:e}")),
        ("e", format!("{e_in}")),
        ("mu", format!("{mu}")),
        ("dt", format!("{dt:e}")),
        ("nrun", format!("{nrun}")),
        ("every", format!("{every}")),
    ]
}

/// No walls, no gravity, and LAMMPS's pair law with its `tsuji` input `e_in` (the pair and
/// blade decks' contact).
fn free_pair_params(dt: f64, mu: f64, e_in: f64) -> shaker::dem::Params {
    let damping = Damping::tsuji_from_input(e_in);
    let mut p = params(dt, mu, damping, Container::none(), Drive::gravity(0.0));
    p.pair = ContactLaw::pair(E, NU, mu, damping);
    p
}

fn pair_case(atoms: &[([f64; 3], [f64; 3], [f64; 3])], nrun: u64) {
    let (e_in, mu, dt) = (0.7, 0.5, 1e-7);
    let data = atoms_input(atoms, 7800.0);
    let mut vars = law_vars(e_in, mu, dt, nrun, 50);
    vars.push(("data", "atoms.in".to_string()));
    let snaps = run_lammps("pair.in", &vars, &[("atoms.in", &data)]);
    assert!(snaps.len() as u64 == nrun / 50 + 1);
    let p = free_pair_params(dt, mu, e_in);
    let mut s = dem_support::sim(p, &[]);
    let mut st = shaker::dem::State::default();
    for (x, v, w) in atoms {
        st.push(*x, *v, *w, R, 7800.0);
    }
    s = Simulation::new(s.params.clone(), st, 0.0).expect("setup");
    let worst = compare(&mut s, &snaps);
    eprintln!("worst relative deviation from LAMMPS: {worst:e}");
    // the run really had contacts: count the pairs that touched in some snapshot
    let touched = touched_pairs(&snaps);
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
    // the wall modulus LAMMPS is given (Ew = E); its walls use E* = Ew/(2(1-nu))
    let z0 = R + 1e-5;
    let mut vars = law_vars(e_in, mu, dt, nrun, 50);
    vars.extend([
        ("z0", format!("{z0:e}")),
        ("vx", format!("{vx:e}")),
        ("vz", format!("{vz:e}")),
        ("wy", format!("{wy:e}")),
    ]);
    let snaps = run_lammps("wall.in", &vars, &[]);
    let mut p = params(
        dt,
        mu,
        Damping::tsuji_from_input(e_in),
        Container::floor_only(),
        Drive::gravity(9.81),
    );
    p.wall = stock_plane_wall(E, mu, Damping::tsuji_from_input(e_in));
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

/// Pseudo-random number in [-1, 1) from an index (deterministic, no state).
fn jitter(i: usize) -> f64 {
    let h = (i as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let h = (h ^ (h >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    ((h >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// A bed of 600 grains (a 10 x 10 x 6 lattice with gaps of 5 um, its bottom layer 0.1 um above
/// the plane floor, velocities of up to 0.05 m/s) settling under gravity for 2500 steps of the
/// paper workflow's 2e-6 s: over 600 pairs touch, many contacts endure, and neighbour lists are
/// rebuilt with their contact histories. Every grain follows LAMMPS to 1e-8 relative at every
/// snapshot (measured: 2e-12 after 250 steps, growing to ~5e-10 at 2500, as a perturbation of
/// every velocity by 1e-15 grows in the native engine alone: round-off amplified by the chaotic
/// dynamics). A force law that differs at all shows: the native Mindlin stiffness changed by
/// 1e-9 gives 2e-9 after 250 steps and fails the bound.
#[test]
fn settling_bed_of_600_grains_follows_lammps() {
    let (e_in, mu, dt, nrun) = (0.862, 0.3, 2e-6, 2500u64);
    let grains = lattice_600();
    let data = atoms_input(&grains, RHO);
    let mut vars = law_vars(e_in, mu, dt, nrun, 250);
    vars.push(("data", "atoms.in".to_string()));
    let snaps = run_lammps("settle.in", &vars, &[("atoms.in", &data)]);
    assert_eq!(snaps.len() as u64, nrun / 250 + 1);
    let mut s = floor_bed(&grains, e_in, mu, dt, Drive::gravity(9.81));
    let dev = deviations(&mut s, &snaps, 1e-8);
    eprintln!(
        "worst relative deviation from LAMMPS per snapshot: {:?}",
        dev.iter().map(|d| format!("{d:.1e}")).collect::<Vec<_>>()
    );
    // the bed was dense: pairs that touched in some snapshot, grains on the floor at the end
    let touched = touched_pairs(&snaps);
    let rows = &snaps.last().expect("snap").1;
    let on_floor = rows.iter().filter(|r| r[2] < R).count();
    assert!(
        touched.len() > 600 && on_floor > 40,
        "{} pairs touched, {on_floor} grains on the floor",
        touched.len()
    );
}

/// The native engine on `grains` over LAMMPS's stock zplane floor (its E* and torque lever R)
/// with the decks' contact law and `drive`.
fn floor_bed(
    grains: &[([f64; 3], [f64; 3], [f64; 3])],
    e_in: f64,
    mu: f64,
    dt: f64,
    drive: Drive,
) -> Simulation {
    let damping = Damping::tsuji_from_input(e_in);
    let mut p = params(dt, mu, damping, Container::floor_only(), drive);
    p.wall = stock_plane_wall(E, mu, damping);
    p.wall_lever_overlap = 0.0;
    let mut st = shaker::dem::State::default();
    for (x, v, w) in grains {
        st.push(*x, *v, *w, R, RHO);
    }
    Simulation::new(p, st, 0.0).expect("setup")
}

/// The lattice of [`settling_bed_of_600_grains_follows_lammps`] (600 grains, gaps of 5 um above
/// the floor and between layers, small random velocities) as (x, v, w).
fn lattice_600() -> Vec<([f64; 3], [f64; 3], [f64; 3])> {
    const A: f64 = 4.005e-3;
    let mut atoms = Vec::new();
    for k in 0..6 {
        for j in 0..10 {
            for i in 0..10 {
                let n = atoms.len();
                let x = [
                    (i as f64 - 4.5) * A,
                    (j as f64 - 4.5) * A,
                    R + 1e-7 + k as f64 * A,
                ];
                let v = [
                    0.05 * jitter(3 * n),
                    0.05 * jitter(3 * n + 1),
                    0.05 * jitter(3 * n + 2),
                ];
                atoms.push((x, v, [0.0; 3]));
            }
        }
    }
    atoms
}

/// The drive as the generated decks apply it in the container frame: the lattice bed settles
/// 1 ms on the plane floor, gets the kick -A w at t_s and is shaken 4 ms at Gamma = 40, f =
/// 200 Hz with g_eff(t) = -g + A w^2 sin(w (t - t_s)) (`fix gravity v_geff`, the shaking run
/// continuing with `pre no`); the native engine with `Drive` in the container frame and
/// `engine::native::container_kick` follows LAMMPS's trajectory to 1e-8 at every snapshot.
/// This checks the time at which each engine evaluates g_eff (a step off would show at
/// ~1e-3), the kick and its timing, with hard impacts on the floor (the kick sends the bed
/// down at 0.31 m/s).
#[test]
fn driven_bed_of_600_grains_follows_lammps() {
    let (e_in, mu, dt) = (0.862, 0.3, 2e-6);
    let (nsettle, nrun, every) = (500u64, 2500u64, 250u64);
    let (gamma, f) = (40.0, 200.0);
    let w = 2.0 * std::f64::consts::PI * f;
    let amp = gamma * 9.81 / (w * w);
    let ts = nsettle as f64 * dt;
    let grains = lattice_600();
    let data = atoms_input(&grains, RHO);
    let mut vars = law_vars(e_in, mu, dt, nrun, every);
    let drive = Drive {
        gravity: 9.81,
        amplitude: amp,
        omega: w,
        start: ts,
        frame: shaker::dem::Frame::Container,
    };
    vars.extend([
        ("data", "atoms.in".to_string()),
        ("nsettle", format!("{nsettle}")),
        ("ts", format!("{ts:e}")),
        (
            "aw2",
            format!("{:e}", drive.amplitude * drive.omega * drive.omega),
        ),
        ("w", format!("{w:e}")),
        ("kick", format!("{:e}", -drive.amplitude * drive.omega)),
    ]);
    let snaps = run_lammps("drive.in", &vars, &[("atoms.in", &data)]);
    assert_eq!(snaps.len() as u64, nrun / every + 1);
    let mut s = floor_bed(&grains, e_in, mu, dt, drive);
    let split = snaps
        .iter()
        .position(|(k, _)| *k > nsettle)
        .expect("shaken snapshots");
    assert_eq!(snaps[split - 1].0, nsettle);
    let mut dev = deviations(&mut s, &snaps[..split], 1e-8);
    shaker::engine::native::container_kick(&mut s);
    // LAMMPS's dump at t_s was written before the kick
    dev.extend(deviations(&mut s, &snaps[split..], 1e-8));
    eprintln!(
        "worst relative deviation from LAMMPS per snapshot: {:?}",
        dev.iter().map(|d| format!("{d:.1e}")).collect::<Vec<_>>()
    );
    // the shaking mattered: the floor threw the bed up (mean v_z) and grains pressed into it
    let stats: Vec<(usize, f64)> = snaps[split..]
        .iter()
        .map(|(_, rows)| {
            let vz = rows.iter().map(|r| r[5]).sum::<f64>() / rows.len() as f64;
            (rows.iter().filter(|r| r[2] < R).count(), vz)
        })
        .collect();
    eprintln!("shaken snapshots (grains on the floor, mean v_z): {stats:?}");
    assert!(stats.iter().any(|s| s.0 > 40) && stats.iter().any(|s| s.1 > 0.1));
}

/// Contact time [s] (gap below zero, crossings interpolated) and normal restitution of a
/// head-on impact along `n` (unit, out of the wall), from positions and velocities per step.
fn impact(
    rows: &[(f64, [f64; 3], [f64; 3])],
    gap: impl Fn([f64; 3]) -> f64,
    n: [f64; 3],
) -> (f64, f64) {
    let g: Vec<(f64, f64)> = rows.iter().map(|(t, x, _)| (*t, gap(*x))).collect();
    let cross = |k: usize| {
        let ((t0, g0), (t1, g1)) = (g[k], g[k + 1]);
        t0 + (t1 - t0) * g0 / (g0 - g1)
    };
    let start = (0..g.len() - 1)
        .find(|&k| g[k].1 >= 0.0 && g[k + 1].1 < 0.0)
        .expect("impact");
    let end = (start..g.len() - 1)
        .find(|&k| g[k].1 < 0.0 && g[k + 1].1 >= 0.0)
        .expect("rebound");
    let dot = |v: [f64; 3]| v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    let e = -dot(rows.last().expect("rows").2) / dot(rows[0].2);
    (cross(end) - cross(start), e)
}

/// The walls of the paper's container in LAMMPS (`fix wall/gran/region` on the generated decks'
/// regions) carry a curvature in the contact law: R* = r c / (r + c) with the region's contact
/// radius c, which is -2 R_c on the inside of the side cylinder and, on the outside of the cone
/// floor, -2 rho (rho the local radius at the contact point, r_cap on the ridge: the convex cone
/// is treated as concave). The native walls are locally flat (R* = r). The Hertz-Tsuji contact
/// is self-similar in R*: the restitution is the same and the contact time scales as
/// R*^(-1/5). Measured on head-on impacts at 0.5 m/s: the restitutions agree and the
/// LAMMPS/native contact time ratio is that law's with LAMMPS's c (side 0.99552, cone at
/// rho = 10 mm 0.97915, ridge 0.92211; a convex cone would give 1.0192). With
/// [`WallCurvature::Lammps`] the native engine follows LAMMPS's trajectory through each impact.
#[test]
fn lammps_region_walls_are_curved_for_the_contact_law_and_native_walls_flat() {
    use shaker::dem::{Floor, WallCurvature};
    let (e_in, dt, nrun, v0) = (0.862, 2e-8, 8000u64, 0.5);
    let (rc, h, cap): (f64, f64, f64) = (0.045, 0.006, 0.003);
    let s = h / rc;
    let c = 1.0 / (1.0 + s * s).sqrt();
    let slope_z = |rho: f64| h - s * (rho - cap);
    let side_gap = |x: [f64; 3]| (rc - x[0].hypot(x[1])) - R;
    let cone_gap = |x: [f64; 3]| (x[2] - slope_z(x[0].hypot(x[1]))) * c - R;
    let ridge_gap = |x: [f64; 3]| (x[0].hypot(x[1]) - cap).hypot(x[2] - h) - R;
    let rho_p = 0.010;
    let n_cone = [s * c, 0.0, c];
    // the ridge: head-on along the bisector of the cap's and the slope's normals
    let n_ridge = {
        let b = [s * c, 0.0, 1.0 + c];
        let l = b[0].hypot(b[2]);
        [b[0] / l, 0.0, b[2] / l]
    };
    let start = 2e-6;
    let law = |c: f64| (c / (c - R)).powf(-0.2);
    type Gap<'a> = &'a dyn Fn([f64; 3]) -> f64;
    // name, start, normal, expected contact time ratio, gap to the face
    type Case<'a> = (&'a str, [f64; 3], [f64; 3], f64, Gap<'a>);
    let cases: [Case; 3] = [
        (
            "side",
            [rc - R - start, 0.0, 0.1],
            [-1.0, 0.0, 0.0],
            law(2.0 * rc),
            &side_gap,
        ),
        (
            "cone",
            [
                rho_p + (R + start) * n_cone[0],
                0.0,
                slope_z(rho_p) + (R + start) * n_cone[2],
            ],
            n_cone,
            law(2.0 * rho_p),
            &cone_gap,
        ),
        (
            "ridge",
            [
                cap + (R + start) * n_ridge[0],
                0.0,
                h + (R + start) * n_ridge[2],
            ],
            n_ridge,
            law(2.0 * cap),
            &ridge_gap,
        ),
    ];
    for (name, x0, n, want, gap) in cases {
        let v = [-v0 * n[0], 0.0, -v0 * n[2]];
        let vars = [
            ("x0", format!("{:e}", x0[0])),
            ("z0", format!("{:e}", x0[2])),
            ("vx", format!("{:e}", v[0])),
            ("vz", format!("{:e}", v[2])),
            ("e", format!("{e_in}")),
            ("dt", format!("{dt:e}")),
            ("nrun", format!("{nrun}")),
        ];
        let snaps = run_lammps("curved.in", &vars, &[]);
        let lmp_rows: Vec<_> = snaps
            .iter()
            .map(|(k, r)| {
                (
                    *k as f64 * dt,
                    [r[0][0], r[0][1], r[0][2]],
                    [r[0][3], r[0][4], r[0][5]],
                )
            })
            .collect();
        let native = |curvature: WallCurvature| {
            let damping = Damping::tsuji_from_input(e_in);
            let container = Container {
                radius: rc,
                height: 0.2,
                floor: Floor::Up { h, cap },
                side_and_lid: true,
                has_floor: true,
            };
            let mut p = params(dt, 0.3, damping, container, Drive::gravity(0.0));
            p.wall = ContactLaw::pair(E, NU, 0.3, damping);
            p.wall_curvature = curvature;
            let mut sim = dem_support::sim(p, &[(x0, v, [0.0; 3])]);
            let mut rows = vec![(0.0, sim.state.x[0], sim.state.v[0])];
            for k in 1..=nrun {
                sim.run(1).expect("native run");
                rows.push((k as f64 * dt, sim.state.x[0], sim.state.v[0]));
            }
            rows
        };
        let (tl, el) = impact(&lmp_rows, gap, n);
        let flat = native(WallCurvature::Flat);
        let (tn, en) = impact(&flat, gap, n);
        eprintln!("{name}: contact time LAMMPS {tl:e} s, native {tn:e} s, ratio {:.5} (R*^(-1/5) law {want:.5}); restitution {el:.6} / {en:.6}", tl / tn);
        assert!((el - en).abs() < 1e-4, "{name}: restitution {el} vs {en}");
        assert!(
            ((tl / tn) - want).abs() < 5e-4,
            "{name}: ratio {} vs {want}",
            tl / tn
        );
        // LAMMPS's curvature in the native walls: the same trajectory, to round-off
        let curved = native(WallCurvature::Lammps);
        assert_eq!(curved.len(), lmp_rows.len());
        let (mut dx, mut dv) = (0.0f64, 0.0f64);
        for ((_, xl, vl), (_, xn, vn)) in lmp_rows.iter().zip(&curved) {
            for k in 0..3 {
                dx = dx.max((xl[k] - xn[k]).abs() / R);
                dv = dv.max((vl[k] - vn[k]).abs() / v0);
            }
        }
        let (tc, ec) = impact(&curved, gap, n);
        eprintln!("{name}, native with LAMMPS's curvature: contact time ratio {:.8}, restitution {ec:.8} / {el:.8}; largest difference of x {dx:.2e} R, of v {dv:.2e} v0", tl / tc);
        assert!(dx < 1e-8 && dv < 1e-8, "{name}: x {dx:e} R, v {dv:e} v0");
    }
}

/// One grain against the decks' blade, a plate of fused spheres that turns about z only
/// (tests/lammps/blade.in: `fix rigid single ... torque * off off on`), and the native blade
/// given the same body (`BladeBody::Spheres`, the pair contact law with m* = m_i M/(m_i + M)):
/// the grain's state, the blade's angular velocity and the position of its first sphere agree
/// to 1e-8 relative at every snapshot. Returns the largest |omega| the blade reached.
fn blade_case(x0: [f64; 3], v0: [f64; 3], w0: [f64; 3], mu: f64) -> f64 {
    use shaker::dem::blade::SphereRow;
    use shaker::dem::{BladeBody, BladeParams};
    let (e_in, dt, nrun, every) = (0.7, 1e-7, 6000u64, 50u64);
    let inertia = 2e-7;
    let row = SphereRow::fused(0.03, 0.004, 0.01, inertia);
    let a = row.radius;
    let centres = row.centres();
    let lever: f64 = centres.iter().map(|(x, _)| x * x + 0.4 * a * a).sum();
    let density = inertia / (4.0 / 3.0 * std::f64::consts::PI * a.powi(3) * lever);
    let mut data = atoms_input(&[(x0, v0, w0)], 7800.0);
    for (x, z) in &centres {
        data += &format!("create_atoms 2 single {x:e} 0 {:e} units box\n", 0.005 + z);
    }
    data += &format!(
        "set type 2 diameter {:e}\nset type 2 density {density:e}\n",
        2.0 * a
    );
    // atoms_input sets every atom's diameter and density: the grain's, before the spheres exist
    let vars = {
        let mut v = law_vars(e_in, mu, dt, nrun, every);
        v.push(("data", "atoms.in".to_string()));
        v
    };
    let mut dumps = run_lammps_dumps(
        "blade.in",
        &vars,
        &[("atoms.in", &data)],
        &["dump.txt", "blade.txt"],
    );
    let (blade, grain) = (dumps.pop().expect("blade"), dumps.pop().expect("grain"));
    assert_eq!(grain.len() as u64, nrun / every + 1);
    let mut p = free_pair_params(dt, mu, e_in);
    p.blade = Some(BladeParams {
        length: 0.03,
        thickness: 0.004,
        height: 0.01,
        bottom: 0.0,
        inertia,
        body: BladeBody::Spheres(row),
    });
    let mut st = shaker::dem::State::default();
    st.push(x0, v0, w0, R, 7800.0);
    let mut sim = Simulation::new(p, st, 0.0).expect("setup");
    let w_max = blade
        .iter()
        .map(|(_, rows)| rows[0][8].abs())
        .fold(0.0, f64::max);
    let grain_scale = |k: usize| {
        grain
            .iter()
            .map(|(_, rows)| rows[0][k..k + 3].iter().map(|a| a * a).sum::<f64>().sqrt())
            .fold(0.0, f64::max)
    };
    let scales = [grain_scale(0), grain_scale(3), grain_scale(6)];
    let x_first = centres[0].0;
    for ((step, g), (_, b)) in grain.iter().zip(&blade) {
        sim.run(step - sim.step).expect("native run");
        let s = &sim.state;
        let native = [s.x[0], s.v[0], s.omega[0]].concat();
        for k in 0..9 {
            let d = (native[k] - g[0][k]).abs() / scales[k / 3];
            assert!(
                d < 1e-8,
                "step {step}, grain component {k}: native {} vs lammps {} ({d:e})",
                native[k],
                g[0][k]
            );
        }
        let bl = sim.blade.expect("blade");
        let dw = (bl.omega - b[0][8]).abs() / w_max;
        assert!(
            dw < 1e-8,
            "step {step}: blade omega native {} vs lammps {} ({dw:e})",
            bl.omega,
            b[0][8]
        );
        let (sn, cs) = bl.theta.sin_cos();
        let q = [cs * x_first, sn * x_first];
        let dq = ((q[0] - b[0][0]).powi(2) + (q[1] - b[0][1]).powi(2)).sqrt() / x_first.abs();
        assert!(
            dq < 1e-8,
            "step {step}: first sphere at {q:?} vs lammps {:?} ({dq:e})",
            &b[0][..2]
        );
    }
    w_max
}

#[test]
fn grain_against_the_fused_sphere_blade_matches_lammps() {
    // a spinning grain flying in -y at the plate's face between two spheres (x = 10 mm lies
    // between the centres at 9 and 11 mm), at a row's height: it touches two spheres at once
    let w = blade_case(
        [0.010, 0.002 + R + 1e-5, 0.004],
        [0.1, -0.8, 0.05],
        [0.0, 0.0, 80.0],
        0.5,
    );
    assert!(w > 0.5, "the blade hardly turned: {w}");
    // at the plate's end between two rows (the end spheres at x = 13 mm, z = 6 and 8 mm),
    // moving out along the plate and down across the rows
    let w = blade_case(
        [0.0145, 0.0037, 0.0068],
        [0.6, -0.5, -0.4],
        [30.0, -20.0, 10.0],
        0.3,
    );
    assert!(w > 0.1, "the blade hardly turned: {w}");
}

/// One grain in an enduring contact with LAMMPS's raised cone floor (`fix wall/gran/region`
/// on the decks' cone region, under gravity), against the native floor given LAMMPS's curved
/// R* and its wall lever R, with the cone's contact history `history`. Returns the largest
/// deviations of x (in R) and v (in the largest speed) over the run.
fn cone_roll_case(
    x0: [f64; 3],
    v0: [f64; 3],
    w0: [f64; 3],
    nrun: u64,
    history: shaker::dem::ConeHistory,
) -> (f64, f64) {
    use shaker::dem::{Floor, WallCurvature};
    let (e_in, mu, dt, every) = (0.862, 0.3, 1e-6, 100u64);
    let (rc, h, cap) = (0.045, 0.006, 0.003);
    let f = |v: f64| format!("{v:e}");
    let vars = [
        ("x0", f(x0[0])),
        ("y0", f(x0[1])),
        ("z0", f(x0[2])),
        ("vx", f(v0[0])),
        ("vy", f(v0[1])),
        ("vz", f(v0[2])),
        ("wx", f(w0[0])),
        ("wy", f(w0[1])),
        ("wz", f(w0[2])),
        ("e", format!("{e_in}")),
        ("mu", format!("{mu}")),
        ("dt", f(dt)),
        ("nrun", format!("{nrun}")),
        ("every", format!("{every}")),
    ];
    let snaps = run_lammps("cone_roll.in", &vars, &[]);
    let damping = Damping::tsuji_from_input(e_in);
    let container = Container {
        radius: rc,
        height: 0.2,
        floor: Floor::Up { h, cap },
        side_and_lid: false,
        has_floor: true,
    };
    let mut p = params(dt, mu, damping, container, Drive::gravity(9.81));
    p.wall = ContactLaw::pair(E, NU, mu, damping);
    p.wall_curvature = WallCurvature::Lammps;
    p.wall_lever_overlap = 0.0;
    p.cone_history = history;
    let mut sim = dem_support::sim(p, &[(x0, v0, w0)]);
    let vmax = snaps
        .iter()
        .map(|(_, r)| r[0][3..6].iter().map(|a| a * a).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    let (mut dx, mut dv) = (0.0f64, 0.0f64);
    for (step, rows) in &snaps {
        sim.run(step - sim.step).expect("native run");
        let (x, v) = (sim.state.x[0], sim.state.v[0]);
        for k in 0..3 {
            dx = dx.max((x[k] - rows[0][k]).abs() / R);
            dv = dv.max((v[k] - rows[0][3 + k]).abs() / vmax);
        }
    }
    (dx, dv)
}

/// LAMMPS's cone region is one contact (region_cone.cpp `surface_exterior`: the nearest of its
/// lateral face and caps, `iwall` 0), so a grain rolling from the cap over the ridge onto the
/// slope keeps its Mindlin history; the native floor's parts are separate faces, each starting
/// a fresh history. Measured: circling on the slope (no seam) the two agree to round-off
/// either way; over the ridge the native floor follows LAMMPS to round-off only with
/// `ConeHistory::Continuous`, and departs by ~1e-4 of the speed with its own `PerPart`.
#[test]
fn enduring_contacts_on_lammps_cone_floor_keep_one_history_over_the_ridge() {
    use shaker::dem::ConeHistory::{Continuous, PerPart};
    let s: f64 = 0.006 / 0.045;
    let c = 1.0 / (1.0 + s * s).sqrt();
    // resting on the cap off the axis, rolling outward over the ridge and down the slope
    let on_cap = [0.0015, 0.0, 0.006 + R - 1e-7];
    let (v, w) = ([0.05, 0.02, 0.0], [0.0, 25.0, 0.0]);
    let (dx, dv) = cone_roll_case(on_cap, v, w, 40_000, Continuous);
    let (px, pv) = cone_roll_case(on_cap, v, w, 40_000, PerPart);
    eprintln!(
        "over the ridge: continuous x {dx:.1e} R, v {dv:.1e}; per part x {px:.1e} R, v {pv:.1e}"
    );
    assert!(dx < 1e-10 && dv < 1e-10, "continuous: x {dx:e} R, v {dv:e}");
    assert!(pv > 1e-5, "per part should depart at the ridge: v {pv:e}");
    // on the slope at 10 mm, circling the axis: one face, no seam
    let rho = 0.010;
    let zs = 0.006 - s * (rho - 0.003);
    let on_slope = [rho + R * s * c, 0.0, zs + R * c - 1e-7];
    for history in [Continuous, PerPart] {
        let (dx, dv) = cone_roll_case(on_slope, [0.0, 0.2, 0.0], [0.0; 3], 40_000, history);
        eprintln!("around the slope ({history:?}): x {dx:.1e} R, v {dv:.1e}");
        assert!(
            dx < 1e-10 && dv < 1e-10,
            "{history:?}: x {dx:e} R, v {dv:e}"
        );
    }
}

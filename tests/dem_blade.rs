//! The native blade as the decks' body (`BladeBody::Spheres`, a plate of fused spheres) in a
//! shaken bed: the run resumes from a checkpoint bit for bit (the per-grain sphere histories
//! and their ids included), the grain re-sort moves the histories with their grains, and a
//! grain resting in the valley between two spheres sits where Hertz's law puts it. The contact itself is checked against LAMMPS in
//! tests/dem_lammps.rs and for angular momentum in tests/dem_frames.rs.

mod dem_support;
use dem_support::*;
use shaker::dem::blade::{SphereRow, SPHERE_SLOTS};
use shaker::dem::contact::damping::Damping;
use shaker::dem::{checkpoint, BladeBody, BladeParams, Container, Simulation, State};

/// A shaken bed of grains around a blade of fused spheres in a raised-cone container.
fn bed(reorder: bool) -> Simulation {
    let (mut p, _) = small_shaken_cone();
    let (length, thickness, height, inertia) = (0.02, 0.003, 0.006, 2e-8);
    p.blade = Some(BladeParams {
        length,
        thickness,
        height,
        bottom: 0.002 + 0.0045,
        inertia,
        body: BladeBody::Spheres(SphereRow::fused(length, thickness, height, inertia)),
    });
    p.reorder = reorder;
    // grains on a 4.3 mm lattice on both sides of the plate (from 0.3 mm off its spheres), over its height
    // and a layer above it, with seeded random velocities of up to 0.4 m/s
    let mut s = State::default();
    let mut seed = 7u64;
    let mut u = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let h = 0.0043;
    for iz in 0..3 {
        for ix in -3..=3 {
            for iy in 0..6 {
                let y = (0.0038 + (iy / 2) as f64 * h) * if iy % 2 == 0 { 1.0 } else { -1.0 };
                let x = [ix as f64 * h, y, 0.0075 + iz as f64 * h];
                if x[0].hypot(x[1]) < 0.015 - 1.5 * R {
                    s.push(x, [0.4 * u(), 0.4 * u(), 0.4 * u()], [0.0; 3], R, RHO);
                }
            }
        }
    }
    Simulation::new(p, s, 0.0).expect("setup")
}

/// The most spheres one grain touches in the current state.
fn most_spheres_touched(sim: &Simulation) -> usize {
    sim.blade_ids
        .chunks(SPHERE_SLOTS)
        .map(|s| s.iter().filter(|&&i| i != 0).count())
        .max()
        .unwrap_or(0)
}

#[test]
fn a_bed_with_the_sphere_blade_resumes_bit_for_bit() {
    let mut a = bed(true);
    assert_eq!(a.blade_ids.len(), a.state.len() * SPHERE_SLOTS);
    let mut most = 0;
    for _ in 0..8_000 {
        a.run(1).expect("run");
        most = most.max(most_spheres_touched(&a));
    }
    assert!(most >= 1, "no grain touched the blade");
    let b0 = a.blade.expect("blade");
    assert!(
        b0.omega != 0.0 && b0.theta != 0.0,
        "the blade did not move: {b0:?}"
    );
    let dir = tempfile::tempdir().expect("tmp");
    let ck = dir.path().join("ck.dem");
    checkpoint::save(&ck, &a, "x", &[]).expect("save");
    let mut b = bed(true);
    checkpoint::load(&ck, &mut b, "x").expect("load");
    assert_eq!(a.blade_ids, b.blade_ids);
    a.run(3_000).expect("run");
    b.run(3_000).expect("run");
    assert_eq!(a.state, b.state);
    assert_eq!(a.blade, b.blade);
    assert_eq!(a.blade_hist, b.blade_hist);
    assert_eq!(a.blade_ids, b.blade_ids);
    // the same bed with a box blade cannot read it: the layouts differ
    let mut boxed = bed(true);
    if let Some(bp) = boxed.params.blade.as_mut() {
        bp.body = BladeBody::Box;
    }
    let boxed = Simulation::new(boxed.params.clone(), boxed.state.clone(), 0.0).expect("box");
    let mut boxed = boxed;
    assert!(checkpoint::load(&ck, &mut boxed, "x").is_err());
}

#[test]
fn the_grain_re_sort_carries_the_sphere_histories() {
    // with and without the re-sort, over a short stretch (before chaos amplifies rounding),
    // every grain (by id) has the same sphere contacts with the same histories
    let mut a = bed(true);
    let mut b = bed(false);
    a.run(3_000).expect("a");
    b.run(3_000).expect("b");
    // on to a step at which some grain touches the blade
    while most_spheres_touched(&a) == 0 && a.step < 9_000 {
        a.run(1).expect("a");
        b.run(1).expect("b");
    }
    assert!(a.nbr.builds > 2, "no rebuild happened");
    assert_ne!(a.state.id, b.state.id, "the grains were not reordered");
    let mut contacts = 0;
    for (ia, &id) in a.state.id.iter().enumerate() {
        let ib = b.state.id.iter().position(|&x| x == id).expect("id");
        let slots = |k: usize| k * SPHERE_SLOTS..(k + 1) * SPHERE_SLOTS;
        assert_eq!(a.blade_ids[slots(ia)], b.blade_ids[slots(ib)], "grain {id}");
        for (ha, hb) in a.blade_hist[slots(ia)].iter().zip(&b.blade_hist[slots(ib)]) {
            for k in 0..3 {
                assert!(
                    (ha[k] - hb[k]).abs() < 1e-12,
                    "grain {id}: {ha:?} vs {hb:?}"
                );
            }
        }
        contacts += a.blade_ids[slots(ia)].iter().filter(|&&i| i != 0).count();
    }
    assert!(contacts > 0, "no grain touches the blade at the end");
}

/// A frictionless grain resting on the plate's top edge in the valley between two neighbouring
/// spheres (centres a distance s apart, grain centre above their midpoint): it touches both,
/// and each contact carries F = (4/3) E* sqrt(R*) delta^(3/2) along the line of centres with
/// R* = R a/(R + a), so 2 F cos(phi) = m g with sin(phi) = (s/2)/(a + R - delta). The blade
/// takes no torque (every force lies in its plane).
#[test]
fn a_grain_in_the_valley_between_two_spheres_rests_on_both_at_the_hertz_height() {
    let (length, thickness, height, inertia) = (0.02, 0.003, 0.006, 2e-8);
    let row = SphereRow::fused(length, thickness, height, inertia);
    let centres = row.centres();
    let k = row.nx * (row.nz - 1) + row.nx / 2;
    let (x1, top) = centres[k];
    let x2 = centres[k + 1].0;
    let bottom = 0.01;
    let z_top = bottom + 0.5 * height + top;
    let (a, half) = (row.radius, 0.5 * (x2 - x1));
    let mut p = params(
        1e-7,
        0.0,
        Damping::tsuji_for_restitution(0.3),
        Container::none(),
        shaker::dem::Drive::gravity(9.81),
    );
    p.blade = Some(BladeParams {
        length,
        thickness,
        height,
        bottom,
        inertia,
        body: BladeBody::Spheres(row),
    });
    let xm = 0.5 * (x1 + x2);
    let z0 = z_top + ((a + R).powi(2) - half * half).sqrt();
    let mut sim = sim(p, &[([xm, 0.0, z0], [0.0; 3], [0.0; 3])]);
    sim.run(40_000).expect("run");
    let touched: Vec<u16> = sim.blade_ids[..SPHERE_SLOTS]
        .iter()
        .copied()
        .filter(|&i| i != 0)
        .collect();
    assert_eq!(
        touched,
        vec![k as u16 + 1, k as u16 + 2],
        "the grain must rest on both spheres"
    );
    let (x, v) = (sim.state.x[0], sim.state.v[0]);
    assert!(v.iter().all(|c| c.abs() < 1e-6), "not at rest: {v:?}");
    assert!(
        (x[0] - xm).abs() < 1e-12 && x[1] == 0.0,
        "left the valley: {x:?}"
    );
    // Hertz: solve 2 F(delta) cos(phi(delta)) = m g by fixed point
    let e_star = E / (2.0 * (1.0 - NU * NU));
    let r_star = R * a / (R + a);
    let mut delta = 0.0f64;
    for _ in 0..100 {
        let cos = (1.0 - (half / (a + R - delta)).powi(2)).sqrt();
        let f = mass() * 9.81 / (2.0 * cos);
        delta = (f / (4.0 / 3.0 * e_star * r_star.sqrt())).powf(2.0 / 3.0);
    }
    let z = z_top + ((a + R - delta).powi(2) - half * half).sqrt();
    assert!(delta > 5e-8, "{delta}");
    assert!(
        (x[2] - z).abs() < 1e-3 * delta,
        "resting at {} m, Hertz {z} m (overlap {delta:e} m, off by {:e} m)",
        x[2],
        x[2] - z
    );
    let b = sim.blade.expect("blade");
    assert_eq!((b.omega, b.theta), (0.0, 0.0), "the blade turned: {b:?}");
}

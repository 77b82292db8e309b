//! The contact parameters of the generated decks against the real `lmp`: head-on restitution
//! of the inverted Tsuji input (PITFALLS item 4), a wall rebound with the wall workarounds
//! (items 1, 4b), and the static overlap of a grain resting on the floor (item 1).

mod lammps_util;

use shaker::deck::restitution::tsuji_input;
use shaker::deck::{lammps, num};

const SETUP: &str = "units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\ncomm_modify vel yes\n\
region box block -0.02 0.02 -0.02 0.02 -0.02 0.02 units box\ncreate_box 1 box\n";

fn last_row(log: &str, cols: usize) -> Vec<f64> {
    log.lines()
        .rev()
        .find_map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|t| t.parse().ok())
                .collect();
            (v.len() == cols && l.split_whitespace().count() == cols).then_some(v)
        })
        .expect("a thermo row")
}

/// Head-on collision of two 4 mm grains at relative speed 1 m/s; returns the restitution.
fn head_on(e_in: f64) -> f64 {
    let tmp = tempfile::tempdir().unwrap();
    let deck = format!(
        "{SETUP}create_atoms 1 single -2.01e-3 0 0 units box\ncreate_atoms 1 single 2.01e-3 0 0 units box\n\
set atom * diameter 4e-3 density 7850\nset atom 1 vx 0.5\nset atom 2 vx -0.5\npair_style granular\n\
pair_coeff * * hertz/material 2e9 {} 0.3 tangential mindlin NULL 1.0 0.3 damping tsuji\n\
neighbor 1e-3 bin\ntimestep 1e-7\nfix 1 all nve/sphere\nvariable dv equal vx[2]-vx[1]\n\
thermo_style custom step v_dv\nthermo_modify format float %.15g\nthermo 1000\nrun 3000\n",
        num(e_in)
    );
    let log = lammps_util::lmp(tmp.path(), &deck);
    last_row(&log, 2)[1] / 1.0
}

#[test]
fn inverted_tsuji_input_restitutes_the_configured_e_head_on() {
    for e in [0.9, 0.7] {
        let e_in = tsuji_input(e);
        let measured = head_on(e_in);
        // dt = 1e-7 s is ~1/600 of the contact: the integration error is below 1e-4
        assert!(
            (measured - e).abs() < 5e-4,
            "e = {e}: input {e_in} restitutes {measured}"
        );
    }
    // and the raw polynomial does not (PITFALLS item 4): 0.9 in gives ~0.928
    assert!((head_on(0.9) - 0.928).abs() < 2e-3);
}

/// A grain dropped on the generated deck's floor wall: rebound speed ratio and resting overlap.
#[test]
fn wall_rebound_and_static_overlap_use_the_grain_grain_modulus() {
    let tmp = tempfile::tempdir().unwrap();
    let (w, points) = lammps_util::workflow(
        tmp.path(),
        &format!(
            "{}settle_time = 0.0\nrun_time = 1e-3\noutput_interval = 1e-3\n",
            lammps_util::BASE
        ),
    );
    let plan = lammps::plan(&points[0]).unwrap();
    let g = &w.workflow.system.grains;
    // the wall line of the deck, exactly as rendered
    let model = &lammps::render(&points[0], &Default::default())
        .unwrap()
        .files[1]
        .1;
    let wall = model
        .lines()
        .find(|l| l.starts_with("fix         wfloor"))
        .unwrap();
    let wmodel = wall
        .split("granular ")
        .nth(1)
        .unwrap()
        .split(" region")
        .next()
        .unwrap();
    assert!(wmodel.contains(&num(plan.wall_modulus)) && wmodel.contains(&num(plan.kt)));
    let deck = format!(
        "{SETUP}create_atoms 1 single 0 0 2.2e-3 units box\nset atom * diameter {} density {}\nset atom 1 vz -0.5\n\
pair_style granular\npair_coeff * * hertz/material 2e9 0.9 0.3 tangential mindlin NULL 1.0 0.3 damping tsuji\n\
region floor plane 0 0 0 0 0 1 side in units box\nfix w all wall/gran/region granular {wmodel} region floor\n\
timestep 1e-7\nfix 1 all nve/sphere\nvariable vz equal vz[1]\nvariable z equal z[1]\n\
thermo_style custom step v_vz v_z\nthermo_modify format float %.15g\nthermo 100\nrun 60000\n\
set atom 1 z {} vz 0\nfix g all gravity 9.81 vector 0 0 -1\nrun 400000\n",
        num(g.diameter),
        num(g.density),
        num(0.5 * g.diameter)
    );
    let log = lammps_util::lmp(tmp.path(), &deck);
    let rows: Vec<Vec<f64>> = log
        .lines()
        .filter_map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .filter_map(|t| t.parse().ok())
                .collect();
            (v.len() == 3 && l.split_whitespace().count() == 3).then_some(v)
        })
        .collect();
    // free flight after the bounce (no gravity in the first run): rebound speed / impact speed
    let rebound = rows.iter().find(|r| r[0] == 60000.0).unwrap()[1];
    assert!(
        (rebound / 0.5 - 0.9).abs() < 5e-4,
        "wall restitution {}",
        rebound / 0.5
    );
    // at rest under gravity: m g = (4/3) E* sqrt(R) delta^(3/2) with E* = E / (2 (1 - nu^2))
    let z = rows.last().unwrap()[2];
    let r = 0.5 * g.diameter;
    let delta = r - z;
    let m = shaker::config::grain_mass(g);
    let e_star = g.young_modulus / (2.0 * (1.0 - g.poisson_ratio.powi(2)));
    let expected = (m * 9.81 / (4.0 / 3.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    assert!(
        (delta / expected - 1.0).abs() < 1e-3,
        "overlap {delta} vs Hertz {expected}"
    );
}

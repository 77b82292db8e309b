//! Deck rendering: deterministic, made of typed values only, every PITFALLS workaround present;
//! `shaker deck` selects points by `gamma=` or id; the floor regions of the three orientations
//! hold the grains above the floor surface z_f(r) in the real `lmp`.

mod lammps_util;

use shaker::deck::{lammps, num};

/// The two deck files and the plan of `BASE` with workflow seed `seed`.
fn deck_text_seed(seed: u64) -> (String, String, lammps::Plan) {
    let tmp = tempfile::tempdir().unwrap();
    let base = lammps_util::BASE.replace("seed = 7", &format!("seed = {seed}"));
    let (_, points) = lammps_util::workflow(
        tmp.path(),
        &format!("{base}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 1e-4\n"),
    );
    let d = lammps::render(&points[0], &Default::default()).unwrap();
    assert_eq!(
        d,
        lammps::render(&points[0], &Default::default()).unwrap(),
        "not deterministic"
    );
    (
        d.files[0].1.clone(),
        d.files[1].1.clone(),
        lammps::plan(&points[0]).unwrap(),
    )
}

#[test]
fn decks_are_deterministic_and_apply_every_pitfall_workaround() {
    let (main, model, plan) = deck_text_seed(7);
    for needle in [
        "atom_modify map array",
        "processors  * * 1",
        "comm_modify vel yes",
        "pair_style  granular",
    ] {
        assert!(
            main.contains(needle) || model.contains(needle),
            "missing {needle}"
        );
    }
    for l in main
        .lines()
        .chain(model.lines())
        .filter(|l| l.starts_with("region"))
    {
        assert!(l.contains("units box"), "region without units box: {l}");
    }
    // wall modulus E/(1+nu) and the explicit tangential stiffness, on both wall fixes
    let walls: Vec<&str> = model
        .lines()
        .filter(|l| l.contains("wall/gran/region"))
        .collect();
    assert_eq!(walls.len(), 2);
    assert_eq!(plan.wall_modulus, 2e9 / 1.3);
    for w in &walls {
        assert!(
            w.contains(&format!("hertz/material {} ", num(plan.wall_modulus))),
            "{w}"
        );
        assert!(w.contains(&format!("mindlin {} ", num(plan.kt))), "{w}");
        assert!(w.contains(&format!(" {} ", num(plan.damping_coeff))), "{w}");
    }
    let code: String = model
        .lines()
        .map(|l| l.split('#').next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    // for a patched lmp (walls already mix like pairs) E itself goes to the walls
    let patched = lammps::Options {
        patched_walls: true,
        ..Default::default()
    };
    let tmp = tempfile::tempdir().unwrap();
    let (_, points) = lammps_util::workflow(
        tmp.path(),
        &format!(
            "{}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 1e-4\n",
            lammps_util::BASE
        ),
    );
    let pm = &lammps::render(&points[0], &patched).unwrap().files[1].1;
    let pw: Vec<&str> = pm
        .lines()
        .filter(|l| l.contains("wall/gran/region"))
        .collect();
    assert_eq!(pw.len(), 2);
    assert!(pw
        .iter()
        .all(|w| w.contains("hertz/material 2e9 ")
            && w.contains(&format!("mindlin {} ", num(plan.kt)))));
    assert!(!code.contains("wiggle") && !code.contains("mindlin NULL") && !code.contains("shell"));
    // the numbers parse back to the plan's values exactly
    let dt: f64 = model
        .lines()
        .find(|l| l.starts_with("timestep"))
        .unwrap()
        .split_whitespace()
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(dt, plan.dt);
    // container frame: static regions; lab frame: every wall region moves, none is a union
    assert!(!model.contains("move NULL NULL"));
    let tmp = tempfile::tempdir().unwrap();
    let text = lammps_util::BASE.replace("gamma = 40.0", "gamma = 40.0\nframe = \"lab\"");
    let (_, points) = lammps_util::workflow(
        tmp.path(),
        &format!("{text}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 1e-4\n"),
    );
    let lab = &lammps::render(&points[0], &Default::default())
        .unwrap()
        .files[1]
        .1;
    let moving: Vec<&str> = lab.lines().filter(|l| l.starts_with("region")).collect();
    assert_eq!(moving.len(), 2);
    assert!(moving.iter().all(|l| l.contains("move NULL NULL v_zw")
        && !l.contains("union")
        && !l.contains("intersect")));
    assert!(lab.contains("fix         grav grains gravity 9.81e0 vector 0 0 -1"));
    // a different workflow seed changes the deck's random seeds only
    let (main2, model2, _) = deck_text_seed(8);
    assert_ne!(main2, main);
    let differing: Vec<(&str, &str)> = main
        .lines()
        .zip(main2.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert!(
        differing.iter().all(|(a, _)| a.starts_with("# point")
            || a.starts_with("create_atoms 1")
            || a.starts_with("velocity")),
        "{differing:?}"
    );
    assert_eq!(
        model
            .lines()
            .filter(|l| !l.starts_with("# point"))
            .collect::<Vec<_>>(),
        model2
            .lines()
            .filter(|l| !l.starts_with("# point"))
            .collect::<Vec<_>>()
    );
}

#[test]
fn shaker_deck_selects_points_by_gamma_or_id() {
    let tmp = tempfile::tempdir().unwrap();
    let text = lammps_util::BASE.replace("gamma = 40.0", "gamma = [20.0, 39.8]");
    let wf = tmp.path().join("wf.toml");
    std::fs::write(
        &wf,
        format!("{text}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 1e-4\n"),
    )
    .unwrap();
    let shaker = env!("CARGO_BIN_EXE_shaker");
    let run = |args: &[&str]| {
        shaker::spawn::command(shaker)
            .arg("deck")
            .arg(&wf)
            .args(args)
            .output()
            .unwrap()
    };
    let o = run(&["--point", "gamma=39.8", "-o"]);
    assert!(!o.status.success()); // -o needs a value
    let out = tmp.path().join("d");
    let o = run(&["--point", "gamma=39.8", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let by_gamma = std::fs::read_to_string(out.join("in.model")).unwrap();
    assert!(by_gamma.contains("Gamma = 3.98e1"));
    // by id, into the point directory of the workspace (points/ID/deck, as `shaker make` writes it) by default
    let o = run(&["--point", "gamma-39.8"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("ws/points/gamma-39.8/deck/in.model")).unwrap(),
        by_gamma
    );
    // ambiguous and unknown selections are errors naming the points
    let o = run(&[]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("gamma-20"));
    let o = run(&["--point", "gamma=5"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no point matches"));
}

/// Height of the floor surface at radius r for the container of `BASE` (R = 15 mm, h = 2 mm,
/// r_cap = 3 mm).
fn floor(orientation: &str, r: f64) -> f64 {
    let (big_r, h, cap) = (0.015, 0.002, 0.003);
    let s = h / big_r;
    match orientation {
        "up" => {
            if r <= cap {
                h
            } else {
                h - s * (r - cap)
            }
        }
        "down" => {
            if r <= cap {
                0.0
            } else {
                s * (r - cap)
            }
        }
        _ => 0.0,
    }
}

#[test]
fn floors_of_every_orientation_hold_the_grains() {
    for orientation in ["up", "down", "flat"] {
        let tmp = tempfile::tempdir().unwrap();
        let text = lammps_util::BASE.replace(
            "orientation = \"up\"",
            &format!("orientation = \"{orientation}\""),
        );
        let text = format!("{text}settle_time = 0.05\nrun_time = 0.002\noutput_interval = 1e-3\ndump_interval = 1e-3\n");
        let (w, points) = lammps_util::workflow(tmp.path(), &text);
        let dir = tmp.path().join("p");
        lammps_util::run(&w, &points[0], &dir, false)
            .unwrap_or_else(|e| panic!("{orientation}: {e:#}"));
        let snaps = shaker::dump::read_file(&dir.join("dump.0.bin"), None)
            .into_result()
            .unwrap();
        let last = snaps.last().unwrap();
        let (x, y, z) = (
            last.column("x").unwrap(),
            last.column("y").unwrap(),
            last.column("z").unwrap(),
        );
        let radius = 0.002;
        let mut lowest_gap = f64::INFINITY;
        for i in 0..x.len() {
            let r = x[i].hypot(y[i]);
            assert!(
                r <= 0.015 - radius + 1e-4,
                "{orientation}: grain {i} through the side wall at r = {r}"
            );
            // the centre is at least (radius - overlap) above the surface along its normal; the
            // vertical gap is then above radius * cos(slope) - overlap
            let gap = z[i] - floor(orientation, r);
            lowest_gap = lowest_gap.min(gap);
            assert!(
                gap > 0.9 * radius,
                "{orientation}: grain {i} at r = {r}, z = {} below the floor",
                z[i]
            );
        }
        // after 0.05 s the bed rests on the floor: the lowest grain touches it
        assert!(
            lowest_gap < 1.1 * radius,
            "{orientation}: no grain on the floor (lowest gap {lowest_gap})"
        );
    }
}

#[test]
fn a_given_initial_state_replaces_the_insertion_and_travels_verbatim() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, points) = lammps_util::workflow(
        tmp.path(),
        &format!(
            "{}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 1e-4\n",
            lammps_util::BASE
        ),
    );
    let p = &points[0];
    let params = shaker::engine::native::dem_params(p).unwrap();
    let st = shaker::engine::native::initial_state(p, &params).unwrap();
    let plan = lammps::plan(p).unwrap();
    let data = tmp.path().join("bed.data");
    let g = &p.config.system.grains;
    shaker::deck::data::write_lammps_data(&data, &st, g.density, plan.box_lo, plan.box_hi).unwrap();
    let own = lammps::render(p, &Default::default()).unwrap();
    let opts = lammps::Options {
        initial_state: Some(data.clone()),
        ..Default::default()
    };
    let d = lammps::render(p, &opts).unwrap();
    let main = &d.files[0].1;
    assert!(main.contains(&format!("read_data   {}", lammps::INITIAL_DATA)));
    for gone in [
        "create_atoms 1 ",
        "velocity    grains create",
        "lattice     sc",
    ] {
        assert!(
            own.files[0].1.contains(gone) && !main.contains(gone),
            "{gone}\n{main}"
        );
    }
    // settling, kick and shaking as without the option; in.model unchanged
    let tail = |s: &str| s[s.find("include     in.model").unwrap()..].to_string();
    assert_eq!(tail(main), tail(&own.files[0].1));
    assert!(main.contains("velocity    grains set NULL NULL") && main.contains("upto pre no"));
    assert_eq!(d.files[1], own.files[1]);
    // the data file travels bit for bit and reads back as the native state
    let copy = d
        .files
        .iter()
        .find(|f| f.0 == lammps::INITIAL_DATA)
        .unwrap();
    assert_eq!(copy.1, std::fs::read_to_string(&data).unwrap());
    let back = shaker::deck::data::read_lammps_data(&data).unwrap();
    assert_eq!((back.x, back.v), (st.x, st.v));
    // a missing file is an error naming it
    let bad = lammps::Options {
        initial_state: Some(tmp.path().join("missing.data")),
        ..Default::default()
    };
    let e = lammps::render(p, &bad).unwrap_err().to_string();
    assert!(e.contains("missing.data"), "{e}");
}

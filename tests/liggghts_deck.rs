//! The LIGGGHTS deck as text: determinism, `hard_particles` exactly when E > 1e9, the
//! restitution input of the tsuji (physical e) convention, refusal of what LIGGGHTS cannot do,
//! and failure detection through the shared diagnosis (`engine::lammps::diagnose`) on a real
//! LIGGGHTS error.

mod liggghts_util;

use shaker::deck::liggghts::{input_restitution, render, Options, MAIN};
use shaker::deck::restitution::{hertz_restitution, liggghts_alpha};
use std::process::Stdio;

fn point(extra: &str) -> shaker::config::Point {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 2e-4\n{extra}",
        liggghts_util::BASE
    );
    let (_, p) = liggghts_util::workflow(tmp.path(), &text);
    p[0].clone()
}

fn main_text(p: &shaker::config::Point) -> String {
    let d = render(p, &Options::default()).unwrap();
    assert_eq!(d.main(), MAIN);
    d.files[0].1.clone()
}

#[test]
fn deck_is_deterministic_and_names_every_file() {
    let p = point("");
    let (a, b) = (
        render(&p, &Options::default()).unwrap(),
        render(&p, &Options::default()).unwrap(),
    );
    assert_eq!(a, b);
    let names: Vec<&str> = a.files.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "in.shaker",
            "grains.data",
            "side.stl",
            "floor.stl",
            "lid.stl"
        ]
    );
    let data = &a.files[1].1;
    assert!(data.contains("\n150 atoms\n3 atom types\n"));
    // the on-the-fly series has the six columns the engine reads
    assert!(a.files[0]
        .1
        .contains("\"${step} ${Om} ${OmI} ${zw} ${KE} ${hbed}\""));
}

#[test]
fn hard_particles_exactly_above_1e9() {
    assert!(main_text(&point("")).contains("\nhard_particles yes"));
    let text = liggghts_util::BASE
        .replace(
            "damping = \"restitution\"",
            "damping = \"restitution\"\nyoung_modulus = 5e8",
        )
        .replace("timestep = 1e-6", "timestep = 2e-6");
    let tmp = tempfile::tempdir().unwrap();
    let (_, p) = liggghts_util::workflow(
        tmp.path(),
        &format!("{text}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 2e-4\n"),
    );
    assert!(!main_text(&p[0]).contains("hard_particles"));
}

#[test]
fn tsuji_convention_gets_the_input_that_restitutes_e() {
    for e in [0.5, 0.7, 0.9, 0.95] {
        let e_in = input_restitution(e);
        let got = hertz_restitution(liggghts_alpha(e_in));
        assert!(
            (got - e).abs() < 1e-6,
            "e = {e}: input {e_in} restitutes {got}"
        );
    }
    // LIGGGHTS's law given 0.9 restitutes 0.9000004 (reduced ODE), so the input is just below 0.9
    let e_in = input_restitution(0.9);
    eprintln!(
        "input for e = 0.9: {e_in}, it restitutes {}",
        hertz_restitution(liggghts_alpha(e_in))
    );
    assert!(e_in < 0.9 && e_in > 0.9 - 1e-5, "{e_in}");
    let text = liggghts_util::BASE.replace("damping = \"restitution\"", "damping = \"tsuji\"");
    let tmp = tempfile::tempdir().unwrap();
    let (_, p) = liggghts_util::workflow(
        tmp.path(),
        &format!("{text}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 2e-4\n"),
    );
    let deck = main_text(&p[0]);
    assert!(
        deck.contains(&format!(
            "coefficientRestitution peratomtypepair 3 {e_in:e} "
        )),
        "{deck}"
    );
}

#[test]
fn viscoelastic_damping_is_refused() {
    let text = liggghts_util::BASE.replace(
        "damping = \"restitution\"",
        "damping = \"viscoelastic\"\nviscoelastic_eta = 1e4",
    );
    let tmp = tempfile::tempdir().unwrap();
    let (_, p) = liggghts_util::workflow(
        tmp.path(),
        &format!("{text}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 2e-4\n"),
    );
    let e = render(&p[0], &Options::default()).unwrap_err().to_string();
    assert!(e.contains("viscoelastic") && e.contains("LIGGGHTS"), "{e}");
    let o = Options {
        segments: 256,
        ..Options::default()
    };
    let e = render(&point(""), &o).unwrap_err().to_string();
    assert!(e.contains("256"), "{e}");
}

#[test]
fn a_liggghts_error_is_reported_with_its_log_line() {
    // the deck without `hard_particles yes`: LIGGGHTS refuses E = 2e9 at the material fixes
    let dir = tempfile::tempdir().unwrap();
    let mut d = render(
        &point(""),
        &Options {
            segments: 16,
            ..Options::default()
        },
    )
    .unwrap();
    d.files[0].1 = d.files[0]
        .1
        .lines()
        .filter(|l| !l.starts_with("hard_particles"))
        .map(|l| format!("{l}\n"))
        .collect();
    d.write_to(dir.path()).unwrap();
    let out = shaker::spawn::command(liggghts_util::bin())
        .current_dir(dir.path())
        .args(["-in", MAIN, "-log", "log.liggghts"])
        .stdin(Stdio::null())
        .output()
        .expect("run liggghts");
    let tail = String::from_utf8_lossy(&out.stdout).to_string();
    let why = shaker::engine::lammps::diagnose(
        dir.path(),
        &dir.path().join("log.liggghts"),
        out.status.code(),
        &tail,
    )
    .expect("the failure is detected");
    assert!(why.contains("hard_particles"), "{why}");
    // LIGGGHTS 3.8.0 prints no `Last command:` for errors raised at setup: the log line is named
    assert!(why.contains("log.liggghts:"), "no log line in: {why}");
}

#[test]
fn a_given_initial_state_becomes_the_grains_of_the_data_file() {
    let p = point("");
    let params = shaker::engine::native::dem_params(&p).unwrap();
    let mut st = shaker::engine::native::initial_state(&p, &params).unwrap();
    for (i, w) in st.omega.iter_mut().enumerate() {
        *w = [0.5 * i as f64, -1.0, 3.25]; // angular velocities travel too
    }
    let plan = shaker::deck::lammps::plan(&p).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("bed.data");
    let g = &p.config.system.grains;
    shaker::deck::data::write_lammps_data(&data, &st, g.density, plan.box_lo, plan.box_hi).unwrap();
    let opts = Options {
        initial_state: Some(data),
        ..Options::default()
    };
    let d = render(&p, &opts).unwrap();
    assert_ne!(d, render(&p, &Options::default()).unwrap());
    let grains = d
        .files
        .iter()
        .find(|f| f.0 == shaker::deck::liggghts::DATA)
        .unwrap();
    // atom_style granular has the columns of atom_style sphere: read it back as such
    let out = tmp.path().join("grains.data");
    std::fs::write(&out, &grains.1).unwrap();
    let back = shaker::deck::data::read_lammps_data(&out).unwrap();
    assert_eq!((&back.x, &back.v, &back.omega), (&st.x, &st.v, &st.omega));
    assert!(back.radius.iter().all(|r| *r == 0.5 * g.diameter));
    assert!(back.mass.iter().zip(&st.mass).all(|(a, b)| a == b));
}

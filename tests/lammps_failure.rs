//! A forced failure gives a clear error: a time step far too large for the contacts makes the
//! grains fly through the walls and out of the box (lost atoms), and the error names LAMMPS's
//! message and the deck line of the failing run command.

mod lammps_util;

#[test]
fn too_large_time_step_is_reported_with_the_lammps_message_and_deck_line() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}settle_time = 0.05\nrun_time = 0.01\noutput_interval = 1e-3\n",
        lammps_util::BASE
    );
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    let mut p = points[0].clone();
    // the validated point has dt = 1e-6; 2e-4 s is longer than the whole contact (~5e-5 s)
    p.config.run.timestep = Some(2e-4);
    let dir = tmp.path().join("p");
    let err = lammps_util::run(&w, &p, &dir, false).expect_err("the run must fail");
    let msg = format!("{err:#}");
    eprintln!("{msg}");
    assert!(msg.contains("LAMMPS failed"), "{msg}");
    assert!(msg.contains("ERROR") || msg.contains("NaN"), "{msg}");
    assert!(msg.contains("Lost atoms") || msg.contains("NaN"), "{msg}");
    assert!(
        msg.contains("in.shaker:") && msg.contains("run"),
        "no deck line in: {msg}"
    );
    assert!(!dir.join("series.h5").exists());
}

#[test]
fn missing_binary_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}settle_time = 0.0\nrun_time = 1e-3\noutput_interval = 1e-4\n[engines]\nlammps = \"/nonexistent/lmp\"\n",
        lammps_util::BASE
    );
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    std::env::remove_var("SHAKER_LMP");
    let err = lammps_util::run(&w, &points[0], &tmp.path().join("p"), false).expect_err("no lmp");
    let msg = format!("{err:#}");
    assert!(
        msg.contains("/nonexistent/lmp") && msg.contains("SHAKER_LMP"),
        "{msg}"
    );
}

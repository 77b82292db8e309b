//! The lab-frame drive of the LIGGGHTS deck: `fix move/mesh ... wiggle` defined at the end of
//! settling moves the walls as z_w = A sin(w (t - t_s)) (not A (1 - cos w t), PITFALLS item 5).
//! A single grain resting on a flat floor at Gamma = 0.5 (never leaves it) rides with the
//! floor: z(t) - z(t_s) = A sin(w (t - t_s)) up to the change of its Hertz overlap with the
//! load m g (1 + Gamma sin): delta ~ (m g_eff)^(2/3), a few percent of A here.

mod liggghts_util;

use shaker::deck::liggghts::DUMP_COLUMNS;
use shaker::dump;

#[test]
fn lab_frame_floor_moves_as_a_sine_from_the_end_of_settling() {
    let tmp = tempfile::tempdir().unwrap();
    let text = r#"
[workflow]
name = "t"
workspace = "ws"
[system.grains]
damping = "restitution"
restitution = 0.3
friction = 0.0
[system.container]
radius = 0.01
height = 0.03
orientation = "flat"
[drive]
frequency = 20
gamma = 0.5
frame = "lab"
[run]
engine = "liggghts"
n_grains = 1
timestep = 2e-6
seed = 3
settle_time = 0.06
run_time = 0.05
output_interval = 1e-3
dump_interval = 1e-3
"#;
    let (w, points) = liggghts_util::workflow(tmp.path(), text);
    let dir = tmp.path().join("p");
    liggghts_util::run(&w, &points[0], &dir, 16).unwrap_or_else(|e| panic!("{e:#}"));
    let cols: Vec<String> = DUMP_COLUMNS.iter().map(|c| c.to_string()).collect();
    let snaps = dump::read_file(&dir.join("dump.bin"), Some(&cols))
        .into_result()
        .unwrap();
    let z = |s: &dump::Snapshot| s.column("z").unwrap()[0];
    let settle = 30_000u64;
    let at_ts = snaps.iter().find(|s| s.timestep == settle).expect("t_s");
    let z_s = z(at_ts);
    // resting on the floor at z = R minus the overlap
    assert!((z_s - 0.002).abs() < 1e-5, "z at t_s {z_s}");
    let v_s = at_ts.column("vz").unwrap()[0];
    assert!(v_s.abs() < 1e-3, "not at rest at t_s: vz = {v_s}");
    let wd = 2.0 * std::f64::consts::PI * 20.0;
    let amp = 0.5 * 9.81 / (wd * wd);
    let mut worst: f64 = 0.0;
    for s in snaps.iter().filter(|s| s.timestep > settle) {
        let t = (s.timestep - settle) as f64 * 2e-6;
        let dz = z(s) - z_s;
        worst = worst.max((dz - amp * (wd * t).sin()).abs());
        // A (1 - cos) would put the grain 2A up at half a period
        if (t * 20.0 - 0.5).abs() < 1e-9 {
            assert!(dz.abs() < 0.1 * amp, "half a period: dz = {dz}, A = {amp}");
        }
    }
    eprintln!("lab frame: worst |dz - A sin| = {worst:e} m, A = {amp:e} m");
    assert!(worst < 0.05 * amp, "{worst} vs A = {amp}");
}

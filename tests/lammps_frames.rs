//! Container frame (static walls, g_eff(t), velocity kick -A w at t_s) and lab frame (walls
//! moving as z_w = A sin(w (t - t_s))) give the same single-grain bounce in relative
//! coordinates: z_c(t) = z_l(t) - z_w(t), v_c(t) = v_l(t) - A w cos(w (t - t_s)).

mod lammps_util;

use shaker::dump;

fn bounce(frame: &str) -> (Vec<shaker::dump::Snapshot>, shaker::deck::lammps::Plan) {
    let tmp = tempfile::tempdir().unwrap();
    let text = lammps_util::BASE
        .replace("orientation = \"up\"", "orientation = \"flat\"")
        .replace(
            "frequency = 200",
            &format!("frequency = 50\nframe = \"{frame}\""),
        )
        .replace("gamma = 40.0", "gamma = 3.0")
        .replace("n_grains = 150", "n_grains = 1");
    let text = format!(
        "{text}settle_time = 0.1\nrun_time = 0.06\noutput_interval = 1e-4\ndump_interval = 1e-4\n"
    );
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    let dir = tmp.path().join("p");
    lammps_util::run(&w, &points[0], &dir, false).unwrap_or_else(|e| panic!("{e:#}"));
    let snaps = dump::read_file(&dir.join("dump.0.bin"), None)
        .into_result()
        .unwrap();
    (snaps, shaker::deck::lammps::plan(&points[0]).unwrap())
}

#[test]
fn container_and_lab_frame_bounces_agree_in_relative_coordinates() {
    let (c, plan) = bounce("container");
    let (l, _) = bounce("lab");
    assert_eq!(c.len(), l.len());
    let (a, w, ts) = (plan.amplitude, plan.omega, plan.settle_time);
    let mut worst_z: f64 = 0.0;
    let mut worst_v: f64 = 0.0;
    let mut z_range = (f64::INFINITY, f64::NEG_INFINITY);
    for (sc, sl) in c.iter().zip(&l) {
        assert_eq!(sc.timestep, sl.timestep);
        let t = sc.timestep as f64 * plan.dt;
        let (zw, vw) = if t > ts {
            (a * (w * (t - ts)).sin(), a * w * (w * (t - ts)).cos())
        } else {
            (0.0, 0.0)
        };
        let zc = sc.column("z").unwrap()[0];
        let zl = sl.column("z").unwrap()[0] - zw;
        let vc = sc.column("vz").unwrap()[0];
        let vl = sl.column("vz").unwrap()[0] - vw;
        if t > ts {
            z_range = (z_range.0.min(zc), z_range.1.max(zc));
        }
        worst_z = worst_z.max((zc - zl).abs());
        worst_v = worst_v.max((vc - vl).abs());
        // horizontal coordinates are the same in both frames
        assert_eq!(sc.column("x").unwrap()[0], sl.column("x").unwrap()[0]);
    }
    eprintln!("frames: max |dz| = {worst_z:e} m (A = {a:e}), max |dvz| = {worst_v:e} m/s, z range {z_range:?}");
    // the grain really flies off the shaken floor (Gamma = 3): its height varies by > A
    assert!(
        z_range.1 - z_range.0 > a,
        "no bounce: z in {z_range:?}, A = {a}"
    );
    // agreement to 1e-4 of the amplitude and of the peak wall speed (the lab wall's velocity
    // is a finite difference over one step, w dt = 3e-4)
    assert!(worst_z < 1e-4 * a, "z differs by {worst_z} (A = {a})");
    assert!(
        worst_v < 1e-4 * a * w,
        "v_z differs by {worst_v} (A w = {})",
        a * w
    );
}

//! A LIGGGHTS deck with a blade (`fix rigid single`, z torque only): the blade's spheres keep
//! their distance to the axis and their height, never turn about x or y, the grains turn it,
//! and its on-the-fly angular velocity (fix print) is the one its spheres carry in the dump.

mod liggghts_util;

use shaker::deck::liggghts::BLADE_COLUMNS;
use shaker::dump;
use shaker::store::read_series;

#[test]
fn blade_rotates_about_z_only_and_its_series_matches_the_dump() {
    let tmp = tempfile::tempdir().unwrap();
    let text = liggghts_util::BASE
        .replace("radius = 0.015", "radius = 0.02")
        .replace("n_grains = 150", "n_grains = 250");
    let text = format!(
        "{text}settle_time = 0.03\nrun_time = 0.02\noutput_interval = 5e-4\ndump_interval = 5e-4\n\
         [system.blade]\nenabled = true\nlength = 0.02\nthickness = 0.004\nheight = 0.008\ninertia = 2e-7\nclearance = 0.006\n"
    );
    let (w, points) = liggghts_util::workflow(tmp.path(), &text);
    let dir = tmp.path().join("p");
    let out = liggghts_util::run(&w, &points[0], &dir, 32).unwrap_or_else(|e| panic!("{e:#}"));
    let blade = read_series(&out.series_file, "blade").unwrap();
    assert_eq!(blade.values.len(), 40);
    let cols: Vec<String> = BLADE_COLUMNS.iter().map(|c| c.to_string()).collect();
    let snaps = dump::read_file(&dir.join("blade.bin"), Some(&cols))
        .into_result()
        .unwrap();
    let sorted = |s: &dump::Snapshot| -> Vec<Vec<f64>> {
        let mut v: Vec<Vec<f64>> = s.data.chunks_exact(10).map(|r| r.to_vec()).collect();
        v.sort_by(|a, b| a[0].total_cmp(&b[0]));
        v
    };
    let first = sorted(&snaps[0]);
    assert!(first.len() > 1);
    let mut spun = 0.0f64;
    let mut compared = 0;
    for s in &snaps {
        let rows = sorted(s);
        let (mut cx, mut cy) = (0.0, 0.0);
        for (row, row0) in rows.iter().zip(&first) {
            let (r, r0) = (row[1].hypot(row[2]), row0[1].hypot(row0[2]));
            assert!(
                (r - r0).abs() < 1e-10,
                "step {}: radius changed",
                s.timestep
            );
            assert!(
                (row[3] - row0[3]).abs() < 1e-10,
                "step {}: blade moved up/down",
                s.timestep
            );
            assert!(
                row[7].abs() < 1e-9 && row[8].abs() < 1e-9,
                "step {}: tilt",
                s.timestep
            );
            cx += row[1];
            cy += row[2];
            spun = spun.max(row[9].abs());
        }
        assert!(cx.abs() < 1e-10 && cy.abs() < 1e-10, "centre off the axis");
        if s.timestep > 30_000 {
            let k = ((s.timestep - 30_000) / 500 - 1) as usize;
            let wz = rows[0][9];
            assert!(
                (blade.values[k] - wz).abs() <= 1e-12 * wz.abs().max(1e-12),
                "step {}: series {} vs dump {wz}",
                s.timestep,
                blade.values[k]
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 40);
    assert!(
        spun > 1e-6,
        "the grains never turned the blade (max |omega_z| = {spun})"
    );
}

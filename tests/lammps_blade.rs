//! A deck with a blade: the blade stays on the axis, does not translate and rotates about z
//! only; its on-the-fly angular velocity is the one its spheres carry.

mod lammps_util;

use shaker::dump;
use shaker::store::read_series;

#[test]
fn blade_stays_on_the_axis_and_rotates_about_z_only() {
    let tmp = tempfile::tempdir().unwrap();
    let text = lammps_util::BASE
        .replace("radius = 0.015", "radius = 0.02")
        .replace("n_grains = 150", "n_grains = 250");
    let text = format!(
        "{text}settle_time = 0.03\nrun_time = 0.02\noutput_interval = 5e-4\ndump_interval = 5e-4\n\
         [system.blade]\nenabled = true\nlength = 0.02\nthickness = 0.004\nheight = 0.008\ninertia = 2e-7\nclearance = 0.006\n"
    );
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    let dir = tmp.path().join("p");
    let out = lammps_util::run(&w, &points[0], &dir, false).unwrap_or_else(|e| panic!("{e:#}"));
    let blade = read_series(&out.series_file, "blade").unwrap();
    assert_eq!(blade.values.len(), 40);
    let snaps = dump::read_file(&dir.join("blade.0.bin"), None)
        .into_result()
        .unwrap();
    let first = &snaps[0];
    let n = first.natoms();
    let mut spun = 0.0f64;
    for s in &snaps {
        // rows may come in any order: index by atom id
        let mut by_id: Vec<&[f64]> = s.data.chunks_exact(10).collect();
        by_id.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let mut first_sorted: Vec<&[f64]> = first.data.chunks_exact(10).collect();
        first_sorted.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let (mut cx, mut cy) = (0.0, 0.0);
        for (row, row0) in by_id.iter().zip(&first_sorted) {
            let r = row[1].hypot(row[2]);
            let r_start = row0[1].hypot(row0[2]);
            assert!(
                (r - r_start).abs() < 1e-12,
                "step {}: a sphere's distance to the axis changed",
                s.timestep
            );
            assert!(
                (row[3] - row0[3]).abs() < 1e-12,
                "step {}: the blade moved vertically",
                s.timestep
            );
            assert!(
                row[7].abs() < 1e-12 && row[8].abs() < 1e-12,
                "step {}: rotation about x or y",
                s.timestep
            );
            cx += row[1];
            cy += row[2];
            spun = spun.max(row[9].abs());
        }
        assert!(
            cx.abs() / (n as f64) < 1e-12 && cy.abs() / (n as f64) < 1e-12,
            "centre of mass off the axis"
        );
        if s.timestep > 30_000 {
            let k = ((s.timestep - 30_000) / 500 - 1) as usize;
            let wz = s.column("omegaz").unwrap()[0];
            assert!(
                (blade.values[k] - wz).abs() <= 1e-9 * wz.abs().max(1e-12),
                "step {}",
                s.timestep
            );
        }
    }
    assert!(
        spun > 1e-6,
        "the grains never turned the blade (max |omega_z| = {spun})"
    );
}

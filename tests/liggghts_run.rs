//! A generated LIGGGHTS deck runs to completion in the real `liggghts` (3.8.0); the on-the-fly
//! Omega and Omega_I (fix print, %.15g) equal the ones computed from the binary dump (old
//! header without magic) of the same steps to 1e-13 relative; the text dump (lines ending in a
//! space) reads back as the binary one to its 10 digits.

mod liggghts_util;

use shaker::deck::liggghts::DUMP_COLUMNS;
use shaker::dump;
use shaker::store::{read_series, Provenance};

#[test]
fn deck_runs_and_dump_omega_equals_on_the_fly_omega() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}settle_time = 0.03\nrun_time = 0.01\noutput_interval = 2e-4\ndump_interval = 2e-4\n\
         [analysis]\nomega_ring = [0.004, 0.011]\n",
        liggghts_util::BASE
    );
    let (w, points) = liggghts_util::workflow(tmp.path(), &text);
    let dir = tmp.path().join("p");
    let out =
        liggghts_util::run_with(&w, &points[0], &dir, 64, true).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(out.engine, "liggghts");
    assert!(
        out.engine_version.starts_with("LIGGGHTS-PUBLIC 3.8.0"),
        "{}",
        out.engine_version
    );
    let f = hdf5::File::open(&out.series_file).unwrap();
    let prov = Provenance::read(&f).unwrap();
    assert_eq!(prov.engine, "liggghts");
    assert_eq!(prov.engine_version, out.engine_version);

    let om = read_series(&out.series_file, "omega").unwrap();
    let omi = read_series(&out.series_file, "omega_i").unwrap();
    // [analysis] omega_ring: the ring's Omega on the fly, as series::omega_ring of the dump
    let ring = read_series(&out.series_file, "omega_ring").unwrap();
    assert_eq!(ring.values.len(), omi.values.len());
    let zw = read_series(&out.series_file, "wall_z").unwrap();
    assert_eq!(om.values.len(), 50);
    assert!((om.meta.dt - 2e-4).abs() < 1e-15);
    assert!((om.meta.t0 - 0.0302).abs() < 1e-12, "{}", om.meta.t0);
    assert_eq!(om.meta.n_grains, 150);
    // z_w = A sin(w (t - t_s)), A = Gamma g / w^2
    let w_d = 2.0 * std::f64::consts::PI * 200.0;
    let amp = 40.0 * 9.81 / (w_d * w_d);
    for (k, z) in zw.values.iter().enumerate() {
        let t = 2e-4 * (k + 1) as f64;
        assert!((z - amp * (w_d * t).sin()).abs() < 1e-12 * amp, "{k}: {z}");
    }

    let cols: Vec<String> = DUMP_COLUMNS.iter().map(|c| c.to_string()).collect();
    let snaps = dump::read_file(&dir.join("dump.bin"), Some(&cols))
        .into_result()
        .unwrap();
    let mut compared = 0;
    for s in snaps.iter().filter(|s| s.timestep > 30_000) {
        assert_eq!(s.natoms(), 150, "grains lost at step {}", s.timestep);
        let z = s.column("z").unwrap();
        assert!(z.iter().all(|&z| z > -0.001 && z < 0.06), "grain outside");
        let k = ((s.timestep - 30_000) / 200 - 1) as usize;
        liggghts_util::fixture::assert_dump_matches_series(
            s,
            [om.values[k], omi.values[k], ring.values[k]],
            1e-13,
        );
        compared += 1;
    }
    assert_eq!(compared, 50);

    // the text dump (%.10g, lines ending in a space) holds the same snapshots
    let text = dump::read_file(&dir.join("dump.txt"), None)
        .into_result()
        .unwrap();
    assert_eq!(text.len(), snaps.len());
    for (t, b) in text.iter().zip(&snaps) {
        assert_eq!(t.timestep, b.timestep);
        assert_eq!(t.columns, cols);
        for (u, v) in t.data.iter().zip(&b.data) {
            assert!((u - v).abs() <= 1e-9 * v.abs().max(1e-3), "{u} vs {v}");
        }
    }
}

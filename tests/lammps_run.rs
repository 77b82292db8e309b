//! A generated deck runs to completion in the real `lmp`; the on-the-fly Omega and Omega_I
//! (and `[analysis] omega_ring`'s ring) equal the ones computed from the binary dump of the
//! same steps.

mod lammps_util;

use shaker::dump;
use shaker::store::{read_series, Provenance};

#[test]
fn deck_runs_and_dump_omega_equals_on_the_fly_omega() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}settle_time = 0.03\nrun_time = 0.01\noutput_interval = 2e-4\ndump_interval = 2e-4\n\
         [analysis]\nomega_ring = [0.004, 0.011]\n",
        lammps_util::BASE
    );
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    let dir = tmp.path().join("p");
    let engine = shaker::engine::lammps::Lammps {
        deck: shaker::deck::lammps::Options {
            text_dump: true,
            ..Default::default()
        },
        ..shaker::engine::lammps::Lammps::new(&w.workflow.engines)
    };
    let out = shaker::engine::Engine::run(&engine, &w, &points[0], &dir, &Default::default())
        .unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(out.engine, "lammps");
    assert!(
        out.engine_version.contains("2021") || out.engine_version.contains("20"),
        "{}",
        out.engine_version
    );

    let om = read_series(&out.series_file, "omega").unwrap();
    let omi = read_series(&out.series_file, "omega_i").unwrap();
    // [analysis] omega_ring: the ring's Omega on the fly, as series::omega_ring of the dump
    let ring = read_series(&out.series_file, "omega_ring").unwrap();
    assert_eq!(ring.values.len(), omi.values.len());
    // 0.01 s at 2e-4 s: 50 samples, starting one interval after the settling
    assert_eq!(om.values.len(), 50);
    assert!((om.meta.dt - 2e-4).abs() < 1e-15);
    assert!((om.meta.t0 - 0.0302).abs() < 1e-12, "{}", om.meta.t0);
    assert_eq!(om.meta.n_grains, 150);
    let f = hdf5::File::open(&out.series_file).unwrap();
    let prov = Provenance::read(&f).unwrap();
    assert_eq!(prov.engine, "lammps");
    assert_eq!(prov.engine_version, out.engine_version);

    let snaps = dump::read_file(&dir.join("dump.0.bin"), None)
        .into_result()
        .unwrap();
    let mut compared = 0;
    for s in snaps.iter().filter(|s| s.timestep > 30_000) {
        assert_eq!(s.natoms(), 150);
        let k = ((s.timestep - 30_000) / 200 - 1) as usize;
        lammps_util::fixture::assert_dump_matches_series(
            s,
            [om.values[k], omi.values[k], ring.values[k]],
            1e-9,
        );
        compared += 1;
    }
    assert_eq!(compared, 50);

    // the text dump (%.10g) holds the same snapshots to 10 significant digits
    let text = dump::read_file(&dir.join("dump.0.txt"), None)
        .into_result()
        .unwrap();
    assert_eq!(text.len(), snaps.len());
    for (t, b) in text.iter().zip(&snaps) {
        let sort = |s: &dump::Snapshot| {
            let mut rows: Vec<Vec<f64>> = s.data.chunks_exact(8).map(|r| r.to_vec()).collect();
            rows.sort_by(|a, b| a[0].total_cmp(&b[0]));
            rows
        };
        for (rt, rb) in sort(t).iter().zip(&sort(b)) {
            for (x, y) in rt.iter().zip(rb) {
                assert!(
                    (x - y).abs() <= 5e-10 * y.abs(),
                    "step {}: {x} vs {y}",
                    t.timestep
                );
            }
        }
    }

    // `shaker series` on the binary dump, time step read from the log: same Omega
    let h5 = tmp.path().join("from_dump.h5");
    let st = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .arg("series")
        .arg(dir.join("dump.0.bin"))
        .arg("--log")
        .arg(dir.join("log.0.lammps"))
        .arg("-o")
        .arg(&h5)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let fd = read_series(&h5, "omega").unwrap();
    assert!((fd.meta.dt - 2e-4).abs() < 1e-15 && fd.meta.t0 == 0.0);
    let skip = ((om.meta.t0 - fd.meta.t0) / fd.meta.dt).round() as usize;
    assert_eq!(fd.values.len(), skip + om.values.len());
    for (a, b) in fd.values[skip..].iter().zip(&om.values) {
        assert!((a - b).abs() <= 1e-9 * b.abs());
    }
}

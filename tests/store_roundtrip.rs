//! HDF5 store: round trip of the layout, atomic writes, provenance, and a file made by h5py.

use shaker::store::{self, AtomicFile, Provenance, SeriesChunks, SeriesMeta};
use std::path::Path;

#[test]
fn series_round_trip_with_provenance_and_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out.h5");
    let values: Vec<f64> = (0..200_000).map(|i| (i as f64 * 1e-3).sin()).collect();
    let meta = SeriesMeta {
        dt: 1e-4,
        t0: 0.3,
        units: "rad/s".into(),
        source: "test".into(),
        n_grains: 2600,
    };
    let prov = Provenance::now()
        .with_engine("native", "0.1.0")
        .with_seed(15144702475731129054)
        .with_hashes("wfhash", "cfghash");
    let f = AtomicFile::create(&path, &prov).unwrap();
    store::write_series(f.file(), "omega", &values, &meta).unwrap();
    assert!(!path.exists(), "nothing under the final name before commit");
    f.commit().unwrap();
    let s = store::read_series(&path, "omega").unwrap();
    assert_eq!(s.values, values);
    assert_eq!(s.meta, meta);
    let file = hdf5::File::open(&path).unwrap();
    let back = Provenance::read(&file).unwrap();
    assert_eq!(back.engine, "native");
    assert_eq!(
        back.seed, 15144702475731129054,
        "seeds are read back exactly, beyond 2^53"
    );
    assert_eq!(back.workflow_hash, "wfhash");
    assert_eq!(back.shaker_version, env!("CARGO_PKG_VERSION"));
    drop(file);
    // chunked reading gives the same samples
    let chunks = SeriesChunks::open(&path, "omega", 65_536).unwrap();
    assert_eq!(chunks.len, values.len());
    let joined: Vec<f64> = chunks.flat_map(|c| c.unwrap()).collect();
    assert_eq!(joined, values);
    // no temporary left behind
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

fn two_samples(f: &AtomicFile) {
    let meta = SeriesMeta {
        dt: 1.0,
        ..Default::default()
    };
    store::write_series(f.file(), "omega", &[1.0, 2.0], &meta).unwrap();
}

#[test]
fn uncommitted_file_leaves_nothing_and_update_keeps_original_until_commit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("a.h5");
    {
        let f = AtomicFile::create(&path, &Provenance::now()).unwrap();
        two_samples(&f);
        // dropped without commit: an interrupted stage
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    let f = AtomicFile::create(&path, &Provenance::now()).unwrap();
    two_samples(&f);
    f.commit().unwrap();
    let u = AtomicFile::update(&path, &Provenance::now()).unwrap();
    store::write_series(
        u.file(),
        "theta",
        &[0.0, 1.0],
        &SeriesMeta {
            dt: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        store::read_series(&path, "theta").is_err(),
        "original untouched before commit"
    );
    u.commit().unwrap();
    assert_eq!(
        store::read_series(&path, "theta").unwrap().values,
        [0.0, 1.0]
    );
    assert_eq!(
        store::read_series(&path, "omega").unwrap().values,
        [1.0, 2.0]
    );
}

#[test]
fn reads_a_file_written_by_h5py() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/h5py_series.h5");
    let s = store::read_series(&path, "omega").unwrap();
    assert_eq!(s.values.len(), 1000);
    for (n, v) in s.values.iter().enumerate() {
        let expect = 0.01 * (0.1 * n as f64).sin() + 1e-3 * n as f64 / 1000.0;
        assert!((v - expect).abs() < 1e-15, "{n}: {v} vs {expect}");
    }
    assert_eq!(s.meta.dt, 1e-3);
    assert_eq!(s.meta.t0, 2.0);
    assert_eq!(s.meta.units, "rad/s");
    assert_eq!(s.meta.source, "experiment");
    let s32 = store::read_series(&path, "omega32").unwrap();
    assert_eq!(s32.meta.dt, 0.5);
    assert!((s32.values[10] - s.values[10]).abs() < 1e-8);
    let listing = store::inspect(&path).unwrap();
    assert!(
        listing.contains("/series/omega  float64[1000]"),
        "{listing}"
    );
    assert!(listing.contains("@units = \"rad/s\""), "{listing}");
    assert!(listing.contains("@seed = 42"), "{listing}");
}

#[test]
fn missing_series_and_dt_are_clear_errors() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/h5py_series.h5");
    let e = store::read_series(&path, "blade").unwrap_err().to_string();
    assert!(
        e.contains("no dataset /series/blade (series in this file: omega, omega32)"),
        "{e}"
    );
    assert!(e.contains("h5py_series.h5"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("nodt.h5");
    {
        let f = hdf5::File::create(&p).unwrap();
        f.create_group("series")
            .unwrap()
            .new_dataset_builder()
            .with_data(&[1.0f64, 2.0])
            .create("omega")
            .unwrap();
    }
    let e = store::read_series(&p, "omega").unwrap_err().to_string();
    assert!(e.contains("has no `dt` attribute"), "{e}");
}

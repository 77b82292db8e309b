//! `shaker spectra` end to end on a file written by h5py (the scipy fixture): results in the
//! file, equal to scipy / (4 pi) and to the direct MSD of Theta; errors that name the file.

use shaker::series::theta;
use shaker::spectra::msd_direct;
use shaker::store::{read_attr_str, read_attr_u64, read_series};
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/scipy_spectra.h5")
}

fn shaker(args: &[&str]) -> std::process::Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .expect("run shaker")
}

fn read(path: &Path, ds: &str) -> Vec<f64> {
    hdf5::File::open(path)
        .unwrap()
        .dataset(ds)
        .unwrap()
        .read_raw()
        .unwrap()
}

#[test]
fn spectra_writes_psd_dof_and_msd_into_an_h5py_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("user.h5");
    std::fs::copy(fixture(), &file).unwrap();
    let out = shaker(&[
        "spectra",
        file.to_str().unwrap(),
        "--nperseg",
        "256",
        "--window",
        "hann",
        "--max-lag",
        "2999",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // PSD equals scipy.signal.welch(hann, 256, 128) / (4 pi)
    let (f, s, dof) = (
        read(&file, "spectra/omega/f"),
        read(&file, "spectra/omega/S"),
        read(&file, "spectra/omega/dof"),
    );
    let (fs, ps) = (
        read(&file, "scipy/welch_hann_256_128/f"),
        read(&file, "scipy/welch_hann_256_128/P"),
    );
    assert_eq!(f.len(), fs.len());
    for k in 1..f.len() - 1 {
        assert!(
            (f[k] - fs[k]).abs() < 1e-9
                && (s[k] / (ps[k] / (4.0 * std::f64::consts::PI)) - 1.0).abs() < 1e-10,
            "k = {k}"
        );
    }
    // 22 segments of 256 at step 128 in 3000 samples: dof = 2K / (1 + 2 sum (1 - j/K) / 36)
    let k = 22.0;
    assert!(
        (dof[5] - 2.0 * k / (1.0 + (1.0 - 1.0 / k) / 18.0)).abs() < 1e-9,
        "{}",
        dof[5]
    );

    // MSD of Theta (trapezoid) equals the direct sum at every lag
    let series = read_series(&file, "omega").unwrap();
    let direct = msd_direct(&theta(&series.values, series.meta.dt), 2999);
    let (lag, msd) = (read(&file, "msd/omega/lag"), read(&file, "msd/omega/msd"));
    assert_eq!(msd.len(), 3000);
    assert!((lag[7] - 7.0 * 2.5e-3).abs() < 1e-15);
    for m in 1..3000 {
        assert!(
            (msd[m] / direct[m] - 1.0).abs() < 1e-10,
            "lag {m}: {} vs {}",
            msd[m],
            direct[m]
        );
    }

    // attributes of architecture.md, the input untouched, no temporary file left
    let h = hdf5::File::open(&file).unwrap();
    let g = h.group("spectra/omega").unwrap();
    assert_eq!(
        read_attr_str(&g, "window").unwrap().as_deref(),
        Some("hann")
    );
    assert_eq!(
        read_attr_str(&g, "method").unwrap().as_deref(),
        Some("welch")
    );
    assert!(read_attr_str(&g, "convention")
        .unwrap()
        .unwrap()
        .contains("4 pi"));
    assert_eq!(read_attr_u64(&g, "nperseg").unwrap(), Some(256));
    assert_eq!(read_attr_u64(&g, "n_segments").unwrap(), Some(22));
    assert!(read_attr_str(&h, "command")
        .unwrap()
        .unwrap()
        .contains("spectra"));
    assert_eq!(
        series.values,
        read_series(&fixture(), "omega").unwrap().values
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");

    // log-binned rerun replaces the spectrum: dof of the positive ordinates are conserved up to
    // the neighbour correction (never more), bins increasing
    let out = shaker(&[
        "spectra",
        file.to_str().unwrap(),
        "--nperseg",
        "256",
        "--log-bins",
        "12",
        "--max-lag",
        "0",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (fb, db) = (
        read(&file, "spectra/omega/f"),
        read(&file, "spectra/omega/dof"),
    );
    assert!(fb.len() <= 12 && fb.len() >= 8 && fb.windows(2).all(|w| w[0] < w[1]));
    assert!(db.iter().sum::<f64>() < dof[1..].iter().sum::<f64>());
    assert_eq!(
        read_attr_str(&h5(&file, "spectra/omega"), "method")
            .unwrap()
            .as_deref(),
        Some("welch+log_bin")
    );
}

fn h5(file: &Path, group: &str) -> hdf5::Group {
    hdf5::File::open(file).unwrap().group(group).unwrap()
}

#[test]
fn bad_input_gets_an_error_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("user.h5");
    std::fs::copy(fixture(), &file).unwrap();
    let f = file.to_str().unwrap();
    let err = |args: &[&str]| {
        let out = shaker(args);
        assert!(!out.status.success(), "{args:?} should fail");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let e = err(&["spectra", f, "--series", "nope"]);
    assert!(
        e.contains("user.h5") && e.contains("/series/nope") && e.contains("omega32"),
        "{e}"
    );
    let e = err(&["spectra", f, "--nperseg", "5000"]);
    assert!(e.contains("user.h5") && e.contains("nperseg"), "{e}");
    let e = err(&["spectra", f, "--nperseg", "100", "--overlap", "100"]);
    assert!(e.contains("overlap"), "{e}");
    let e = err(&["spectra", f, "--window", "kaiser"]);
    assert!(e.contains("kaiser"), "{e}");
    // a series without dt
    {
        let h = hdf5::File::open_rw(&file).unwrap();
        h.group("series")
            .unwrap()
            .new_dataset_builder()
            .with_data(&[1.0f64, 2.0, 3.0])
            .create("nodt")
            .unwrap();
    }
    let e = err(&["spectra", f, "--series", "nodt"]);
    assert!(e.contains("user.h5") && e.contains("dt"), "{e}");
    let e = err(&["spectra", dir.path().join("missing.h5").to_str().unwrap()]);
    assert!(e.contains("missing.h5"), "{e}");
    // nothing was written by the failed runs
    assert!(hdf5::File::open(&file).unwrap().group("spectra").is_err());
}

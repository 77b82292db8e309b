//! The paper's convention against scipy: S = P / (4 pi) for 0 < f < f_Nyquist and S = P / (2 pi)
//! at 0 and Nyquist, P the one-sided density of scipy.signal.welch / periodogram. The numbers
//! are in tests/fixtures/scipy_spectra.h5, written by h5py through
//! tests/fixtures/make_scipy_spectra.py (which also makes it a file "a user wrote with h5py").

use shaker::spectra::{periodogram, welch, Detrend, PeriodogramOpts, Spectrum, WelchOpts, Window};
use shaker::store::{read_attr_u64, read_series};
use std::path::{Path, PathBuf};

pub fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/scipy_spectra.h5")
}

/// scipy's (f, P) of a case.
fn scipy_case(case: &str) -> (Vec<f64>, Vec<f64>, u64, u64) {
    let f = hdf5::File::open(fixture()).unwrap();
    let g = f.group(&format!("scipy/{case}")).unwrap();
    let nperseg = read_attr_u64(&g, "nperseg").unwrap().unwrap();
    let noverlap = read_attr_u64(&g, "noverlap").unwrap().unwrap();
    (
        g.dataset("f").unwrap().read_raw().unwrap(),
        g.dataset("P").unwrap().read_raw().unwrap(),
        nperseg,
        noverlap,
    )
}

/// Check S against scipy's P with the factor 4 pi (2 pi at 0 and at an even-length Nyquist).
pub fn assert_matches_scipy(s: &Spectrum, f: &[f64], p: &[f64], nperseg: usize, what: &str) {
    assert_eq!(s.len(), f.len(), "{what}: ordinate count");
    let pmax = p.iter().copied().fold(0.0, f64::max);
    for k in 0..f.len() {
        assert!(
            (s.f[k] - f[k]).abs() <= 1e-12 * f[k].max(1.0),
            "{what}: f[{k}] {} vs {}",
            s.f[k],
            f[k]
        );
        let edge = k == 0 || (nperseg.is_multiple_of(2) && k == f.len() - 1);
        let expect = p[k] / if edge { 2.0 } else { 4.0 } / std::f64::consts::PI;
        let tol = 1e-10 * expect.abs() + 1e-13 * pmax;
        assert!(
            (s.s[k] - expect).abs() <= tol,
            "{what}: S[{k}] = {} vs scipy P/(4 pi) = {expect}",
            s.s[k]
        );
    }
}

#[test]
fn welch_and_periodogram_match_scipy_over_4_pi() {
    let series = read_series(&fixture(), "omega").unwrap();
    let (x, dt) = (&series.values, series.meta.dt);
    assert_eq!(
        (x.len(), dt, series.meta.units.as_str()),
        (3000, 2.5e-3, "rad/s")
    );
    for (case, window) in [
        ("welch_hann_256_128", Window::Hann),
        ("welch_boxcar_300_100", Window::Boxcar),
        ("welch_hann_255_0", Window::Hann),
    ] {
        let (f, p, nperseg, noverlap) = scipy_case(case);
        let opts = WelchOpts {
            nperseg: nperseg as usize,
            noverlap: noverlap as usize,
            window,
            detrend: Detrend::Mean,
        };
        assert_matches_scipy(&welch(x, dt, &opts), &f, &p, nperseg as usize, case);
    }
    let (f, p, n, _) = scipy_case("periodogram_boxcar");
    assert_matches_scipy(
        &periodogram(x, dt, &PeriodogramOpts::raw()),
        &f,
        &p,
        n as usize,
        "periodogram",
    );
}

#[test]
fn float32_series_and_attribute_from_h5py_are_read() {
    let s64 = read_series(&fixture(), "omega").unwrap();
    let s32 = read_series(&fixture(), "omega32").unwrap();
    assert_eq!(s32.meta.dt, 2.5e-3f32 as f64);
    assert!(s32
        .values
        .iter()
        .zip(&s64.values)
        .all(|(a, b)| *a == (*b as f32) as f64));
}

//! Lag statistics: the FFT MSD and autocorrelation against their O(n^2) definitions (whole,
//! blocked and streamed), and the MSD of Theta for an OU Omega against
//! 2 q tau t + 2 q tau^2 (exp(-t/tau) - 1) (paper Eq. 8a with one OU).

#[path = "spectra_support/mod.rs"]
mod support;

use shaker::series::theta;
use shaker::spectra::{
    autocorrelation_direct, autocorrelation_fft, msd_direct, msd_fft, LagStream,
};
use support::*;

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .skip(1)
        .map(|(x, y)| ((x - y) / y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn fft_msd_equals_the_direct_sum_on_random_walks() {
    for (n, drift, seed) in [
        (5000usize, 0.0, 1u64),
        (4096, 0.3, 2),
        (777, -2.0, 3),
        (2, 0.0, 4),
    ] {
        let x = random_walk(n, drift, seed);
        let direct = msd_direct(&x, n - 1);
        let fft = msd_fft(&x, n - 1);
        assert_eq!(fft[0], 0.0);
        let e = max_rel(&fft, &direct);
        eprintln!("n = {n}, drift {drift}: max relative error {e:.1e}");
        assert!(e < 1e-10, "n = {n}, drift {drift}: max relative error {e}");
    }
}

#[test]
fn blocked_and_streamed_msd_equal_the_direct_sum() {
    // max_lag << n: many blocks (FFT 2^15, block 2^15 - L), each with its own shift
    let n = 200_000;
    let x = random_walk(n, 0.05, 5);
    for l in [1usize, 10, 300, 3000] {
        let direct = msd_direct(&x, l);
        let fft = msd_fft(&x, l);
        assert_eq!(fft.len(), l + 1);
        let e = max_rel(&fft, &direct);
        eprintln!("blocked, max_lag {l}: max relative error {e:.1e}");
        assert!(e < 1e-10, "max_lag {l}: {e}");
        for chunk in [1000usize, 65_536, n] {
            let mut s = LagStream::msd(l, if chunk == n { n } else { 0 });
            for c in x.chunks(chunk) {
                s.push(c);
            }
            let st = s.finish();
            let e = max_rel(&st, &direct);
            assert!(e < 1e-10, "streamed, max_lag {l}, chunk {chunk}: {e}");
        }
    }
    // a lag above n - 1 is clipped
    assert_eq!(msd_fft(&x[..10], 100).len(), 10);
    assert!(msd_fft(&[], 5).is_empty());
}

#[test]
fn fft_autocorrelation_equals_the_direct_sum() {
    // FFT rounding is ~ eps x (total energy) on each lag *sum*, so the sums
    // (n - m) C(m) are compared with sum x^2 as the scale (1e-13 ~ 500 eps).
    let x = ou(0.01, 1.0, 1e-3, 20_000, 6);
    let n = x.len();
    let energy: f64 = x.iter().map(|v| v * v).sum();
    let max_err = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .enumerate()
            .map(|(m, (a, b))| (a - b).abs() * (n - m) as f64 / energy)
            .fold(0.0, f64::max)
    };
    for l in [19_999usize, 500] {
        let d = autocorrelation_direct(&x, l);
        let e = max_err(&autocorrelation_fft(&x, l), &d);
        assert!(e < 1e-13, "max_lag {l}: {e}");
    }
    let mut s = LagStream::autocorrelation(500, 0);
    for c in x.chunks(3333) {
        s.push(c);
    }
    let e = max_err(&s.finish(), &autocorrelation_direct(&x, 500));
    assert!(e < 1e-13, "streamed: {e}");
}

#[test]
fn msd_of_theta_for_an_ou_omega_matches_the_closed_form() {
    // 16 independent series of 2^17 samples, tau = 50 dt; trapezoid Theta (error ~ (dt/tau)^2).
    let (tau, q, dt) = (0.05, 2.0, 1e-3);
    let lags = [1usize, 5, 20, 50, 150, 500, 1500];
    let r = 16;
    let mut est = vec![vec![0.0; r]; lags.len()];
    for (s, seed) in (0..r).zip(100u64..) {
        let omega = ou(tau, q, dt, 1 << 17, seed);
        let m = msd_fft(&theta(&omega, dt), 1500);
        for (i, &l) in lags.iter().enumerate() {
            est[i][s] = m[l];
        }
    }
    for (i, &l) in lags.iter().enumerate() {
        let t = l as f64 * dt;
        let mean = est[i].iter().sum::<f64>() / r as f64;
        let sd = (est[i].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (r - 1) as f64).sqrt();
        let se = sd / (r as f64).sqrt();
        let exact = ou_theta_msd(tau, q, t);
        // ballistic q t^2 at t << tau, diffusive 2 q tau t at t >> tau: both regimes covered
        assert!(
            (mean - exact).abs() < 4.0 * se + 1e-3 * exact,
            "t = {t}: {mean} +- {se} vs {exact}"
        );
        assert!(
            se < 0.05 * exact,
            "t = {t}: the test has no power (se {se}, value {exact})"
        );
    }
}

#[test]
fn msd_of_a_smooth_theta_is_accurate_at_small_lags() {
    // Theta of an OU Omega with tau = 10 dt: MSD(1 step) ~ q dt^2 = 1e-6 while Theta wanders by
    // ~ sqrt(2 q tau T) ~ 1.6: one FFT of the whole series would lose ~7 digits at lag 1; the
    // fine level keeps the small lags exact to 1e-10 (all lags, blocked and streamed).
    let (dt, n) = (1e-3, 1usize << 17);
    let th = theta(&ou(0.01, 1.0, dt, n, 9), dt);
    let lags = [1usize, 2, 5, 10, 100, 1000, 1024, 1025, 5000, 30_000];
    let direct: Vec<f64> = lags
        .iter()
        .map(|&m| (0..n - m).map(|k| (th[k + m] - th[k]).powi(2)).sum::<f64>() / (n - m) as f64)
        .collect();
    let check = |msd: &[f64], what: &str| {
        for (&m, d) in lags.iter().zip(&direct) {
            let e = (msd[m] / d - 1.0).abs();
            assert!(e < 1e-10, "{what}: lag {m}: relative error {e:.1e}");
        }
    };
    check(&msd_fft(&th, n - 1), "all lags");
    check(&msd_fft(&th, 40_000), "max lag 40000");
    let mut s = LagStream::msd(40_000, 0);
    for c in th.chunks(10_000) {
        s.push(c);
    }
    check(&s.finish(), "streamed");
}

#[test]
fn whole_series_four_step_equals_the_direct_sum() {
    // n >= 2^15 with all lags: the four-step correlator of the whole series (prime n, so the
    // split M = N1 N2 > n leaves zero padding in the last row); checked against the direct sum
    // at lags up to n - 1 and against the blocked path (an independent FFT) at lags <= 3000
    // (the MSD takes its lags <= 1024 from the fine level; the autocorrelation has none).
    let n = 100_003;
    let x = random_walk(n, 0.3, 11);
    let msd = msd_fft(&x, n - 1);
    assert_eq!(msd.len(), n);
    let lags = [
        1usize,
        2,
        3,
        10,
        100,
        1023,
        1024,
        1025,
        4097,
        10_000,
        50_001,
        n - 100,
        n - 2,
        n - 1,
    ];
    for &m in &lags {
        let direct = (0..n - m).map(|k| (x[k + m] - x[k]).powi(2)).sum::<f64>() / (n - m) as f64;
        let e = (msd[m] / direct - 1.0).abs();
        eprintln!("four-step MSD, lag {m}: relative error {e:.1e}");
        assert!(e < 1e-10, "lag {m}: relative error {e:.1e}");
    }
    let blocked = msd_fft(&x, 3000);
    let e = max_rel(&msd[..=3000], &blocked);
    eprintln!("four-step vs blocked MSD, lags <= 3000: {e:.1e}");
    assert!(e < 1e-10, "whole vs blocked: {e:.1e}");

    let mean = x.iter().sum::<f64>() / n as f64;
    let y: Vec<f64> = x.iter().map(|v| v - mean).collect();
    let energy: f64 = y.iter().map(|v| v * v).sum();
    let acf = autocorrelation_fft(&y, n - 1);
    assert_eq!(acf.len(), n);
    for &m in &lags {
        let direct: f64 = (0..n - m).map(|k| y[k] * y[k + m]).sum();
        let e = (acf[m] * (n - m) as f64 - direct).abs() / energy;
        eprintln!("four-step autocorrelation, lag {m}: error {e:.1e} of sum y^2");
        assert!(
            e < 1e-13,
            "autocorrelation, lag {m}: error {e:.1e} of sum y^2"
        );
    }
}

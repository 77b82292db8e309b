//! PSD estimates against the OU spectrum (continuous and sampled), Parseval, streaming versus
//! in-memory Welch, and log-binning with its degrees of freedom.

#[path = "spectra_support/mod.rs"]
mod support;

use shaker::spectra::{
    log_bin, log_bin_correlated, periodogram, welch, Detrend, PeriodogramOpts, Spectrum, WelchOpts,
    WelchStream, Window,
};
use support::*;

const TAU: f64 = 0.05;
const Q: f64 = 2.0;
const DT: f64 = 1e-3;

#[test]
fn welch_of_ou_matches_the_sampled_spectrum_within_its_dof() {
    let x = ou(TAU, Q, DT, 1 << 20, 1);
    for window in [Window::Hann, Window::Boxcar] {
        let opts = WelchOpts {
            nperseg: 4096,
            noverlap: 2048,
            window,
            detrend: Detrend::Mean,
        };
        let sp = welch(&x, DT, &opts);
        assert_eq!(sp.len(), 2049);
        assert!((sp.f[1] - 1.0 / (4096.0 * DT)).abs() < 1e-12 && (sp.f[2048] - 500.0).abs() < 1e-9);
        // Log bins with the window-corrected dof: each bin is S chi2(nu)/nu; standardized
        // deviations must look like N(0, 1).
        let rho2 = opts.ordinate_correlation(opts.segments(x.len()));
        let b = log_bin_correlated(&sp, 40, &rho2);
        // Hann leakage is negligible here; the boxcar's is not at high frequency (a few % at
        // Nyquist), so its reference is the exact expectation of a boxcar segment periodogram,
        // (dt / 2 pi) q [1 + 2 sum_{m=1}^{N-1} (1 - m/N) phi^m cos(2 pi f m dt)] (the sampled
        // spectrum seen through the Fejer kernel; mean removal only touches f = 0).
        let phi = (-DT / TAU).exp();
        let fejer = |f: f64| {
            let s: f64 = (1..4096)
                .map(|m| {
                    (1.0 - m as f64 / 4096.0)
                        * phi.powi(m)
                        * (std::f64::consts::TAU * f * m as f64 * DT).cos()
                })
                .sum();
            DT / std::f64::consts::TAU * Q * (1.0 + 2.0 * s)
        };
        // binned reference: the dof-weighted mean of the per-ordinate reference over the bin
        let reference: Vec<f64> = match window {
            Window::Hann => {
                sp.f.iter()
                    .map(|&f| ou_sampled_spectrum(TAU, Q, DT, f))
                    .collect()
            }
            Window::Boxcar => sp.f.iter().map(|&f| fejer(f)).collect(),
        };
        let rb = log_bin(
            &Spectrum {
                f: sp.f.clone(),
                s: reference,
                dof: sp.dof.clone(),
            },
            40,
        );
        let z: Vec<f64> = (2..b.len())
            .map(|i| (b.s[i] / rb.s[i] - 1.0) / (2.0 / b.dof[i]).sqrt())
            .collect();
        let chi2: f64 = z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64;
        let zmax = z.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        eprintln!(
            "{window:?}: mean z^2 = {chi2:.3}, max abs z = {zmax:.2} over {} bins",
            z.len()
        );
        assert!(zmax < 4.5, "{window:?}: max |z| = {zmax}, z = {z:?}");
        assert!(
            (0.5..1.6).contains(&chi2),
            "{window:?}: mean z^2 = {chi2} over {} bins",
            z.len()
        );
    }
}

#[test]
fn periodogram_near_nyquist_follows_the_sampled_not_the_continuous_formula() {
    let x = ou(TAU, Q, DT, 1 << 18, 2);
    let sp = periodogram(&x, DT, &PeriodogramOpts::raw());
    assert_eq!(sp.dof[1], 2.0);
    assert_eq!(sp.dof[0], 1.0);
    // Average S_hat / S over the top 10 % of the band (~13000 ordinates, each chi2(2)/2).
    let top: Vec<usize> = (0..sp.len()).filter(|&i| sp.f[i] > 450.0).collect();
    let mean = |m: &dyn Fn(f64) -> f64| {
        top.iter().map(|&i| sp.s[i] / m(sp.f[i])).sum::<f64>() / top.len() as f64
    };
    let se = 1.0 / (top.len() as f64).sqrt();
    let r_sampled = mean(&|f| ou_sampled_spectrum(TAU, Q, DT, f));
    let r_cont = mean(&|f| ou_spectrum(TAU, Q, f));
    assert!(
        (r_sampled - 1.0).abs() < 5.0 * se,
        "sampled: {r_sampled} (se {se})"
    );
    assert!(
        r_cont > 2.0,
        "the continuous formula should be far too low near Nyquist: {r_cont}"
    );
    // At low frequency both formulas agree with the estimate (0.5 .. 5 Hz, corner at 3.2 Hz).
    let low: Vec<usize> = (0..sp.len())
        .filter(|&i| sp.f[i] > 0.5 && sp.f[i] < 5.0)
        .collect();
    let r_low = low
        .iter()
        .map(|&i| sp.s[i] / ou_spectrum(TAU, Q, sp.f[i]))
        .sum::<f64>()
        / low.len() as f64;
    assert!(
        (r_low - 1.0).abs() < 5.0 / (low.len() as f64).sqrt() + 1e-3,
        "low band: {r_low} over {}",
        low.len()
    );
}

#[test]
fn parseval_holds_in_the_paper_convention() {
    // sum_k c_k S_k df = sum (w x)^2 / sum w^2 / (2 pi) with c = 1 at 0 and Nyquist, 2 elsewhere;
    // for the boxcar that is <x^2> / (2 pi), i.e. int_0^inf S df = <x^2> / (4 pi).
    for n in [4096usize, 4097] {
        let x: Vec<f64> = ou(TAU, Q, DT, n, 3).iter().map(|v| v + 0.3).collect();
        let df = 1.0 / (n as f64 * DT);
        let even = n % 2 == 0;
        let total = |sp: &Spectrum| -> f64 {
            (0..sp.len()).map(|k| if k == 0 || (even && k == sp.len() - 1) { 1.0 } else { 2.0 } * sp.s[k] * df).sum()
        };
        let raw = periodogram(
            &x,
            DT,
            &PeriodogramOpts {
                window: Window::Boxcar,
                detrend: Detrend::None,
            },
        );
        let ms = x.iter().map(|v| v * v).sum::<f64>() / n as f64;
        assert!(
            (total(&raw) / (ms / (2.0 * std::f64::consts::PI)) - 1.0).abs() < 1e-12,
            "n = {n}"
        );
        let w = Window::Hann.coefficients(n);
        let hann = periodogram(
            &x,
            DT,
            &PeriodogramOpts {
                window: Window::Hann,
                detrend: Detrend::None,
            },
        );
        let wx2: f64 = x.iter().zip(&w).map(|(x, w)| (x * w).powi(2)).sum();
        let w2: f64 = w.iter().map(|w| w * w).sum();
        assert!(
            (total(&hann) / (wx2 / w2 / (2.0 * std::f64::consts::PI)) - 1.0).abs() < 1e-12,
            "n = {n}"
        );
        // mean removal leaves S(0) = 0
        let dm = periodogram(&x, DT, &PeriodogramOpts::raw());
        assert!(dm.s[0] < 1e-20 * raw.s[0].max(1.0), "{}", dm.s[0]);
    }
}

#[test]
fn the_paper_formula_by_direct_summation() {
    // S(f_k) = |dt sum_n x_n e^{-2 pi i f_k n dt}|^2 / (2 pi n dt), evaluated literally.
    let n = 301;
    let x = ou(TAU, Q, DT, n, 4);
    let sp = periodogram(
        &x,
        DT,
        &PeriodogramOpts {
            window: Window::Boxcar,
            detrend: Detrend::None,
        },
    );
    for k in [0usize, 1, 7, 150] {
        let f = sp.f[k];
        let (mut re, mut im) = (0.0, 0.0);
        for (j, v) in x.iter().enumerate() {
            let ph = -2.0 * std::f64::consts::PI * f * j as f64 * DT;
            re += DT * v * ph.cos();
            im += DT * v * ph.sin();
        }
        let direct = (re * re + im * im) / (2.0 * std::f64::consts::PI * n as f64 * DT);
        assert!(
            (sp.s[k] / direct - 1.0).abs() < 1e-10,
            "k = {k}: {} vs {direct}",
            sp.s[k]
        );
    }
}

#[test]
fn streaming_welch_equals_in_memory_for_any_chunking() {
    let x = ou(TAU, Q, DT, 50_000, 5);
    let opts = WelchOpts {
        nperseg: 1000,
        noverlap: 300,
        window: Window::Hann,
        detrend: Detrend::Mean,
    };
    let whole = welch(&x, DT, &opts);
    assert_eq!(opts.segments(x.len()), (50_000 - 1000) / 700 + 1);
    for chunk in [1usize, 699, 1000, 4096, 50_000] {
        let mut st = WelchStream::new(DT, opts);
        for c in x.chunks(chunk) {
            st.push(c);
        }
        assert_eq!(st.segments(), opts.segments(x.len()));
        let s = st.spectrum();
        assert_eq!(s.f, whole.f);
        assert_eq!(s.dof, whole.dof);
        for (a, b) in s.s.iter().zip(&whole.s) {
            assert!((a - b).abs() <= 1e-14 * b.abs(), "chunk {chunk}");
        }
    }
}

#[test]
fn log_bins_are_log_spaced_and_conserve_dof_and_weighted_power() {
    let x = ou(TAU, Q, DT, 1 << 16, 6);
    let sp = periodogram(&x, DT, &PeriodogramOpts::raw());
    let b = log_bin(&sp, 30);
    // every positive-frequency ordinate lands in exactly one bin
    let dof_pos: f64 = sp.dof[1..].iter().sum();
    assert!((b.dof.iter().sum::<f64>() - dof_pos).abs() < 1e-9);
    let p: f64 = (1..sp.len()).map(|i| sp.dof[i] * sp.s[i]).sum();
    assert!((b.dof.iter().zip(&b.s).map(|(d, s)| d * s).sum::<f64>() / p - 1.0).abs() < 1e-12);
    // increasing, within [f_1, f_max], bins of equal log width (each centre inside its bin)
    let (lo, hi) = (sp.f[1], sp.f[sp.len() - 1]);
    let w = (hi / lo).ln() / 30.0;
    assert!(b.f.windows(2).all(|p| p[0] < p[1]));
    for (i, f) in b.f.iter().enumerate() {
        assert!(*f >= lo && *f <= hi, "{i}");
    }
    // the lowest bins hold single ordinates (one per bin up to the first gap), the top ones many
    assert_eq!(b.dof[0], 2.0);
    let last = b.len() - 1;
    let expect_top = sp.f[1..]
        .iter()
        .filter(|&&f| (f / lo).ln() >= 29.0 * w)
        .count() as f64;
    assert!(
        (b.dof[last] - (2.0 * expect_top - 1.0)).abs() < 1e-9,
        "{} vs {}",
        b.dof[last],
        expect_top
    );
    // the Hann correction divides the dof of a bin of M ordinates by
    // 1 + 2 sum_{j=1}^{M-1} (1 - j/M) rho_j^2 with rho_1^2 = 4/9, rho_2^2 = 1/36
    let rho2 = [4.0 / 9.0, 1.0 / 36.0];
    let c = log_bin_correlated(&sp, 30, &rho2);
    assert_eq!(c.f, b.f);
    for i in 0..last {
        let m = b.dof[i] / 2.0;
        let infl = 1.0
            + 2.0
                * (1..m as usize)
                    .take(2)
                    .map(|j| (1.0 - j as f64 / m) * rho2[j - 1])
                    .sum::<f64>();
        assert!(
            (c.dof[i] - b.dof[i] / infl).abs() < 1e-9,
            "bin {i}: M = {m}"
        );
    }
    let r = c.dof[last] / b.dof[last];
    assert!(
        (r * (1.0 + 2.0 * (4.0 / 9.0 + 1.0 / 36.0)) - 1.0).abs() < 0.01,
        "{r}"
    );
}

#[test]
fn dof_match_the_scatter_of_white_noise_estimates() {
    // White noise of variance 1 at step dt: S = dt / (2 pi) at every f, so the scatter of the
    // estimate measures its degrees of freedom: E[z^2] = 1 for z = (S_hat / S - 1) / sqrt(2 / nu).
    // Averaged over 8 independent series (8 x 510 ordinates, 8 x 48 wide log bins).
    let s0 = DT / (2.0 * std::f64::consts::PI);
    let z2 = |sp: &Spectrum, i: usize| ((sp.s[i] / s0 - 1.0) / (2.0 / sp.dof[i]).sqrt()).powi(2);
    for (window, noverlap) in [
        (Window::Hann, 512),
        (Window::Hann, 0),
        (Window::Boxcar, 0),
        (Window::Boxcar, 256),
    ] {
        let opts = WelchOpts {
            nperseg: 1024,
            noverlap,
            window,
            detrend: Detrend::Mean,
        };
        let (mut per, mut n_per, mut binned, mut n_bin, mut naive) = (0.0, 0, 0.0, 0, 0.0);
        for seed in 0..8 {
            let mut rng =
                <rand_xoshiro::Xoshiro256PlusPlus as rand::SeedableRng>::seed_from_u64(100 + seed);
            let x: Vec<f64> = (0..1 << 20)
                .map(|_| {
                    rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, &mut rng)
                })
                .collect();
            let sp = welch(&x, DT, &opts);
            // per ordinate (welch_dof), away from 0, the first bin (touched by mean removal) and Nyquist
            for i in 2..sp.len() - 1 {
                per += z2(&sp, i);
                n_per += 1;
            }
            // log bins with the neighbour correction; only bins of many ordinates, Nyquist excluded
            let b =
                log_bin_correlated(&sp, 120, &opts.ordinate_correlation(opts.segments(x.len())));
            let nb = log_bin(&sp, 120);
            for i in (0..b.len() - 1).filter(|&i| b.f[i] > 40.0 * sp.f[1]) {
                binned += z2(&b, i);
                naive += z2(&nb, i);
                n_bin += 1;
            }
        }
        let (per, binned, naive) = (
            per / n_per as f64,
            binned / n_bin as f64,
            naive / n_bin as f64,
        );
        eprintln!("{window:?}/{noverlap}: mean z^2 per ordinate {per:.3}, log-binned {binned:.3} (uncorrected {naive:.3}) over {n_bin} bins");
        // standard errors ~ 0.025 and ~ 0.07
        assert!(
            (0.9..1.1).contains(&per),
            "{window:?}/{noverlap}: per-ordinate mean z^2 = {per}"
        );
        assert!(
            (0.8..1.25).contains(&binned),
            "{window:?}/{noverlap}: binned mean z^2 = {binned}"
        );
        if window == Window::Hann {
            assert!(
                naive > 1.6,
                "without the neighbour correction the Hann dof are ~2x too high: {naive}"
            );
        }
    }
}

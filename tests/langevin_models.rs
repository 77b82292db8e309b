//! Physics checks of the linear Langevin models: closed forms against the general matrix
//! formulas, the sampled (aliased) spectrum, stability, and the paper's Appendix A claims.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use shaker::langevin::{by_name, LangevinError, LinearSde, Model, MODEL_NAMES};
use std::f64::consts::PI;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

fn logu(rng: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    (lo.ln() + rng.random::<f64>() * (hi.ln() - lo.ln())).exp()
}

fn freqs() -> Vec<f64> {
    (0..=70)
        .map(|i| 10f64.powf(-4.0 + 0.1 * i as f64))
        .collect()
}

/// Random parameters for a model, in physically sensible ranges.
fn random_params(name: &str, rng: &mut Xoshiro256PlusPlus) -> Vec<f64> {
    let mut u = |lo: f64, hi: f64| logu(rng, lo, hi);
    match name {
        "ou" => vec![u(1e-3, 10.0), u(1e-3, 1.0)],
        "two-ou" => vec![u(1e-3, 0.1), u(1e-4, 1e-2), u(1.0, 1e4), u(1e-6, 1e-2)],
        "tracer3" => vec![
            u(0.05, 0.2),
            u(1e-4, 1e-2),
            u(5.0, 1e4),
            u(1e-3, 0.5),
            u(5e-4, 5e-3),
            u(0.1, 1.0),
            u(0.5, 10.0),
        ],
        "itinerant" => vec![
            u(0.5, 2.0),
            u(1.0, 100.0),
            u(10.0, 1e4),
            u(0.1, 10.0),
            u(1.0, 1e3),
            u(0.1, 100.0),
            u(0.1, 10.0),
        ],
        "baldovin" => vec![
            u(1.0, 100.0),
            u(10.0, 1e4),
            u(0.1, 10.0),
            u(1e-3, 1.0),
            u(1e-3, 1.0),
        ],
        _ => unreachable!(),
    }
}

fn model(name: &str) -> Box<dyn Model> {
    by_name(name).expect("known model")
}

#[test]
fn closed_spectra_equal_matrix_formula() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    for name in MODEL_NAMES {
        let m = model(name);
        for _ in 0..50 {
            let p = random_params(name, &mut rng);
            let sde = m.build(&p).unwrap();
            let ev = sde.evaluator(m.observable(), None);
            for f in freqs() {
                let closed = m
                    .closed_spectrum(&p, f)
                    .expect("every model has a closed spectrum");
                let matrix = sde.spectrum(m.observable(), f);
                assert!(
                    rel(closed, matrix) < 1e-12,
                    "{name} {p:?} f={f}: closed {closed} matrix {matrix}"
                );
                let fast = ev.eval(f);
                assert!(
                    rel(fast, matrix) < 1e-12,
                    "{name} {p:?} f={f}: evaluator {fast} matrix {matrix}"
                );
            }
        }
    }
}

#[test]
fn closed_msd_equals_matrix_formula() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    for name in ["ou", "two-ou"] {
        let m = model(name);
        for _ in 0..50 {
            let p = random_params(name, &mut rng);
            let sde = m.build(&p).unwrap();
            for i in 0..=60 {
                let t = 10f64.powf(-4.0 + 0.125 * i as f64);
                let closed = m.closed_msd(&p, t).unwrap();
                let matrix = sde.msd(m.observable(), t);
                assert!(
                    rel(closed, matrix) < 1e-12,
                    "{name} {p:?} t={t}: closed {closed} matrix {matrix}"
                );
            }
        }
    }
}

/// MSD = 2 int_0^t (t - s) C(s) ds, by composite Simpson on the matrix autocovariance:
/// an independent check of the phi_2 evaluation for a coupled model.
#[test]
fn msd_is_double_integral_of_autocovariance() {
    let m = model("tracer3");
    let p = [0.1, 1.2e-3, 20.0, 4.7e-3, 3e-3, 0.62, 3.7];
    let sde = m.build(&p).unwrap();
    let c = m.observable();
    for t in [1e-3, 0.05, 0.7, 5.0] {
        let n = (2 * (150.0 * t / p[4]) as usize).max(4000);
        let h = t / n as f64;
        let phi = sde.propagator(h);
        let mut e = DMatrix::<f64>::identity(3, 3);
        let mut sum = 0.0;
        for k in 0..=n {
            let s = k as f64 * h;
            let cs = (&e * sde.covariance())[(0, 0)] * c[0];
            let w = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            sum += w * (t - s) * cs;
            e = &phi * e;
        }
        let quad = 2.0 * sum * h / 3.0;
        let msd = sde.msd(c, t);
        assert!(
            rel(quad, msd) < 1e-9,
            "t={t}: quadrature {quad} formula {msd}"
        );
    }
}

#[test]
fn lyapunov_residual_and_closed_covariances() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    for name in MODEL_NAMES {
        let m = model(name);
        for _ in 0..30 {
            let p = random_params(name, &mut rng);
            let sde = m.build(&p).unwrap();
            let s = sde.covariance();
            let r = sde.drift() * s + s * sde.drift().transpose() - sde.diffusion();
            let scale = (sde.drift().abs() * s.abs()).max();
            assert!(
                r.amax() < 1e-12 * scale,
                "{name} {p:?}: residual {} scale {scale}",
                r.amax()
            );
            // variance of the observable = 4 pi integral_0^inf S df (paper convention)
            let c = m.observable();
            let var: f64 = (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .filter(|(i, j)| *i < c.len() && *j < c.len())
                .map(|(i, j)| c[i] * c[j] * s[(i, j)])
                .sum();
            if *name == "ou" {
                assert!(rel(var, p[1]) < 1e-13);
            }
            if *name == "two-ou" {
                assert!(rel(var, p[1] + p[3]) < 1e-12);
                assert!(s[(0, 1)].abs() < 1e-14 * var);
            }
        }
    }
}

/// 4 pi integral_0^inf S(f) df = <x^2> for the coupled models, by a log-grid trapezoid.
#[test]
fn spectrum_integrates_to_variance() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    for name in ["tracer3", "baldovin", "itinerant"] {
        let m = model(name);
        for _ in 0..5 {
            let p = random_params(name, &mut rng);
            let sde = m.build(&p).unwrap();
            let ev = sde.evaluator(m.observable(), None);
            let n = 200_000;
            let (lo, hi) = (1e-9f64.ln(), 1e7f64.ln());
            let mut integral = 0.0;
            let mut prev = None;
            for k in 0..=n {
                let u = lo + (hi - lo) * k as f64 / n as f64;
                let f = u.exp();
                let g = ev.eval(f) * f; // dS/du = S f
                if let Some(pg) = prev {
                    integral += 0.5 * (g + pg) * (hi - lo) / n as f64;
                }
                prev = Some(g);
            }
            let c = m.observable();
            let s = sde.covariance();
            let var: f64 = (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| c[i] * c[j] * s[(i, j)])
                .sum();
            assert!(
                rel(4.0 * PI * integral, var) < 1e-4,
                "{name} {p:?}: 4 pi int S = {} var {var}",
                4.0 * PI * integral
            );
        }
    }
}

/// For one OU the sampled process is AR(1): `S_d = (dt/2 pi) q (1 - phi^2) / |1 - phi e^{-i w dt}|^2`.
#[test]
fn sampled_spectrum_of_ou_is_ar1() {
    let m = model("ou");
    for (tau, q, dt) in [(0.01, 0.3, 1e-3), (3e-3, 0.5, 2e-3), (1.0, 1e-3, 0.5)] {
        let sde = m.build(&[tau, q]).unwrap();
        let ev = sde.evaluator(&[1.0], Some(dt));
        let phi = (-dt / tau).exp();
        for k in 1..=100 {
            let f = 0.5 / dt * k as f64 / 100.0;
            let z = num_complex::Complex64::from_polar(1.0, -2.0 * PI * f * dt);
            let ar1 = dt / (2.0 * PI) * q * (1.0 - phi * phi) / (1.0 - z * phi).norm_sqr();
            assert!(rel(ar1, ev.eval(f)) < 1e-12, "tau={tau} dt={dt} f={f}");
            assert!(rel(ar1, sde.sampled_spectrum(&[1.0], dt, f)) < 1e-12);
        }
    }
}

/// The sampled spectrum is the continuous one folded: `S_d(f) = sum_m S(f + m/dt)`.
#[test]
fn sampled_spectrum_is_aliased_sum() {
    let m = model("tracer3");
    let p = [0.11, 1.4e-3, 40.0, 3.4e-3, 3.3e-3, 0.73, 2.8];
    let sde = m.build(&p).unwrap();
    let dt = 2e-3;
    let cont = sde.evaluator(m.observable(), None);
    let samp = sde.evaluator(m.observable(), Some(dt));
    let mm = 20_000i64;
    for f in [0.01, 0.3, 8.0, 60.0, 200.0, 249.0] {
        let mut s = 0.0;
        for k in -mm..=mm {
            s += cont.eval((f + k as f64 / dt).abs());
        }
        // tail sum_{|m| > M} ~ C dt^2 / m^2 with S ~ C / f^2: sum ~ 2 S(M/dt) (M + 1/2)
        let tail = 2.0 * cont.eval((mm as f64 + 0.5) / dt) * (mm as f64 + 0.5);
        let folded = s + tail;
        let sd = samp.eval(f);
        assert!(
            rel(folded, sd) < 1e-7,
            "f={f}: folded {folded} sampled {sd}"
        );
        assert!(rel(sd, sde.sampled_spectrum(m.observable(), dt, f)) < 1e-12);
    }
    // near Nyquist the sampled spectrum is far above the continuous one
    assert!(samp.eval(249.0) > 1.5 * cont.eval(249.0));
}

#[test]
fn unstable_drift_is_a_clear_error() {
    // tracer3 with a strongly negative alpha: det A = mu mu2 (mu1 + alpha) < 0
    let m = model("tracer3");
    let err = m
        .build(&[0.1, 1e-3, 10.0, 1e-3, 3e-3, 0.5, -20.0])
        .unwrap_err();
    assert!(matches!(err, LangevinError::Unstable { .. }), "{err}");
    assert!(err.to_string().contains("eigenvalues"), "{err}");
    let e = LinearSde::new(
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
        DMatrix::identity(2, 2),
    )
    .unwrap_err();
    assert!(matches!(e, LangevinError::Unstable { .. }));
    let e = m.build(&[0.1, 1e-3, 10.0]).unwrap_err();
    assert!(matches!(e, LangevinError::Arity { .. }), "{e}");
    let e = m
        .build(&[0.1, -1e-3, 10.0, 1e-3, 3e-3, 0.5, 2.0])
        .unwrap_err();
    assert!(e.to_string().contains("q1"), "{e}");
}

/// Local minima and maxima of a sampled curve at interior points.
fn extrema(s: &[f64]) -> (usize, usize) {
    let (mut mins, mut maxs) = (0, 0);
    for w in s.windows(3) {
        if w[1] < w[0] && w[1] < w[2] {
            mins += 1;
        }
        if w[1] > w[0] && w[1] > w[2] {
            maxs += 1;
        }
    }
    (mins, maxs)
}

fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (lo.ln() + (hi / lo).ln() * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// Appendix A.1: the printed closed form of S_00 for a general two-variable model equals the
/// matrix formula, and no stable two-variable model has both a minimum and a maximum.
#[test]
fn two_variable_model_never_has_min_and_max() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let grid = log_grid(1e-4, 1e4, 3000);
    let mut tried = 0;
    while tried < 3000 {
        let mut u = || {
            let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
            s * logu(&mut rng, 1e-2, 1e2)
        };
        let (a, b, c, d, d1, d2) = (u(), u(), u(), u(), u().abs(), u().abs());
        let Ok(sde) = LinearSde::new(
            DMatrix::from_row_slice(2, 2, &[a, b, c, d]),
            DMatrix::from_row_slice(2, 2, &[d1, 0.0, 0.0, d2]),
        ) else {
            continue;
        };
        tried += 1;
        let ev = sde.evaluator(&[1.0, 0.0], None);
        for &f in grid.iter().step_by(100) {
            let num = d1 * d1 * d * d / (2.0 * PI)
                + 2.0 * PI * d1 * d1 * f * f
                + d2 * d2 * b * b / (2.0 * PI);
            let terms = [
                16.0 * PI.powi(4) * f.powi(4),
                4.0 * PI * PI * f * f * a * a,
                4.0 * PI * PI * f * f * 2.0 * b * c,
                4.0 * PI * PI * f * f * d * d,
                a * a * d * d,
                -2.0 * a * b * c * d,
                b * b * c * c,
            ];
            let den: f64 = terms.iter().sum();
            // the printed polynomial cancels when det A ~ 0 (cond), and elimination for a
            // random non-normal A loses a few digits: a wrong formula is off by O(1)
            let cond = terms.iter().map(|t| t.abs()).sum::<f64>() / den.abs();
            assert!(
                rel(num / den, ev.eval(f)) < 1e-10 * cond.max(1.0),
                "A.1 closed form, f={f}: {} vs {} cond {cond} {a} {b} {c} {d} {d1} {d2}",
                num / den,
                ev.eval(f)
            );
        }
        let s: Vec<f64> = grid.iter().map(|&f| ev.eval(f)).collect();
        let (mins, maxs) = extrema(&s);
        assert!(
            !(mins > 0 && maxs > 0),
            "A = [[{a}, {b}], [{c}, {d}]]: {mins} minima and {maxs} maxima"
        );
    }
}

/// Table I tracer rows (experiment, Gamma = 19.5, 26.8, 39.8): with alpha as printed (a rate, Eq. A7 reading) the spectrum has a
/// minimum near 0.3 Hz and a back-scattering maximum at 6-11 Hz; with alpha <= 0 it has no
/// maximum at all (alpha > 0 is necessary for the peak).
#[test]
fn back_scattering_needs_positive_alpha() {
    let m = model("tracer3");
    let grid = log_grid(1e-3, 1e3, 4000);
    let rows = [
        [1.03e-01, 1.0e-03, 4.6e+03, 4.2e-01, 2.8e-03, 4.5e-01, 6.8],
        [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7],
        [1.11e-01, 2.0e-03, 1.1e+01, 2.5e-03, 4.2e-03, 9.5e-01, 2.1],
    ];
    for p in rows {
        let s: Vec<f64> = grid
            .iter()
            .map(|&f| m.closed_spectrum(&p, f).unwrap())
            .collect();
        let imin = (1..s.len() - 1)
            .find(|&i| s[i] < s[i - 1] && s[i] < s[i + 1])
            .expect("a minimum");
        let imax = (1..s.len() - 1)
            .find(|&i| s[i] > s[i - 1] && s[i] > s[i + 1])
            .expect("a maximum");
        assert!(
            grid[imin] > 0.05 && grid[imin] < 1.0,
            "{p:?}: minimum at {} Hz",
            grid[imin]
        );
        assert!(
            grid[imax] > 5.0 && grid[imax] < 12.0,
            "{p:?}: maximum at {} Hz",
            grid[imax]
        );
        for alpha in [0.0, -0.3 / p[0], -0.9 / p[0]] {
            let mut q = p;
            q[6] = alpha;
            let s: Vec<f64> = grid
                .iter()
                .map(|&f| m.closed_spectrum(&q, f).unwrap())
                .collect();
            assert_eq!(extrema(&s).1, 0, "{q:?}: a maximum with alpha = {alpha}");
        }
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(6);
    for _ in 0..300 {
        let mut p = random_params("tracer3", &mut rng);
        p[6] = -rng.random::<f64>() / p[0];
        let s: Vec<f64> = grid
            .iter()
            .map(|&f| m.closed_spectrum(&p, f).unwrap())
            .collect();
        assert_eq!(extrema(&s).1, 0, "{p:?}: a maximum with alpha <= 0");
    }
}

/// The tracer's flat direction (Eq. A7 has six coefficients for seven parameters): moving
/// q along it (`Model::along_flat`) leaves the spectrum unchanged, by the closed form and by
/// the matrix formula of the new SDE, to 1e-10; the new set has the asked q and is a
/// different model (the test can fail: a wrong map changes the spectrum at O(1)).
#[test]
fn tracer_flat_direction_keeps_the_spectrum() {
    let m = model("tracer3");
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(77);
    let mut moved = 0;
    for _ in 0..200 {
        let p = random_params("tracer3", &mut rng);
        // q moved by 0.2 to 2%, either way (further moves often leave the valid domain:
        // q_1 or q_2 would turn negative)
        let factor = logu(&mut rng, 1.002, 1.02);
        let q_new = p[5]
            * if rng.random::<bool>() {
                factor
            } else {
                1.0 / factor
            };
        let Some(p2) = m.along_flat(&p, q_new) else {
            continue;
        };
        moved += 1;
        assert_eq!(p2[5], q_new);
        // tau scales with q (the high-frequency level q / tau is kept)
        assert!(rel(p2[4], p[4]) > 1e-3, "tau did not move: {p:?} -> {p2:?}");
        assert!(rel(p2[4] / p[4], q_new / p[5]) < 1e-12);
        let sde = m.build(&p2).unwrap();
        for f in freqs() {
            let s0 = m.closed_spectrum(&p, f).unwrap();
            let s1 = m.closed_spectrum(&p2, f).unwrap();
            let s2 = sde.spectrum(m.observable(), f);
            assert!(
                rel(s0, s1) < 1e-10 && rel(s0, s2) < 1e-10,
                "f {f}: {s0} {s1} {s2}"
            );
        }
    }
    println!("{moved} of 200 sets moved");
    assert!(moved >= 50, "only {moved} of 200 sets could be moved");
    // models without a redundant parameter have no flat direction to follow
    assert!(model("two-ou")
        .along_flat(&[0.01, 1e-3, 5.0, 1e-4], 1.0)
        .is_none());
}

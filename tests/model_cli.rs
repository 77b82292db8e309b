//! `shaker model spectrum|msd` against closed forms written out here, independently of the
//! library: Eq. 8b (two-OU), Eq. A7 (tracer3), the itinerant oscillator (Eq. 1) and the model
//! of Baldovin et al. (Eq. 5) solved in Fourier space as 2x2 systems, the AR(1) spectrum of a
//! sampled OU, and the two-OU MSD (physics.md section 3). All to 1e-10 relative.

use std::f64::consts::PI;

fn shaker(args: &[&str]) -> std::process::Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .expect("run shaker")
}

/// Run `shaker model KIND MODEL --param ... --json EXTRA` and return the two arrays.
fn curve(kind: &str, model: &str, params: &[(&str, f64)], extra: &[&str]) -> (Vec<f64>, Vec<f64>) {
    let mut args = vec![
        "model".to_string(),
        kind.into(),
        model.into(),
        "--json".into(),
    ];
    for (k, v) in params {
        args.push("--param".into());
        args.push(format!("{k}={v:e}"));
    }
    args.extend(extra.iter().map(|s| s.to_string()));
    let out = shaker(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (kx, ky) = if kind == "spectrum" {
        ("f", "S")
    } else {
        ("t", "msd")
    };
    let arr = |k: &str| -> Vec<f64> {
        v[k].as_array()
            .unwrap_or_else(|| panic!("no {k} in {v}"))
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    (arr(kx), arr(ky))
}

fn assert_close(what: &str, x: &[f64], got: &[f64], want: impl Fn(f64) -> f64) {
    assert!(x.len() >= 50, "{what}: only {} points", x.len());
    for (&x, &g) in x.iter().zip(got) {
        let w = want(x);
        let rel = ((g - w) / w).abs();
        assert!(
            rel < 1e-10,
            "{what} at {x}: {g} vs closed form {w} (rel {rel:e})"
        );
    }
}

#[test]
fn two_ou_spectrum_is_eq_8b() {
    let (t1, q1, t2, q2) = (1.1e-2, 1.4e-3, 3.9e3, 9.9e-5);
    let (f, s) = curve(
        "spectrum",
        "two-ou",
        &[("tau1", t1), ("q1", q1), ("tau2", t2), ("q2", q2)],
        &["--fmin", "1e-4", "--fmax", "1e3", "--points", "120"],
    );
    assert_eq!((f[0], *f.last().unwrap(), f.len()), (1e-4, 1e3, 120));
    let ou = |q: f64, tau: f64, f: f64| q * tau / (PI * (1.0 + (2.0 * PI * f * tau).powi(2)));
    assert_close("two-ou S", &f, &s, |f| ou(q1, t1, f) + ou(q2, t2, f));
}

#[test]
fn tracer3_spectrum_is_eq_a7() {
    // Table I, Gamma = 39.8 tracer exp.
    let (t1, q1, t2, q2, tau, q, a) = (1.11e-1, 2.0e-3, 1.1e1, 2.5e-3, 4.2e-3, 9.5e-1, 2.1);
    let (f, s) = curve(
        "spectrum",
        "tracer3",
        &[
            ("tau1", t1),
            ("q1", q1),
            ("tau2", t2),
            ("q2", q2),
            ("tau", tau),
            ("q", q),
            ("alpha", a),
        ],
        &["--fmin", "1e-3", "--fmax", "1e3"],
    );
    let (m1, m2, m) = (1.0 / t1, 1.0 / t2, 1.0 / tau);
    // Eq. A7 as printed, F = 2 pi f
    let a7 = |f: f64| {
        let ff = 2.0 * PI * f;
        let n = ff.powi(4) * q
            + ff.powi(2) * (m1.powi(2) * q + m1 * m * q1 + m2.powi(2) * q + m2 * m * q2)
            + m1.powi(2) * m2.powi(2) * q
            + m1.powi(2) * m2 * m * q2
            + m1 * m2.powi(2) * m * q1;
        let d = ff.powi(6)
            + ff.powi(4) * (m1.powi(2) + m2.powi(2) + m.powi(2) - 2.0 * m * a)
            + ff.powi(2)
                * (m1.powi(2) * m2.powi(2)
                    + m1.powi(2) * m.powi(2)
                    + 2.0 * m1 * m.powi(2) * a
                    + m2.powi(2) * m.powi(2)
                    - 2.0 * m2.powi(2) * m * a
                    + m.powi(2) * a.powi(2))
            + m2.powi(2) * m.powi(2) * (a + m1).powi(2);
        m / PI * n / d
    };
    assert_close("tracer3 S", &f, &s, a7);
}

/// Complex numbers as (re, im) pairs, enough for the 2x2 solutions below.
#[derive(Clone, Copy)]
struct C(f64, f64);
impl C {
    fn add(self, o: C) -> C {
        C(self.0 + o.0, self.1 + o.1)
    }
    fn sub(self, o: C) -> C {
        C(self.0 - o.0, self.1 - o.1)
    }
    fn mul(self, o: C) -> C {
        C(self.0 * o.0 - self.1 * o.1, self.0 * o.1 + self.1 * o.0)
    }
    fn div(self, o: C) -> C {
        let d = o.0 * o.0 + o.1 * o.1;
        C(
            (self.0 * o.0 + self.1 * o.1) / d,
            (self.1 * o.0 - self.0 * o.1) / d,
        )
    }
    fn abs2(self) -> f64 {
        self.0 * self.0 + self.1 * self.1
    }
    fn re(x: f64) -> C {
        C(x, 0.0)
    }
}

#[test]
fn itinerant_spectrum_is_its_fourier_solution() {
    let (i, g, k, t, i0, g0, t0) = (2.0, 30.0, 4.0e3, 0.5, 50.0, 40.0, 0.2);
    let (f, s) = curve(
        "spectrum",
        "itinerant",
        &[
            ("I", i),
            ("gamma", g),
            ("k", k),
            ("T", t),
            ("I0", i0),
            ("gamma0", g0),
            ("T0", t0),
        ],
        &["--fmin", "1e-2", "--fmax", "1e3"],
    );
    // s z = omega - omega_0 eliminates z: with K = k / s,
    // (I s + gamma + K) omega - K omega_0 = xi,  -K omega + (I_0 s + gamma_0 + K) omega_0 = xi_0,
    // <|xi|^2> = 2 gamma T, <|xi_0|^2> = 2 gamma_0 T_0, S = <|omega|^2> / (2 pi).
    let want = |f: f64| {
        let s = C(0.0, 2.0 * PI * f);
        let kk = C::re(k).div(s);
        let a = C::re(i).mul(s).add(C::re(g)).add(kk);
        let d = C::re(i0).mul(s).add(C::re(g0)).add(kk);
        let det = a.mul(d).sub(kk.mul(kk));
        (2.0 * g * t * d.div(det).abs2() + 2.0 * g0 * t0 * kk.div(det).abs2()) / (2.0 * PI)
    };
    assert_close("itinerant S", &f, &s, want);
}

#[test]
fn baldovin_spectrum_is_its_fourier_solution() {
    let (a1, a2, b, a0, b0) = (80.0, 2.0e4, 3.0, 5.0, 0.7);
    let (f, s) = curve(
        "spectrum",
        "baldovin",
        &[("A1", a1), ("A2", a2), ("B", b), ("A0", a0), ("B0", b0)],
        &["--fmin", "1e-2", "--fmax", "1e3"],
    );
    // omega_0 = xi_0 / (s + A_0); (s + A_1 + A_2 / s) omega = xi + (A_2 / s) omega_0.
    let want = |f: f64| {
        let s = C(0.0, 2.0 * PI * f);
        let den = s.add(C::re(a1)).add(C::re(a2).div(s));
        let w0 = C::re(1.0).div(s.add(C::re(a0)));
        let g0 = C::re(a2).div(s).mul(w0).div(den);
        let g = C::re(1.0).div(den);
        (2.0 * b * g.abs2() + 2.0 * b0 * g0.abs2()) / (2.0 * PI)
    };
    assert_close("baldovin S", &f, &s, want);
}

#[test]
fn sampled_ou_spectrum_is_the_ar1_spectrum() {
    let (tau, q, dt) = (0.01, 2.0, 2e-3);
    let (f, s) = curve(
        "spectrum",
        "ou",
        &[("tau", tau), ("q", q)],
        &["--dt", "2e-3", "--fmin", "0.1", "--fmax", "250"],
    );
    // x_{n+1} = phi x_n + xi, var = q: S_d = (dt / 2 pi) q (1 - phi^2) / |1 - phi e^{-i w dt}|^2
    let phi = (-dt / tau).exp();
    let want = |f: f64| {
        let wd = 2.0 * PI * f * dt;
        dt / (2.0 * PI) * q * (1.0 - phi * phi) / (1.0 - 2.0 * phi * wd.cos() + phi * phi)
    };
    assert_close("sampled ou S", &f, &s, want);
}

#[test]
fn two_ou_msd_is_the_closed_form() {
    let (t1, q1, t2, q2) = (1.2e-2, 2.0e-3, 12.0, 6.1e-6);
    let (t, m) = curve(
        "msd",
        "two-ou",
        &[("tau1", t1), ("q1", q1), ("tau2", t2), ("q2", q2)],
        &["--tmin", "1e-2", "--tmax", "1e3"],
    );
    let ou = |q: f64, tau: f64, t: f64| {
        2.0 * q * tau * t + 2.0 * q * tau * tau * ((-t / tau).exp() - 1.0)
    };
    assert_close("two-ou msd", &t, &m, |t| ou(q1, t1, t) + ou(q2, t2, t));
}

#[test]
fn figure_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("fig6");
    let out = shaker(&[
        "model",
        "spectrum",
        "ou",
        "--param",
        "tau=0.1",
        "--param",
        "q=1",
        "-o",
        stem.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let png = std::fs::read(dir.path().join("fig6.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(dir.path().join("fig6.svg")).unwrap();
    assert!(svg.contains("<svg"));
    let out = shaker(&["model", "msd", "ou", "--param", "tau=0.1", "--json"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("q [s^-2]"));
    let out = shaker(&[
        "model", "spectrum", "ou", "--param", "tau=-1", "--param", "q=1", "--json",
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("tau"));
    assert!(!out.status.success());
}

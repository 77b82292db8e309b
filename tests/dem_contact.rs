//! Analytic tests of the native DEM contact law (after Chung & Ooi 2011 and LAMMPS's granular
//! unit tests; physics.md section 5).

mod dem_support;
use dem_support::*;
use shaker::dem::contact::damping::{self, Damping};
use shaker::dem::{Container, Drive, Frame};

fn head_on(damping: Damping, v: f64) -> (f64, f64) {
    let p = params(1e-7, 0.3, damping, Container::none(), Drive::gravity(0.0));
    let mut s = sim(
        p,
        &[
            ([0.0, 0.0, 0.0], [v / 2.0, 0.0, 0.0], [0.0; 3]),
            ([2.0 * R + 1e-6, 0.0, 0.0], [-v / 2.0, 0.0, 0.0], [0.0; 3]),
        ],
    );
    let dmax = collide_pair(&mut s, 200_000);
    let e = (s.state.v[1][0] - s.state.v[0][0]) / v;
    (e, dmax)
}

/// Independent RK4 integration of m* delta'' = -k delta^(3/2) - eta(delta) delta' for a
/// head-on impact at speed v; returns the restitution.
fn ode_restitution(m_eff: f64, k: f64, v: f64, eta: impl Fn(f64) -> f64) -> f64 {
    let acc = |d: f64, w: f64| {
        if d > 0.0 {
            (-k * d.powf(1.5) - eta(d) * w) / m_eff
        } else {
            0.0
        }
    };
    let h = 1e-9;
    let (mut d, mut w) = (0.0f64, v);
    for i in 0..100_000_000u64 {
        let (k1d, k1w) = (w, acc(d, w));
        let (k2d, k2w) = (w + 0.5 * h * k1w, acc(d + 0.5 * h * k1d, w + 0.5 * h * k1w));
        let (k3d, k3w) = (w + 0.5 * h * k2w, acc(d + 0.5 * h * k2d, w + 0.5 * h * k2w));
        let (k4d, k4w) = (w + h * k3w, acc(d + h * k3d, w + h * k3w));
        d += h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
        w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        if i > 10 && d <= 0.0 {
            return -w / v;
        }
    }
    f64::NAN
}

#[test]
fn head_on_restitution_for_each_damping_model() {
    // LIGGGHTS form: restitution equals its input (PITFALLS item 4 measured 0.9003 for 0.9)
    let (e, _) = head_on(Damping::restitution(0.9), 1.0);
    assert!((e - 0.9).abs() < 1e-3, "restitution form: {e}");
    // LAMMPS tsuji with input 0.9: LAMMPS measures 0.928 (PITFALLS item 4)
    let (e, _) = head_on(Damping::tsuji_from_input(0.9), 1.0);
    assert!((e - 0.928).abs() < 1.5e-3, "tsuji(0.9): {e}");
    // tsuji with the input that gives 0.9, at two speeds (Hertz + tsuji: speed independent)
    for v in [0.2, 2.0] {
        let (e, _) = head_on(Damping::tsuji_for_restitution(0.9), v);
        assert!((e - 0.9).abs() < 1e-3, "tsuji for 0.9 at {v} m/s: {e}");
    }
    // viscoelastic: against an independent ODE integration (speed dependent)
    let eta0 = 3e7;
    let m_eff = mass() / 2.0;
    let r_eff = R / 2.0;
    let e_star = E / (2.0 * (1.0 - NU * NU));
    let k = 4.0 / 3.0 * e_star * r_eff.sqrt();
    for v in [0.3, 1.0] {
        let (e, _) = head_on(Damping::Viscoelastic { eta0 }, v);
        let e_ref = ode_restitution(m_eff, k, v, |d| eta0 * (r_eff * d).sqrt() * m_eff);
        assert!(e_ref < 0.99 && e_ref > 0.3, "{e_ref}");
        assert!(
            (e - e_ref).abs() < 1e-3,
            "viscoelastic at {v}: {e} vs {e_ref}"
        );
    }
    // and the library's dimensionless restitution agrees with the ODE for tsuji
    let alpha = damping::tsuji_alpha(0.8);
    let e_ref = ode_restitution(m_eff, k, 1.0, |d| {
        alpha * (m_eff * 4.0 / 3.0 * e_star * (r_eff * d).sqrt()).sqrt()
    });
    assert!((damping::restitution_of_alpha(alpha) - e_ref).abs() < 1e-5);
}

#[test]
fn hertz_peak_overlap_and_force() {
    let v = 1.0;
    let (e, dmax) = head_on(Damping::Tsuji { alpha: 0.0 }, v);
    let m_eff = mass() / 2.0;
    let e_star = E / (2.0 * (1.0 - NU * NU));
    let k = 4.0 / 3.0 * e_star * (R / 2.0f64).sqrt();
    let d_ref = (5.0 * m_eff * v * v / (4.0 * k)).powf(0.4);
    assert!(
        (dmax / d_ref - 1.0).abs() < 1e-4,
        "peak overlap {dmax} vs {d_ref}"
    );
    assert!((k * dmax.powf(1.5) / (k * d_ref.powf(1.5)) - 1.0).abs() < 2e-4);
    assert!((e - 1.0).abs() < 1e-6, "elastic impact restitution {e}");
}

#[test]
fn wall_impact_uses_rigid_wall_modulus() {
    let v = 0.5;
    let p = params(
        1e-7,
        0.3,
        Damping::Tsuji { alpha: 0.0 },
        Container::floor_only(),
        Drive::gravity(0.0),
    );
    let mut s = sim(p, &[([0.0, 0.0, R + 1e-6], [0.0, 0.0, -v], [0.0; 3])]);
    let dmax = bounce(&mut s, 200_000);
    let e_wall = E / (1.0 - NU * NU);
    let k = 4.0 / 3.0 * e_wall * R.sqrt();
    let d_ref = (5.0 * mass() * v * v / (4.0 * k)).powf(0.4);
    assert!(
        (dmax / d_ref - 1.0).abs() < 1e-4,
        "wall peak overlap {dmax} vs {d_ref}"
    );
    assert!((s.state.v[0][2] / v - 1.0).abs() < 1e-6);
    // damped wall impact gives the restitution of the law
    let p = params(
        1e-7,
        0.3,
        Damping::tsuji_for_restitution(0.8),
        Container::floor_only(),
        Drive::gravity(0.0),
    );
    let mut s = sim(p, &[([0.0, 0.0, R + 1e-6], [0.0, 0.0, -v], [0.0; 3])]);
    bounce(&mut s, 200_000);
    assert!(
        (s.state.v[0][2] / v - 0.8).abs() < 1e-3,
        "{}",
        s.state.v[0][2] / v
    );
}

#[test]
fn oblique_impact_in_full_sliding() {
    let (vn, vt, mu) = (0.5, 3.0, 0.2);
    let mut p = params(
        1e-7,
        mu,
        Damping::tsuji_for_restitution(0.9),
        Container::floor_only(),
        Drive::gravity(0.0),
    );
    p.wall_lever_overlap = 0.0; // the rigid-body formula assumes the lever R
    let mut s = sim(p, &[([0.0, 0.0, R + 1e-6], [vt, 0.0, -vn], [0.0; 3])]);
    bounce(&mut s, 200_000);
    let e = s.state.v[0][2] / vn;
    let vt_ref = vt - mu * (1.0 + e) * vn;
    let wy_ref = 5.0 * mu * (1.0 + e) * vn / (2.0 * R);
    assert!(
        (s.state.v[0][0] / vt_ref - 1.0).abs() < 2e-4,
        "v_t {} vs {vt_ref}",
        s.state.v[0][0]
    );
    assert!(
        (s.state.omega[0][1] / wy_ref - 1.0).abs() < 2e-3,
        "w {} vs {wy_ref}",
        s.state.omega[0][1]
    );
}

#[test]
fn sliding_sphere_rolls_at_five_sevenths() {
    let u0 = 0.1;
    let g = 9.81;
    let p = params(
        1e-6,
        0.3,
        Damping::tsuji_for_restitution(0.5),
        Container::floor_only(),
        Drive::gravity(g),
    );
    let k = 4.0 / 3.0 * E / (1.0 - NU * NU) * R.sqrt();
    let d0 = (mass() * g / k).powf(2.0 / 3.0);
    let mut s = sim(p, &[([0.0, 0.0, R - d0], [u0, 0.0, 0.0], [0.0; 3])]);
    // sliding lasts 2 u0 / (7 mu g) = 9.7 ms
    s.run(20_000).expect("run");
    let v = s.state.v[0][0];
    assert!(
        (v / (5.0 / 7.0 * u0) - 1.0).abs() < 1e-3,
        "rolling speed {v}"
    );
    let slip = v - s.state.omega[0][1] * R;
    assert!(slip.abs() < 1e-5 * u0, "still slipping: {slip}");
}

#[test]
fn resting_sphere_static_overlap() {
    let g = 9.81;
    let p = params(
        1e-6,
        0.3,
        Damping::tsuji_for_restitution(0.5),
        Container::floor_only(),
        Drive::gravity(g),
    );
    let mut s = sim(p, &[([0.0, 0.0, R], [0.0; 3], [0.0; 3])]);
    s.run(40_000).expect("run");
    let k = 4.0 / 3.0 * E / (1.0 - NU * NU) * R.sqrt();
    let d_ref = (mass() * g / k).powf(2.0 / 3.0);
    let d = R - s.state.x[0][2];
    assert!(
        (d / d_ref - 1.0).abs() < 1e-6,
        "static overlap {d} vs {d_ref}"
    );
}

#[test]
fn free_fall_in_the_shaken_container_frame() {
    let (g, f, gamma, ts) = (9.81, 200.0, 40.0, 1e-3);
    let w = 2.0 * std::f64::consts::PI * f;
    let a = gamma * g / (w * w);
    let drive = Drive {
        gravity: g,
        amplitude: a,
        omega: w,
        start: ts,
        frame: Frame::Container,
    };
    let p = params(
        1e-6,
        0.3,
        Damping::restitution(0.9),
        Container::none(),
        drive,
    );
    let mut s = sim(p, &[([0.0, 0.0, 0.0], [0.0; 3], [0.0; 3])]);
    for _ in 0..4 {
        s.run(2_500).expect("run");
        let t = s.time();
        let v_ref = -g * t + a * w * (1.0 - (w * (t - ts)).cos());
        assert!(
            (s.state.v[0][2] - v_ref).abs() < 1e-6,
            "t = {t}: {} vs {v_ref}",
            s.state.v[0][2]
        );
    }
}

#[test]
fn oblique_sphere_sphere_contact_conserves_angular_momentum() {
    // the geometry of the LAMMPS trial in.angmom: far from the origin, spinning, oblique
    let p = params(
        1e-7,
        0.5,
        Damping::tsuji_from_input(0.7),
        Container::none(),
        Drive::gravity(0.0),
    );
    let mut s = sim(
        p,
        &[
            ([0.010, 0.020, 0.030], [0.5, 0.0, 0.0], [30.0, -20.0, 50.0]),
            (
                [0.0132, 0.0224, 0.0312],
                [-0.5, 0.0, 0.0],
                [-10.0, 40.0, -60.0],
            ),
        ],
    );
    let l0 = s.angular_momentum();
    let ke0 = s.kinetic_energy();
    collide_pair(&mut s, 100_000);
    let l1 = s.angular_momentum();
    let dl = ((l1[0] - l0[0]).powi(2) + (l1[1] - l0[1]).powi(2) + (l1[2] - l0[2]).powi(2)).sqrt();
    let ln = (l0[0].powi(2) + l0[1].powi(2) + l0[2].powi(2)).sqrt();
    assert!(dl / ln < 1e-12, "relative change of L: {}", dl / ln);
    // the contact really was frictional and dissipative
    assert!(s.kinetic_energy() < 0.95 * ke0);
    let w = s.state.omega[0];
    let dw = ((w[0] - 30.0).powi(2) + (w[1] + 20.0).powi(2) + (w[2] - 50.0).powi(2)).sqrt();
    assert!(dw > 1.0, "spin change {dw}");
}

//! The audit's expected values against analytic limits and independent computations.

use approx::assert_relative_eq;
use shaker::audit::expect::*;
use shaker::audit::Material;

#[test]
fn hooke_ode_matches_the_analytic_restitution() {
    let m = 1.3e-4;
    for e in [0.3, 0.7, 0.9] {
        let g = hooke_gamma_for(e, 1e5, m);
        assert_relative_eq!(hooke_restitution(1e5, g, m), e, max_relative = 1e-12);
        let ode = restitution(NormalModel::Hooke { k: 1e5, gamma: g }, m, 0.7);
        assert_relative_eq!(ode, e, max_relative = 1e-7);
    }
}

#[test]
fn undamped_hertz_peak_overlap_and_impulse() {
    // alpha_max = (5 m* V^2 / (4 k))^(2/5), k = (4/3) E* sqrt(R*); impulse 2 m* V (e = 1)
    let (m, v, es, r) = (1.3e-4, 0.8, 1.1e9, 1e-3);
    let c = contact_integrals(
        NormalModel::HertzLiggghts {
            e_star: es,
            r_eff: r,
            e_in: 1.0,
        },
        m,
        v,
    );
    let k = 4.0 / 3.0 * es * r.sqrt();
    assert_relative_eq!(c.restitution, 1.0, max_relative = 1e-6);
    assert_relative_eq!(
        c.peak_overlap,
        (5.0 * m * v * v / (4.0 * k)).powf(0.4),
        max_relative = 1e-6
    );
    assert_relative_eq!(c.impulse, 2.0 * m * v, max_relative = 1e-6);
    // full-sliding spin with lever R: omega = 5 mu (1 + e) v_n / (2 R) (physics.md section 5)
    let spin = sliding_spin(&c, 0.3, m, 2e-3, false);
    assert_relative_eq!(
        spin,
        5.0 * 0.3 * 2.0 * v / (2.0 * 2e-3),
        max_relative = 1e-6
    );
    // the contact-point lever arm gives less, by (mu/I)(1/2) int delta |F| dt > 0
    assert!(sliding_spin(&c, 0.3, m, 2e-3, true) < spin);
}

#[test]
fn hertz_damping_models_are_speed_independent() {
    // damping ~ sqrt(m k_n) ~ delta^(1/4): e does not depend on the impact speed
    let mat = Material::default();
    for model in [
        NormalModel::HertzTsuji {
            e_star: mat.e_star(),
            r_eff: 1e-3,
            e_in: 0.9,
        },
        NormalModel::HertzLiggghts {
            e_star: mat.e_star(),
            r_eff: 1e-3,
            e_in: 0.7,
        },
    ] {
        let a = restitution(model, 1.3e-4, 0.05);
        let b = restitution(model, 1.3e-4, 3.0);
        assert_relative_eq!(a, b, max_relative = 1e-6);
    }
}

#[test]
fn tsuji_input_is_not_the_output_but_liggghts_is_close() {
    // PITFALLS item 4: LAMMPS `damping tsuji` with e = 0.9 in measured 0.928, 0.862 in 0.900;
    // LIGGGHTS's form measured 0.9003 for 0.9
    let t = |e| {
        restitution(
            NormalModel::HertzTsuji {
                e_star: 1e9,
                r_eff: 1e-3,
                e_in: e,
            },
            1.3e-4,
            1.0,
        )
    };
    assert!((t(0.9) - 0.928).abs() < 1e-3, "{}", t(0.9));
    assert!((t(0.862) - 0.900).abs() < 1e-3, "{}", t(0.862));
    let l = restitution(
        NormalModel::HertzLiggghts {
            e_star: 1e9,
            r_eff: 1e-3,
            e_in: 0.9,
        },
        1.3e-4,
        1.0,
    );
    assert!((l - 0.9).abs() < 1e-3, "{l}");
}

#[test]
fn static_overlap_balances_gravity() {
    let m = Material::default();
    let d = hertz_static_overlap(m.mass(), 9.81, m.e_star(), m.radius());
    let f = 4.0 / 3.0 * m.e_star() * m.radius().sqrt() * d.powf(1.5);
    assert_relative_eq!(f, m.mass() * 9.81, max_relative = 1e-12);
    assert_relative_eq!(
        effective_modulus(2e9, 0.3),
        2e9 / 1.82,
        max_relative = 1e-15
    );
    assert_relative_eq!(belt_rolling_speed(0.7), 0.2, max_relative = 1e-15);
}

//! The restitution input of LAMMPS's `damping tsuji` (PITFALLS item 4).
//!
//! With Hertz contacts LAMMPS's normal force is
//! F = k_n delta - eta_n v_n, k_n = (4/3) E* a, a = sqrt(R* delta),
//! eta_n = alpha(e_in) sqrt(m* k_n), where alpha is Tsuji's fitted polynomial
//! alpha(e) = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4 - 18.022 e^5 + 4.8218 e^6.
//! In the units delta = delta_0 u, t = T tau with T^2 = m* / (K sqrt(delta_0)), K = (4/3) E* sqrt(R*),
//! and delta_0 chosen so that the impact speed is delta_0 / T, a head-on impact becomes
//!
//! u'' = -u^(3/2) - alpha u^(1/4) u',  u(0) = 0, u'(0) = 1,
//!
//! so the restitution e = -u'(tau_end) (u(tau_end) = 0, the force is not clipped at zero, as in
//! LAMMPS without `limit_damping`) depends on alpha only: not on speed, mass, radius or modulus,
//! and the same input serves grain-grain and grain-wall contacts. The polynomial is only Tsuji's
//! fit of this curve, so alpha(e) does not return e: e = 0.9 in gives 0.928. We integrate the
//! equation above (RK4) and invert it by bisection: [`tsuji_input`] gives the e_in whose
//! contact restitutes the physical e.
//!
//! LIGGGHTS's restitution law (`damping = "restitution"` in the schema) is the same force with
//! gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* a, beta = ln e / sqrt(ln^2 e + pi^2);
//! since sqrt(m* k_n) = sqrt(2/3) sqrt(S_n m*), that is alpha = -sqrt(5) beta exactly
//! ([`liggghts_alpha`]).

/// Tsuji's polynomial alpha(e) as LAMMPS evaluates it for `damping tsuji`.
pub fn tsuji_alpha(e: f64) -> f64 {
    let c = [1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218];
    c.iter().rev().fold(0.0, |acc, &ci| acc * e + ci)
}

/// alpha of LIGGGHTS's restitution law: -sqrt(5) ln e / sqrt(ln^2 e + pi^2).
pub fn liggghts_alpha(e: f64) -> f64 {
    let l = e.ln();
    -(5f64).sqrt() * l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

fn rhs(u: f64, v: f64, alpha: f64) -> f64 {
    let up = u.max(0.0);
    -up * up.sqrt() - alpha * up.sqrt().sqrt() * v
}

/// Restitution of the reduced Hertz contact with damping prefactor `alpha`:
/// -u' when u returns to 0 (RK4, step 2e-4 in reduced time; 0 when the grains never separate).
pub fn hertz_restitution(alpha: f64) -> f64 {
    let h = 2e-4;
    let (mut u, mut v) = (0.0f64, 1.0f64);
    let mut t = 0.0;
    while t < 200.0 {
        let (k1u, k1v) = (v, rhs(u, v, alpha));
        let (k2u, k2v) = (
            v + 0.5 * h * k1v,
            rhs(u + 0.5 * h * k1u, v + 0.5 * h * k1v, alpha),
        );
        let (k3u, k3v) = (
            v + 0.5 * h * k2v,
            rhs(u + 0.5 * h * k2u, v + 0.5 * h * k2v, alpha),
        );
        let (k4u, k4v) = (v + h * k3v, rhs(u + h * k3u, v + h * k3v, alpha));
        let un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if un < 0.0 && t > 0.0 {
            // linear interpolation of the velocity at the crossing
            let s = u / (u - un);
            return -(v + s * (vn - v));
        }
        u = un;
        v = vn;
        t += h;
    }
    0.0
}

/// Bisection for an increasing function on [lo, hi].
fn bisect(f: impl Fn(f64) -> f64, target: f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The e_in of LAMMPS's Tsuji polynomial that gives the damping prefactor `alpha`
/// (alpha(e) decreases on (0, 1]; alpha above alpha(0.01) maps to 0.01, below alpha(1) to 1).
pub fn tsuji_input_for_alpha(alpha: f64) -> f64 {
    bisect(|e| -tsuji_alpha(e), -alpha, 0.01, 1.0)
}

/// The `damping tsuji` input that makes a Hertz contact restitute `e` (0 < e <= 1).
pub fn tsuji_input(e: f64) -> f64 {
    if e >= 1.0 {
        return 1.0;
    }
    // hertz_restitution decreases with alpha: find alpha, then e_in
    let alpha = bisect(|a| -hertz_restitution(a), -e, 0.0, 3.0);
    tsuji_input_for_alpha(alpha)
}

/// The `damping tsuji` input that reproduces LIGGGHTS's restitution law for `e`.
pub fn liggghts_input(e: f64) -> f64 {
    if e >= 1.0 {
        return 1.0;
    }
    tsuji_input_for_alpha(liggghts_alpha(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_contact_is_elastic_and_polynomial_is_decreasing() {
        assert!((hertz_restitution(0.0) - 1.0).abs() < 1e-6);
        let mut prev = f64::INFINITY;
        for i in 1..=100 {
            let a = tsuji_alpha(i as f64 / 100.0);
            assert!(a < prev, "alpha not decreasing at e = {}", i as f64 / 100.0);
            prev = a;
        }
    }

    #[test]
    fn tsuji_input_matches_the_measured_pitfalls_pairs() {
        // PITFALLS item 4 (measured with lmp): 0.9 in gives 0.928, 0.862 in gives 0.900
        assert!((hertz_restitution(tsuji_alpha(0.9)) - 0.928).abs() < 1.5e-3);
        assert!((tsuji_input(0.9) - 0.862).abs() < 1.5e-3);
        // round trip
        for e in [0.3, 0.5, 0.7, 0.9, 0.97] {
            let back = hertz_restitution(tsuji_alpha(tsuji_input(e)));
            assert!((back - e).abs() < 1e-6, "{e} -> {back}");
        }
        // LIGGGHTS's law gives 0.9003 for 0.9 (PITFALLS item 4)
        assert!((hertz_restitution(liggghts_alpha(0.9)) - 0.9003).abs() < 3e-4);
    }
}

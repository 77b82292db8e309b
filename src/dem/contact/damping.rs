//! Normal damping laws: the damping force is F_nd = -eta_n v_n (v_n the normal relative
//! velocity, negative when approaching), and the tangential damping coefficient is eta_t = eta_n.
//!
//! - `Tsuji` (LAMMPS `damping tsuji`): eta_n = alpha sqrt(m* k_n), k_n = (4/3) E* a, with
//!   alpha(e_in) = 1.2728 - 4.2783 e + 11.087 e^2 - 22.348 e^3 + 27.467 e^4 -
//!   18.022 e^5 + 4.8218 e^6 (Tsuji's fit). The restitution it gives is not e_in (PITFALLS
//!   item 4: e_in = 0.9 gives 0.928); [`tsuji_input_for`] finds the e_in for a wanted e.
//! - `Viscoelastic` (LAMMPS `damping viscoelastic`): eta_n = eta_n0 a m*.
//! - `Restitution` (LIGGGHTS `model hertz`): beta = ln e / sqrt(ln^2 e + pi^2),
//!   S_n = 2 E* sqrt(R* delta) = 2 E* a, eta_n = -2 sqrt(5/6) beta sqrt(S_n m*).
//!
//! With Hertz stiffness, `Tsuji` and `Restitution` both give eta_n proportional to
//! sqrt(m* k_n) (Restitution: alpha = -sqrt(5) beta), so the restitution of a head-on impact
//! does not depend on the impact speed; [`restitution_of_alpha`] computes it from the
//! dimensionless collision u'' = -u^(3/2) - alpha u^(1/4) u'.

use std::f64::consts::PI;

/// A normal damping law with its coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// LAMMPS tsuji with the coefficient alpha already evaluated (see [`tsuji_alpha`]).
    Tsuji { alpha: f64 },
    /// LAMMPS viscoelastic with eta_n0 [1/(m s)].
    Viscoelastic { eta0: f64 },
    /// LIGGGHTS restitution form with beta = ln e / sqrt(ln^2 e + pi^2) (<= 0).
    Restitution { beta: f64 },
}

impl Damping {
    /// LAMMPS tsuji from its input restitution e_in.
    pub fn tsuji_from_input(e_in: f64) -> Self {
        Damping::Tsuji {
            alpha: tsuji_alpha(e_in),
        }
    }
    /// LAMMPS tsuji with the input chosen so that the measured restitution is `e`.
    pub fn tsuji_for_restitution(e: f64) -> Self {
        Damping::Tsuji {
            alpha: alpha_for_restitution(e),
        }
    }
    /// LIGGGHTS restitution form for restitution e.
    pub fn restitution(e: f64) -> Self {
        Damping::Restitution {
            beta: liggghts_beta(e),
        }
    }

    /// Normal damping coefficient eta_n [kg/s] of a contact with effective mass m*, effective
    /// modulus E*, contact radius a and normal stiffness k_n = (4/3) E* a.
    #[inline(always)]
    pub fn eta_n(&self, m_eff: f64, e_star: f64, a: f64, kn: f64) -> f64 {
        match *self {
            Damping::Tsuji { alpha } => alpha * (m_eff * kn).sqrt(),
            Damping::Viscoelastic { eta0 } => eta0 * a * m_eff,
            Damping::Restitution { beta } => {
                let s_n = 2.0 * e_star * a;
                -2.0 * (5.0f64 / 6.0).sqrt() * beta * (s_n * m_eff).sqrt()
            }
        }
    }
}

/// Tsuji's polynomial alpha(e) as LAMMPS evaluates it.
pub fn tsuji_alpha(e: f64) -> f64 {
    1.2728 - 4.2783 * e + 11.087 * e.powi(2) - 22.348 * e.powi(3) + 27.467 * e.powi(4)
        - 18.022 * e.powi(5)
        + 4.8218 * e.powi(6)
}

/// LIGGGHTS beta(e) = ln e / sqrt(ln^2 e + pi^2).
pub fn liggghts_beta(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + PI * PI).sqrt()
}

/// Restitution of a head-on Hertz impact with eta_n = alpha sqrt(m* k_n): integrates the
/// dimensionless u'' = -u^(3/2) - alpha u^(1/4) u', u(0) = 0, u'(0) = 1 (RK4) until u < 0
/// again and returns -u'. The normal force may turn attractive near the end of the contact
/// (no clipping, as LAMMPS without `limit_damping`).
pub fn restitution_of_alpha(alpha: f64) -> f64 {
    let f = |u: f64, w: f64| -> f64 {
        let up = u.max(0.0);
        let sq = up.sqrt();
        -up * sq - alpha * sq.sqrt() * w
    };
    let h = 2e-5;
    let (mut u, mut w) = (0.0f64, 1.0f64);
    let mut started = false;
    for _ in 0..10_000_000 {
        let k1u = w;
        let k1w = f(u, w);
        let k2u = w + 0.5 * h * k1w;
        let k2w = f(u + 0.5 * h * k1u, w + 0.5 * h * k1w);
        let k3u = w + 0.5 * h * k2w;
        let k3w = f(u + 0.5 * h * k2u, w + 0.5 * h * k2w);
        let k4u = w + h * k3w;
        let k4w = f(u + h * k3u, w + h * k3w);
        let un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
        let wn = w + h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        if started && un <= 0.0 {
            // linear interpolation of w at the crossing; the force vanishes there
            return -(w + (wn - w) * u / (u - un));
        }
        started = true;
        u = un;
        w = wn;
    }
    f64::NAN
}

/// alpha that gives restitution e with eta_n = alpha sqrt(m* k_n) (bisection on
/// [`restitution_of_alpha`], which falls monotonically with alpha). Remembered per process:
/// the solve takes ~0.4 s and every engine setup, test and sweep point asks again for the
/// same few values of e (the same bits as a new solve: [`solve_alpha_for_restitution`]).
pub fn alpha_for_restitution(e: f64) -> f64 {
    static SOLVED: std::sync::Mutex<Vec<(u64, f64)>> = std::sync::Mutex::new(Vec::new());
    let known = |s: &[(u64, f64)]| s.iter().find(|k| k.0 == e.to_bits()).map(|k| k.1);
    let lock = || SOLVED.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(alpha) = known(&lock()) {
        return alpha;
    }
    // solved without holding the lock (other values may be solved meanwhile)
    let alpha = solve_alpha_for_restitution(e);
    let mut solved = lock();
    if known(&solved).is_none() {
        solved.push((e.to_bits(), alpha));
    }
    alpha
}

/// The bisection of [`alpha_for_restitution`], every call anew.
pub fn solve_alpha_for_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0f64, 4.0f64);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if restitution_of_alpha(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The LAMMPS tsuji input e_in whose alpha(e_in) gives the measured restitution e
/// (what a LAMMPS deck must be given; bisection, alpha(e_in) falls with e_in on [0, 1]).
pub fn tsuji_input_for(e: f64) -> f64 {
    let target = alpha_for_restitution(e);
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if tsuji_alpha(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_remembered_alpha_is_the_solved_one() {
        for e in [0.8, 0.9, 0.8, 0.5, 1.0] {
            let (a, b) = (alpha_for_restitution(e), solve_alpha_for_restitution(e));
            assert_eq!(a.to_bits(), b.to_bits(), "e = {e}");
            assert_eq!(
                alpha_for_restitution(e).to_bits(),
                b.to_bits(),
                "e = {e}, again"
            );
        }
        assert!(alpha_for_restitution(0.8) > alpha_for_restitution(0.9));
    }

    #[test]
    fn undamped_collision_is_elastic() {
        assert!((restitution_of_alpha(0.0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn tsuji_inputs_reproduce_lammps_measurements() {
        // PITFALLS item 4, measured with LAMMPS: e_in 0.9 -> 0.928, e_in 0.862 -> 0.900
        assert!((restitution_of_alpha(tsuji_alpha(0.9)) - 0.928).abs() < 1.5e-3);
        assert!((restitution_of_alpha(tsuji_alpha(0.862)) - 0.900).abs() < 1.5e-3);
        assert!((tsuji_input_for(0.9) - 0.862).abs() < 2e-3);
    }

    #[test]
    fn liggghts_form_gives_its_input() {
        // PITFALLS item 4: 0.9 in gives 0.9003
        let alpha = -(5.0f64).sqrt() * liggghts_beta(0.9);
        assert!((restitution_of_alpha(alpha) - 0.9003).abs() < 3e-4);
    }
}

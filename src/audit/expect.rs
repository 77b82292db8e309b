//! Expected values of the audit checks, computed independently of any engine.
//!
//! Contact laws (physics.md section 5; Chung & Ooi 2011):
//! - Hertz normal force F = (4/3) E* sqrt(R*) delta^(3/2), E* = E / (2 (1 - nu^2)) for two bodies
//!   of one material, R* = R for a sphere on a flat wall, R/2 for two equal spheres.
//! - static overlap on a wall: delta = (m g / ((4/3) E* sqrt(R)))^(2/3).
//! - rolling on a belt: a sphere at rest put on a plane moving at V reaches rolling at v = 2 V / 7
//!   (angular momentum about the contact line conserved: m V R = (7/5) m u R in the belt frame).
//! - head-on restitution of a damping model: e = -delta'(t_end) / delta'(0) from the contact ODE
//!   m* delta'' = -F_el(delta) - F_damp(delta, delta'), integrated here with RK4.

use std::f64::consts::PI;

/// Effective modulus of two bodies of one material: E* = E / (2 (1 - nu^2)).
pub fn effective_modulus(e: f64, nu: f64) -> f64 {
    e / (2.0 * (1.0 - nu * nu))
}

/// Hertz overlap of a sphere of mass `m` resting on a flat wall under gravity `g`:
/// delta = (m g / ((4/3) E* sqrt(R)))^(2/3).
pub fn hertz_static_overlap(m: f64, g: f64, e_star: f64, radius: f64) -> f64 {
    (m * g / (4.0 / 3.0 * e_star * radius.sqrt())).powf(2.0 / 3.0)
}

/// Mass of a sphere of diameter `d` and density `rho`.
pub fn sphere_mass(d: f64, rho: f64) -> f64 {
    rho * PI * d * d * d / 6.0
}

/// Rolling speed reached by a sphere (at rest, no spin) on a plane moving at `v_wall`: 2 V / 7.
pub fn belt_rolling_speed(v_wall: f64) -> f64 {
    2.0 * v_wall / 7.0
}

/// Tsuji's damping coefficient alpha(e) as LAMMPS `damping tsuji` evaluates it (polynomial fit).
pub fn tsuji_alpha(e: f64) -> f64 {
    1.2728 - 4.2783 * e + 11.087 * e.powi(2) - 22.348 * e.powi(3) + 27.467 * e.powi(4)
        - 18.022 * e.powi(5)
        + 4.8218 * e.powi(6)
}

/// Normal contact model of a head-on collision (force on the overlap coordinate delta).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalModel {
    /// Linear spring-dashpot of LAMMPS `gran/hooke`: F = k delta + m* gamma delta'.
    Hooke { k: f64, gamma: f64 },
    /// Hertz with Tsuji damping (LAMMPS pair granular `hertz/material ... damping tsuji`):
    /// k_n = (4/3) E* a, a = sqrt(R* delta), F = k_n delta + alpha(e) sqrt(m* k_n) delta'.
    HertzTsuji { e_star: f64, r_eff: f64, e_in: f64 },
    /// Hertz with LIGGGHTS's damping: beta = ln e / sqrt(ln^2 e + pi^2),
    /// S_n = 2 E* sqrt(R* delta), gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),
    /// F = (4/3) E* sqrt(R* delta) delta + gamma_n delta'.
    HertzLiggghts { e_star: f64, r_eff: f64, e_in: f64 },
}

impl NormalModel {
    /// Normal force (repulsive positive) at overlap `d` and overlap rate `dd`, for reduced mass `m`.
    pub fn force(&self, d: f64, dd: f64, m: f64) -> f64 {
        match *self {
            NormalModel::Hooke { k, gamma } => k * d + m * gamma * dd,
            NormalModel::HertzTsuji {
                e_star,
                r_eff,
                e_in,
            } => {
                let kn = 4.0 / 3.0 * e_star * (r_eff * d.max(0.0)).sqrt();
                kn * d + tsuji_alpha(e_in) * (m * kn).sqrt() * dd
            }
            NormalModel::HertzLiggghts {
                e_star,
                r_eff,
                e_in,
            } => {
                let a = (r_eff * d.max(0.0)).sqrt();
                let le = e_in.ln();
                let beta = le / (le * le + PI * PI).sqrt();
                let sn = 2.0 * e_star * a;
                let gn = -2.0 * (5.0f64 / 6.0).sqrt() * beta * (sn * m).sqrt();
                4.0 / 3.0 * e_star * a * d + gn * dd
            }
        }
    }
}

/// Integrals over one normal contact, from the contact ODE.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactIntegrals {
    /// Restitution e = -delta'(end) / delta'(0).
    pub restitution: f64,
    /// Integral of |F_n| dt (the friction impulse per unit friction coefficient in sliding).
    pub impulse: f64,
    /// Integral of delta |F_n| dt.
    pub delta_impulse: f64,
    /// Largest overlap.
    pub peak_overlap: f64,
}

/// Integrate m* delta'' = -F(delta, delta') from delta = 0, delta' = `v0` with RK4 (2e5 steps
/// per contact time) until delta returns to zero.
pub fn contact_integrals(model: NormalModel, m_eff: f64, v0: f64) -> ContactIntegrals {
    // time scale: undamped contact time of the model at this speed
    let tc = match model {
        NormalModel::Hooke { k, .. } => PI * (m_eff / k).sqrt(),
        NormalModel::HertzTsuji { e_star, r_eff, .. }
        | NormalModel::HertzLiggghts { e_star, r_eff, .. } => {
            2.87 * (m_eff * m_eff / (r_eff * e_star * e_star * v0)).powf(0.2)
        }
    };
    let h = tc / 200_000.0;
    let acc = |d: f64, v: f64| -model.force(d, v, m_eff) / m_eff;
    let (mut d, mut v) = (0.0f64, v0);
    let (mut imp, mut dimp, mut peak) = (0.0, 0.0, 0.0f64);
    let mut t = 0.0;
    while t < 100.0 * tc {
        let (k1d, k1v) = (v, acc(d, v));
        let (k2d, k2v) = (v + 0.5 * h * k1v, acc(d + 0.5 * h * k1d, v + 0.5 * h * k1v));
        let (k3d, k3v) = (v + 0.5 * h * k2v, acc(d + 0.5 * h * k2d, v + 0.5 * h * k2v));
        let (k4d, k4v) = (v + h * k3v, acc(d + h * k3d, v + h * k3v));
        let nd = d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
        let nv = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        // Simpson's rule for the integrals over the step
        let f = |d: f64, v: f64| model.force(d.max(0.0), v, m_eff).abs();
        let (md, mv) = (0.5 * (d + nd), 0.5 * (v + nv));
        if nd < 0.0 {
            // exit inside this step: linear interpolation to delta = 0
            let frac = d / (d - nd);
            let hs = frac * h;
            let ve = v + frac * (nv - v);
            let (md, mv) = (0.5 * d, 0.5 * (v + ve));
            imp += hs / 6.0 * (f(d, v) + 4.0 * f(md, mv) + f(0.0, ve));
            dimp += hs / 6.0 * (d * f(d, v) + 4.0 * md * f(md, mv));
            return ContactIntegrals {
                restitution: -ve / v0,
                impulse: imp,
                delta_impulse: dimp,
                peak_overlap: peak,
            };
        }
        imp += h / 6.0 * (f(d, v) + 4.0 * f(md, mv) + f(nd, nv));
        dimp += h / 6.0 * (d * f(d, v) + 4.0 * md * f(md, mv) + nd * f(nd, nv));
        d = nd;
        v = nv;
        peak = peak.max(d);
        t += h;
    }
    ContactIntegrals {
        restitution: f64::NAN,
        impulse: imp,
        delta_impulse: dimp,
        peak_overlap: peak,
    }
}

/// Restitution of a head-on collision: [`contact_integrals`]'s e.
pub fn restitution(model: NormalModel, m_eff: f64, v0: f64) -> f64 {
    contact_integrals(model, m_eff, v0).restitution
}

/// Spin after an oblique impact on a wall in full sliding, with the friction torque applied at
/// `R - delta/2` from the centre (the contact point):
/// omega = (mu / I) (R int |F_n| dt - (1/2) int delta |F_n| dt), I = (2/5) m R^2.
/// With the lever arm R the second term is absent.
pub fn sliding_spin(
    c: &ContactIntegrals,
    mu: f64,
    m: f64,
    radius: f64,
    half_overlap_lever: bool,
) -> f64 {
    let i = 0.4 * m * radius * radius;
    let lever = if half_overlap_lever {
        radius * c.impulse - 0.5 * c.delta_impulse
    } else {
        radius * c.impulse
    };
    mu * lever / i
}

/// Analytic restitution of the linear spring-dashpot delta'' + gamma delta' + (k/m*) delta = 0:
/// e = exp(-beta pi / w_d), beta = gamma / 2, w_d = sqrt(k/m* - beta^2).
pub fn hooke_restitution(k: f64, gamma: f64, m_eff: f64) -> f64 {
    let beta = gamma / 2.0;
    let wd = (k / m_eff - beta * beta).sqrt();
    (-beta * PI / wd).exp()
}

/// Damping rate gamma_n of `gran/hooke` that gives restitution `e`:
/// gamma = 2 w0 (-ln e) / sqrt(pi^2 + ln^2 e), w0 = sqrt(k / m*).
pub fn hooke_gamma_for(e: f64, k: f64, m_eff: f64) -> f64 {
    let le = -e.ln();
    2.0 * (k / m_eff).sqrt() * le / (PI * PI + le * le).sqrt()
}

//! Contact laws between a grain and another body (grain, wall, blade): Hertz normal force
//! ([`normal`]), its damping ([`damping`]) and Mindlin friction ([`tangential`]).
//!
//! One contact is evaluated by [`evaluate`] from its geometry (unit normal n pointing from the
//! other body towards grain i, overlap delta, effective radius R* and mass m*) and the relative
//! velocity of the contact point, exactly in LAMMPS `pair granular`'s order:
//! v_r = v_i - v_j, v_n = (v_r.n) n, v_t = v_r - v_n + n x (R_i w_i + R_j w_j)
//! (full radii, as LAMMPS), F_n = F_ne - eta_n (v_r.n), F = F_n n + F_t. [`four`] evaluates
//! the grain-grain and the wall law over groups of four contacts, four at once with AVX2 (the
//! same bits).

pub mod damping;
pub mod four;
pub mod normal;
pub mod tangential;

use super::params::ContactLaw;
use super::vec3::{add, cross, dot, scale, sub, V3};

/// Geometry of one contact.
#[derive(Debug, Clone, Copy)]
pub struct Geometry {
    /// Unit normal from the other body towards grain i.
    pub n: V3,
    /// Overlap delta > 0 [m].
    pub delta: f64,
    /// Effective radius R* [m].
    pub r_eff: f64,
    /// Effective mass m* [kg].
    pub m_eff: f64,
}

/// Force of one contact on grain i: total force and the tangential part (for torques).
#[derive(Debug, Clone, Copy, Default)]
pub struct ContactForce {
    pub force: V3,
    pub tangential: V3,
}

/// Relative tangential velocity at the contact: v_t = v_r - (v_r.n) n + n x w_r, with
/// v_r = v_i - v_j and w_r = R_i w_i + R_j w_j (LAMMPS's full-radius convention).
/// Also returns v_r.n.
#[inline(always)]
pub fn relative_velocity(n: V3, vr: V3, wr: V3) -> (V3, f64) {
    let vnn = dot(vr, n);
    let vt = sub(vr, scale(n, vnn));
    (add(vt, cross(n, wr)), vnn)
}

/// Evaluate one contact (see the module doc). `xi` is its tangential history.
#[inline(always)]
pub fn evaluate(
    law: &ContactLaw,
    g: &Geometry,
    vr: V3,
    wr: V3,
    xi: &mut V3,
    dt: f64,
    update: bool,
) -> ContactForce {
    let a = normal::contact_radius(g.r_eff, g.delta);
    let (kn, fne) = normal::hertz(law.e_star, a, g.delta);
    let eta_n = law.damping.eta_n(g.m_eff, law.e_star, a, kn);
    let (vtr, vnn) = relative_velocity(g.n, vr, wr);
    let fn_tot = fne - eta_n * vnn;
    let fs_crit = law.friction * fn_tot.abs();
    let kt = law.kt_coeff * a;
    let ft = tangential::mindlin(xi, g.n, vtr, kt, eta_n, fs_crit, dt, update);
    ContactForce {
        force: add(scale(g.n, fn_tot), ft),
        tangential: ft,
    }
}

/// Torque on a body whose centre is at distance `lever` from the contact point along -n,
/// from the tangential force `ft` acting on it: -lever (n x F_t).
#[inline(always)]
pub fn torque(n: V3, ft: V3, lever: f64) -> V3 {
    scale(cross(n, ft), -lever)
}

//! The blade: a rigid rectangular plate centred on the z axis that only rotates about z
//! (angle theta, angular velocity w, moment of inertia I). Grains touch it as a box: the
//! contact point is the point of the box closest to the grain centre, the normal points from
//! it to the centre, and the contact law is the wall's (rigid, m* = m_i, R* = R_i). The blade
//! velocity at the contact point q is w z x q (plus the wall velocity in the lab frame); the
//! reaction on the blade gives the torque tau_z = sum (q x (-F))_z, and the grain's torque lever
//! is |x - q| = R - delta, so grains and blade exchange L_z exactly; integrated with the same
//! velocity-Verlet half kicks as the grains.

use super::params::BladeParams;
use super::vec3::V3;

/// Dynamic state of the blade.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BladeState {
    pub theta: f64,
    pub omega: f64,
    pub torque: f64,
}

/// Closest point of the blade (at angle `theta`, lower edge at `bottom + z_off`) to p, unit
/// normal from it towards p and the overlap r - |p - q|, when positive. A centre inside the
/// plate returns an overlap above r (caught by the guards).
#[inline(always)]
pub fn hit(b: &BladeParams, theta: f64, z_off: f64, p: V3, r: f64) -> Option<(V3, V3, f64)> {
    let zc = b.bottom + z_off + 0.5 * b.height;
    if (p[2] - zc).abs() > 0.5 * b.height + r {
        return None;
    }
    let (s, c) = theta.sin_cos();
    // body frame: rotate by -theta
    let bx = c * p[0] + s * p[1];
    let by = -s * p[0] + c * p[1];
    let bz = p[2] - zc;
    let h = [0.5 * b.length, 0.5 * b.thickness, 0.5 * b.height];
    let q = [
        bx.clamp(-h[0], h[0]),
        by.clamp(-h[1], h[1]),
        bz.clamp(-h[2], h[2]),
    ];
    let d = [bx - q[0], by - q[1], bz - q[2]];
    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if dist >= r {
        return None;
    }
    // back to the lab orientation
    let rot = |v: [f64; 3]| [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]];
    let q_lab = {
        let t = rot(q);
        [t[0], t[1], t[2] + zc]
    };
    if dist == 0.0 {
        return Some((q_lab, [0.0, 0.0, 1.0], 2.0 * r));
    }
    let n = rot([d[0] / dist, d[1] / dist, d[2] / dist]);
    Some((q_lab, n, r - dist))
}

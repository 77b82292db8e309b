//! The blade: a rigid plate centred on the z axis that only rotates about z (angle theta,
//! angular velocity w, moment of inertia I), integrated with the same velocity-Verlet half
//! kicks as the grains. Its body is the decks' row of fused spheres ([`SphereRow`], the
//! engine's blade since DEM 0.2.2), touched with the pair contact law, or a box
//! ([`hit`], the model up to 0.2.1, a diagnostic): the contact point is the point of the box
//! closest to the grain centre, the normal points from it to the centre, and the contact law
//! is the wall's (rigid, m* = m_i, R* = R_i). Either way the blade velocity at the contact
//! point q is w z x q (plus the wall velocity in the lab frame) and the reaction on the blade
//! gives the torque tau_z = sum (q x (-F))_z at the contact point, so grains and blade
//! exchange L_z exactly.

use super::params::{BladeBody, BladeParams};
use super::vec3::V3;

/// Dynamic state of the blade.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BladeState {
    pub theta: f64,
    pub omega: f64,
    pub torque: f64,
}

/// Whether a grain of radius r at p may touch the box ([`hit`]'s first test: within r of its
/// height).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // exactly the negation: a NaN position may touch
pub fn may_touch_box(b: &BladeParams, z_off: f64, p: V3, r: f64) -> bool {
    !((p[2] - b.mid_height(z_off)).abs() > 0.5 * b.height + r)
}

/// Closest point of the blade (at angle theta, `(s, c)` = (sin theta, cos theta), computed once
/// per pass; lower edge at `bottom + z_off`) to p, unit normal from it towards p and the
/// overlap r - |p - q|, when positive. A centre inside the plate returns an overlap above r
/// (caught by the guards).
#[inline(always)]
pub fn hit(
    b: &BladeParams,
    (s, c): (f64, f64),
    z_off: f64,
    p: V3,
    r: f64,
) -> Option<(V3, V3, f64)> {
    if !may_touch_box(b, z_off, p, r) {
        return None;
    }
    let zc = b.mid_height(z_off);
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

/// The blade as the LAMMPS and LIGGGHTS decks build it (`deck::lammps::BladeGeom`): a plate of
/// fused spheres of radius a = thickness / 2 in the blade's x-z plane (y = 0 in its body
/// frame), nx x nz of them, spaced at most a apart and symmetric about the axis and the blade's
/// mid-height: x_k = -X/2 + X k/(nx - 1) with X = length - thickness and nx = ceil(X/a) + 1
/// (one sphere at x = 0 when X = 0), and the same in z with the height. The body's mass is
/// M = n I / sum_k (x_k^2 + (2/5) a^2), the sphere density that gives the moment of inertia
/// I about z (LAMMPS's `fix rigid` sums it from the spheres; its pair style then takes
/// m* = m_i M / (m_i + M) for a grain-sphere contact).
///
/// A grain touches each sphere as another grain would: the pair contact law with
/// R* = R_i a / (R_i + a), lever R_i - delta/2 on the grain and the torque about the axis
/// (c x (-F))_z on the blade at the contact point c, so L_z is exchanged exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereRow {
    /// Sphere radius a [m].
    pub radius: f64,
    /// Spheres along the length and the height.
    pub nx: usize,
    pub nz: usize,
    /// Span between the first and the last centre along the length (X) and the height [m].
    pub span_x: f64,
    pub span_z: f64,
    /// Mass of the whole body M [kg].
    pub mass: f64,
}

/// Largest number of the blade's spheres one grain may touch at once: the contact history
/// slots per grain (a grain on the plate touches at most four below the guards' overlap
/// limit: the spheres are a radius apart); a grain touching more trips the overlap guard.
pub const SPHERE_SLOTS: usize = 8;

impl SphereRow {
    /// The fused plate of a blade `length` x `thickness` x `height` with moment of inertia
    /// `inertia` about z (the rule of the type doc).
    pub fn fused(length: f64, thickness: f64, height: f64, inertia: f64) -> Self {
        let a = 0.5 * thickness;
        let count = |span: f64| {
            let inner = (span - thickness).max(0.0);
            ((inner / a).ceil() as usize + 1, inner)
        };
        let (nx, span_x) = count(length);
        let (nz, span_z) = count(height);
        let mut row = Self {
            radius: a,
            nx,
            nz,
            span_x,
            span_z,
            mass: 0.0,
        };
        let lever: f64 = row.centres().iter().map(|(x, _)| x * x + 0.4 * a * a).sum();
        row.mass = inertia * (nx * nz) as f64 / lever;
        row
    }

    /// Centre k of `n` spread over `span` about 0.
    #[inline(always)]
    fn at(n: usize, span: f64, k: usize) -> f64 {
        if n == 1 {
            0.0
        } else {
            -0.5 * span + span * k as f64 / (n - 1) as f64
        }
    }

    /// The centres (x, z - mid-height) in the body frame, z-major (the decks' order).
    pub fn centres(&self) -> Vec<(f64, f64)> {
        let mut v = Vec::with_capacity(self.nx * self.nz);
        for l in 0..self.nz {
            for k in 0..self.nx {
                v.push((
                    Self::at(self.nx, self.span_x, k),
                    Self::at(self.nz, self.span_z, l),
                ));
            }
        }
        v
    }

    /// Indices k whose centre coordinate (n of them over `span`) may lie within `reach` of
    /// `u`, one more on each side than the bound so that rounding never drops a touching one.
    #[inline(always)]
    fn near(n: usize, span: f64, u: f64, reach: f64) -> std::ops::Range<usize> {
        if n == 1 {
            return 0..1;
        }
        let h = span / (n - 1) as f64;
        let lo = ((u - reach + 0.5 * span) / h).floor() - 1.0;
        let hi = ((u + reach + 0.5 * span) / h).ceil() + 1.0;
        let clamp = |k: f64| k.clamp(0.0, (n - 1) as f64) as usize;
        if hi < 0.0 || lo > (n - 1) as f64 {
            return 0..0;
        }
        clamp(lo)..clamp(hi) + 1
    }

    /// Whether a grain of radius r at p may touch a sphere ([`SphereRow::touching`]'s bounding
    /// box test: within a + r of the plate's middle plane, of its length and of its height).
    #[inline(always)]
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // exactly the negation: a NaN position may touch
    pub fn may_touch(&self, (s, c): (f64, f64), z_mid: f64, p: V3, r: f64) -> bool {
        let reach = self.radius + r;
        if (p[2] - z_mid).abs() > 0.5 * self.span_z + reach {
            return false;
        }
        let bx = c * p[0] + s * p[1];
        let by = -s * p[0] + c * p[1];
        !(by.abs() >= reach || bx.abs() > 0.5 * self.span_x + reach)
    }

    /// Every sphere that a grain of radius r at p touches, blade at angle theta (`(s, c)` =
    /// (sin theta, cos theta), computed once per pass), mid-height `z_mid`: `f(id, centre, n,
    /// delta)` with id = 1 + its index (z-major), its centre in the lab, the unit normal from
    /// it towards p and the overlap a + r - |p - centre| > 0 (a centre on a sphere's centre
    /// gives n = z and overlap 2r, caught by the guards).
    #[inline(always)]
    pub fn touching(
        &self,
        (s, c): (f64, f64),
        z_mid: f64,
        p: V3,
        r: f64,
        mut f: impl FnMut(u16, V3, V3, f64),
    ) {
        if !self.may_touch((s, c), z_mid, p, r) {
            return;
        }
        let reach = self.radius + r;
        let bz = p[2] - z_mid;
        let bx = c * p[0] + s * p[1];
        for l in Self::near(self.nz, self.span_z, bz, reach) {
            let zl = z_mid + Self::at(self.nz, self.span_z, l);
            for k in Self::near(self.nx, self.span_x, bx, reach) {
                let xk = Self::at(self.nx, self.span_x, k);
                let centre = [c * xk, s * xk, zl];
                let d = [p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]];
                let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                if d2 >= reach * reach {
                    continue;
                }
                let id = (1 + l * self.nx + k) as u16;
                let dist = d2.sqrt();
                if dist == 0.0 {
                    f(id, centre, [0.0, 0.0, 1.0], 2.0 * r);
                } else {
                    f(
                        id,
                        centre,
                        [d[0] / dist, d[1] / dist, d[2] / dist],
                        reach - dist,
                    );
                }
            }
        }
    }
}

/// Largest overlap of a grain of radius r at p with the blade (0 when it touches none), for
/// the guards' re-examination.
pub fn overlap(b: &BladeParams, theta: f64, z_off: f64, p: V3, r: f64) -> f64 {
    match b.body {
        BladeBody::Box => hit(b, theta.sin_cos(), z_off, p, r).map_or(0.0, |h| h.2),
        BladeBody::Spheres(row) => {
            let mut max: f64 = 0.0;
            row.touching(theta.sin_cos(), b.mid_height(z_off), p, r, |_, _, _, d| {
                max = max.max(d)
            });
            max
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper workflow's blade (6 x 0.8 x 1.5 cm, I = 3.7e-7 kg m^2): 14 x 3 spheres of
    /// radius 4 mm, the moment of inertia of their centres recovered from the mass.
    #[test]
    fn the_fused_plate_of_the_paper_blade() {
        let row = SphereRow::fused(0.06, 0.008, 0.015, 3.7e-7);
        assert_eq!((row.nx, row.nz), (14, 3));
        let c = row.centres();
        assert_eq!(c.len(), 42);
        assert!((c[0].0 + 0.026).abs() < 1e-15 && (c[13].0 - 0.026).abs() < 1e-15);
        assert!((c[0].1 + 0.0035).abs() < 1e-15 && (c[41].1 - 0.0035).abs() < 1e-15);
        let ms = row.mass / 42.0;
        let i: f64 = c.iter().map(|(x, _)| ms * (x * x + 0.4 * 16e-6)).sum();
        assert!((i / 3.7e-7 - 1.0).abs() < 1e-12, "I = {i}");
        // x: 3640 mm^2 per row, three rows, plus 42 (2/5) a^2
        let expect = 3.7e-7 * 42.0 / (3.0 * 3640e-6 + 42.0 * 0.4 * 16e-6);
        assert!((row.mass / expect - 1.0).abs() < 1e-12);
    }

    /// `touching` finds exactly the spheres a brute-force scan finds, with the same overlaps,
    /// at random positions and angles around the plate.
    #[test]
    fn touching_finds_what_a_full_scan_finds() {
        let row = SphereRow::fused(0.06, 0.008, 0.015, 3.7e-7);
        let z_mid = 0.02;
        let mut seed = 12345u64;
        let mut u = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let r = 0.002;
        let mut touched = 0;
        for _ in 0..20000 {
            let theta = 7.0 * u() - 3.5;
            let p = [
                0.08 * u() - 0.04,
                0.03 * u() - 0.015,
                z_mid + 0.03 * u() - 0.015,
            ];
            let mut fast = vec![];
            row.touching(theta.sin_cos(), z_mid, p, r, |id, _, _, d| {
                fast.push((id, d))
            });
            let (s, c) = theta.sin_cos();
            let mut slow = vec![];
            for (j, (x, z)) in row.centres().iter().enumerate() {
                let q = [c * x, s * x, z_mid + z];
                let dist =
                    ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                if dist < row.radius + r {
                    slow.push((j as u16 + 1, row.radius + r - dist));
                }
            }
            assert_eq!(fast.len(), slow.len(), "at {p:?}, theta {theta}");
            for (a, b) in fast.iter().zip(&slow) {
                assert_eq!(a.0, b.0);
                assert!((a.1 - b.1).abs() < 1e-15);
            }
            // below the guards' overlap limit (a tenth of the diameter) a grain touches at
            // most four spheres
            if fast.iter().all(|h| h.1 < 0.2 * r) {
                assert!(fast.len() <= 4, "{} spheres at {p:?}", fast.len());
            }
            touched += fast.len();
        }
        assert!(touched > 1000, "the sample must touch the plate: {touched}");
    }
}

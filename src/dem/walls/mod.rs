//! Walls as analytic surfaces, one file per surface: [`plane`] (flat floor, lid),
//! [`cylinder`] (side wall), [`cone`] (conical floor with its cap and ridge). The container is
//! a fixed list of faces; each face is one contact slot per grain with its own tangential
//! history. Positions are given in the container frame (lab z minus the wall displacement).
//! All walls are rigid, of infinite mass and locally flat: R* = R_i, m* = m_i ([`Face::r_eff`]
//! gives LAMMPS's curved R* as a diagnostic).

pub mod cone;
pub mod cylinder;
pub mod plane;

use super::params::{Container, Floor, WallCurvature};
use super::vec3::V3;

/// One face of the container.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Face {
    Plane(plane::Plane),
    Cylinder(cylinder::Cylinder),
    Cone(cone::Cone, cone::Part),
}

impl Face {
    /// Unit normal towards the grain and overlap, when the grain of radius r at p touches it.
    #[inline(always)]
    pub fn hit(&self, p: V3, r: f64) -> Option<(V3, f64)> {
        match self {
            Face::Plane(w) => w.hit(p, r),
            Face::Cylinder(w) => w.hit(p, r),
            Face::Cone(w, part) => w.hit(*part, p, r),
        }
    }

    /// R* of a contact of a grain of radius `r` at `p` with this face (normal `n`, overlap
    /// `delta`) under `curvature` ([`WallCurvature`]): `r` when flat; LAMMPS's
    /// R* = r c/(r + c) with c = -2 R_c (cylinder), -2 rho (the cone's slope, rho the distance
    /// of the contact point p - (r - delta) n from the axis; its ridge, rho = r_cap), 0 (planes,
    /// the cone's cap: R* = r).
    #[inline(always)]
    pub fn r_eff(&self, curvature: WallCurvature, p: V3, n: V3, delta: f64, r: f64) -> f64 {
        if curvature == WallCurvature::Flat {
            return r;
        }
        let axis_radius = match self {
            Face::Plane(_) | Face::Cone(_, cone::Part::Cap) => return r,
            Face::Cylinder(c) => c.radius,
            Face::Cone(c, cone::Part::Ridge) => c.cap,
            Face::Cone(_, cone::Part::Slope) => {
                let d = r - delta;
                (p[0] - d * n[0]).hypot(p[1] - d * n[1])
            }
        };
        if 2.0 * axis_radius <= r {
            return r;
        }
        let c = -2.0 * axis_radius;
        r * c / (r + c)
    }
}

/// Most faces a container has (cap, slope, ridge, side, lid).
pub const MAX_FACES: usize = 5;

/// The faces of a container, in a fixed order (floor faces, side, lid).
pub fn faces(c: &Container) -> Vec<Face> {
    let mut f = Vec::new();
    if c.has_floor {
        match c.floor {
            Floor::Flat => f.push(Face::Plane(plane::Plane { z0: 0.0, up: true })),
            Floor::Up { h, cap } | Floor::Down { h, cap } => {
                let up = matches!(c.floor, Floor::Up { .. });
                let cone = cone::Cone::new(h, cap, c.radius, up);
                f.push(Face::Cone(cone, cone::Part::Cap));
                f.push(Face::Cone(cone, cone::Part::Slope));
                if up {
                    f.push(Face::Cone(cone, cone::Part::Ridge));
                }
            }
        }
    }
    if c.side_and_lid {
        f.push(Face::Cylinder(cylinder::Cylinder { radius: c.radius }));
        f.push(Face::Plane(plane::Plane {
            z0: c.height,
            up: false,
        }));
    }
    f
}

/// The region no face reaches into: z_lo < z < z_hi and rho < rho_max (container frame), from
/// a flat floor z0, the lid and the side wall, and above a cone floor: over its top, or, for
/// a raised centre, above its slope line. A centre at least `reach` inside it is farther than
/// `reach` from every face, so its [`near_mask`] is 0: the mask update's fast path for the
/// grains of the bed's interior.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interior {
    z_lo: f64,
    z_hi: f64,
    rho_max: f64,
    /// The cone floor's highest point (-inf without a cone).
    cone_top: f64,
    /// A raised cone, the same for all its faces: below its top a centre may also be inside
    /// above its slope ([`Cone::above`]).
    cone: Option<cone::Cone>,
}

impl Interior {
    pub fn of(faces: &[Face]) -> Self {
        let mut b = Self {
            z_lo: f64::NEG_INFINITY,
            z_hi: f64::INFINITY,
            rho_max: f64::INFINITY,
            cone_top: f64::NEG_INFINITY,
            cone: None,
        };
        let mut cones = faces.iter().filter_map(|f| match f {
            Face::Cone(c, _) => Some(*c),
            _ => None,
        });
        if let Some(first) = cones.next() {
            if first.up && cones.all(|c| c == first) {
                b.cone = Some(first);
            }
        }
        for f in faces {
            match f {
                Face::Plane(p) if p.up => b.z_lo = b.z_lo.max(p.z0),
                Face::Plane(p) => b.z_hi = b.z_hi.min(p.z0),
                Face::Cylinder(c) => b.rho_max = b.rho_max.min(c.radius),
                Face::Cone(c, _) => b.cone_top = b.cone_top.max(c.top()),
            }
        }
        b
    }

    /// Whether a centre at p is more than `reach` inside (then no face is within `reach`).
    #[inline]
    pub fn contains(&self, p: V3, reach: f64) -> bool {
        let rho_in = self.rho_max - reach;
        p[2] > self.z_lo + reach
            && p[2] < self.z_hi - reach
            && rho_in > 0.0
            && p[0] * p[0] + p[1] * p[1] < rho_in * rho_in
            && (p[2] > self.cone_top + reach || self.cone.is_some_and(|c| c.above(p, reach)))
    }
}

/// Faces that a grain of radius `r` centred at `p` (container frame) can touch after it and
/// the walls have moved relative to each other by at most `margin`: bit k is set when face k
/// may be within r + margin of the centre. Planes and the cylinder use their exact distance
/// (`hit` with the radius r + margin); the cone parts use [`cone::Cone::near`], because their
/// `hit` also depends on where the centre projects.
pub fn near_mask(faces: &[Face], p: V3, r: f64, margin: f64) -> u8 {
    let reach = r + margin;
    let mut mask = 0u8;
    for (k, face) in faces.iter().enumerate() {
        let near = match face {
            Face::Cone(c, part) => c.near(*part, p, r, reach),
            _ => face.hit(p, reach).is_some(),
        };
        if near {
            mask |= 1 << k;
        }
    }
    mask
}

/// [`near_mask`] with the interior's fast path: 0 for a centre more than r + margin inside
/// [`Interior`] `inside` (of the same faces).
#[inline]
pub fn mask_of(faces: &[Face], inside: &Interior, p: V3, r: f64, margin: f64) -> u8 {
    if inside.contains(p, r + margin) {
        0
    } else {
        near_mask(faces, p, r, margin)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    type Rng64 = rand_xoshiro::Xoshiro256PlusPlus;

    /// The faces and the interior of a container of radius 45 mm with side wall and lid.
    fn walls_of(floor: Floor, height: f64) -> (Vec<Face>, Interior) {
        let f = faces(&Container {
            radius: 0.045,
            height,
            floor,
            side_and_lid: true,
            has_floor: true,
        });
        let inside = Interior::of(&f);
        (f, inside)
    }

    /// A raised and a sunk cone floor, 6 mm high with a 3 mm cap.
    const CONES: [Floor; 2] = [
        Floor::Up {
            h: 0.006,
            cap: 0.003,
        },
        Floor::Down {
            h: 0.006,
            cap: 0.003,
        },
    ];

    /// A centre at height z, uniform in angle and in distance from the axis up to `rho_max`.
    fn centre(rng: &mut Rng64, rho_max: f64, z: f64) -> V3 {
        let (rho, phi): (f64, f64) = (
            rng.random_range(0.0..rho_max),
            rng.random_range(0.0..std::f64::consts::TAU),
        );
        [rho * phi.cos(), rho * phi.sin(), z]
    }

    /// No false negative: whenever a grain displaced by at most the margin touches a face, the
    /// mask at its old position has that face (sampled densely around the cap, ridge and
    /// valley of both cone orientations, and the side wall).
    #[test]
    fn near_mask_covers_every_reachable_contact() {
        let mut rng = Rng64::seed_from_u64(3);
        let (r, margin) = (0.002, 0.0007);
        for floor in CONES {
            let (f, inside) = walls_of(floor, 0.2);
            let (mut hits, mut culled, mut interior) = (0, 0, 0);
            for s in 0..400_000 {
                // half the samples near the axis (cap, ridge), half anywhere up to the side
                let rho_max = if s % 2 == 0 { 0.008 } else { 0.045 };
                let (rho, phi): (f64, f64) = (
                    rng.random_range(0.0..rho_max),
                    rng.random_range(0.0..std::f64::consts::TAU),
                );
                let p = [
                    rho * phi.cos(),
                    rho * phi.sin(),
                    rng.random_range(-0.002..0.012),
                ];
                let m = near_mask(&f, p, r, margin);
                if inside.contains(p, r + margin) {
                    assert_eq!(m, 0, "{p:?} is inside but near a face");
                    interior += 1;
                }
                let dir: V3 = [
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                ];
                let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
                let u = margin * rng.random_range(0.0..1.0f64).sqrt() / len;
                let q = [p[0] + u * dir[0], p[1] + u * dir[1], p[2] + u * dir[2]];
                for (k, face) in f.iter().enumerate() {
                    if face.hit(q, r).is_some() {
                        hits += 1;
                        assert!(m & (1 << k) != 0, "{face:?}: hit at {q:?}, not near {p:?}");
                    } else if m & (1 << k) == 0 {
                        culled += 1;
                    }
                }
            }
            assert!(
                hits > 1000 && culled > 100_000 && interior > 10_000,
                "{hits} hits, {culled} culled, {interior} inside"
            );
        }
    }

    /// The interior's fast path never hides a face: over the whole container (a flat floor
    /// and a cone, up to the lid and the side wall), every centre it calls inside has a zero
    /// mask; and it is a fast path: most centres of the container are inside, over a raised
    /// cone also many below its top (above its slope).
    #[test]
    fn the_interior_holds_no_face_within_reach() {
        let mut rng = Rng64::seed_from_u64(4);
        let (r, margin) = (0.002, 0.0004);
        for floor in [
            Floor::Flat,
            Floor::Up {
                h: 0.006,
                cap: 0.003,
            },
        ] {
            let (f, inside) = walls_of(floor, 0.05);
            let (mut n_in, mut n_out, mut n_low) = (0, 0, 0);
            for k in 0..300_000 {
                // a third of the samples over the cap and its edge, just above the floor
                let (rho_max, z) = if k % 3 == 0 {
                    (0.008, rng.random_range(0.004..0.012))
                } else {
                    (0.045, rng.random_range(0.0..0.05))
                };
                let p = centre(&mut rng, rho_max, z);
                let m = near_mask(&f, p, r, margin);
                if inside.contains(p, r + margin) {
                    assert_eq!(m, 0, "{floor:?}: {p:?} is inside but near a face");
                    n_in += 1;
                    // below the reach of the cone's top: inside by the slope
                    n_low += usize::from(p[2] < 0.006 + r + margin);
                } else if m != 0 {
                    n_out += 1;
                }
            }
            assert!(
                n_in > 100_000 && n_out > 10_000,
                "{n_in} inside, {n_out} near"
            );
            if matches!(floor, Floor::Up { .. }) {
                assert!(n_low > 5_000, "{n_low} inside below the cone's top");
            }
        }
    }

    /// The outer prefilter of the wall masks (`Simulation::update_wall_mask`): a centre q
    /// within s of p has no face within r + margin when p has none within r + margin + s
    /// ([`mask_of`], interior fast path included), and every face q has within r + margin is
    /// one p has within r + margin + s (the bounds are 1-Lipschitz); sampled over the whole
    /// container of both cone orientations, with displacements up to s.
    #[test]
    fn an_outer_mask_covers_the_masks_of_every_centre_within_its_extra_margin() {
        let mut rng = Rng64::seed_from_u64(5);
        let (r, margin, s) = (0.002, 0.00012, 0.0004);
        for floor in CONES.into_iter().chain([Floor::Flat]) {
            let (f, inside) = walls_of(floor, 0.05);
            let (mut skipped, mut near) = (0, 0);
            for k in 0..300_000 {
                let (rho_max, z) = if k % 3 == 0 {
                    (0.008, rng.random_range(-0.002..0.014))
                } else {
                    (0.045, rng.random_range(-0.002..0.052))
                };
                let p = centre(&mut rng, rho_max, z);
                let dir: V3 = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                let len = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
                let u = s * rng.random_range(0.0..1.0f64).cbrt() / len;
                let q = [p[0] + u * dir[0], p[1] + u * dir[1], p[2] + u * dir[2]];
                let outer = mask_of(&f, &inside, p, r, margin + s);
                let m = mask_of(&f, &inside, q, r, margin);
                assert_eq!(
                    m & !outer,
                    0,
                    "{floor:?}: {q:?} near {m:b}, {p:?} only {outer:b}"
                );
                skipped += usize::from(outer == 0);
                near += usize::from(m != 0);
            }
            assert!(
                skipped > 100_000 && near > 10_000,
                "{skipped} skipped, {near} near"
            );
        }
    }
}

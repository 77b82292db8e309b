//! Walls as analytic surfaces, one file per surface: [`plane`] (flat floor, lid),
//! [`cylinder`] (side wall), [`cone`] (conical floor with its cap and ridge). The container is
//! a fixed list of faces; each face is one contact slot per grain with its own tangential
//! history. Positions are given in the container frame (lab z minus the wall displacement).
//! All walls are rigid, of infinite mass and locally flat: R* = R_i, m* = m_i.

pub mod cone;
pub mod cylinder;
pub mod plane;

use super::params::{Container, Floor};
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

/// Faces that a grain of radius `r` centred at `p` (container frame) can touch after it and
/// the walls have moved relative to each other by at most `margin`: bit k is set when face k
/// is within r + margin of the centre (its `hit` with the radius r + margin). Every face's
/// `hit` measures the exact distance to it, which changes by at most the relative
/// displacement, except that the cone's cap, slope and ridge split the floor by where the
/// centre projects; they are therefore flagged together when any of them is near.
pub fn near_mask(faces: &[Face], p: V3, r: f64, margin: f64) -> u8 {
    let reach = r + margin;
    let mut mask = 0u8;
    let mut cone = 0u8;
    let mut cone_near = false;
    for (k, face) in faces.iter().enumerate() {
        let near = face.hit(p, reach).is_some();
        if matches!(face, Face::Cone(..)) {
            cone |= 1 << k;
            cone_near |= near;
        } else if near {
            mask |= 1 << k;
        }
    }
    if cone_near {
        mask |= cone;
    }
    mask
}

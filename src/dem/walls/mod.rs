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

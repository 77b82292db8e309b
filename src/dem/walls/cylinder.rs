//! Inside of the vertical cylinder r = R about the z axis (the side wall).

use crate::dem::vec3::V3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    pub radius: f64,
}

impl Cylinder {
    /// Normal -(x, y, 0)/rho towards the grain and overlap delta = r - (R - rho), when > 0.
    /// The wall is treated as locally flat (R* = grain radius; the curvature correction of a
    /// 45 mm cylinder on a 2 mm grain is below 5 % of R* and is neglected, as for all walls).
    #[inline(always)]
    pub fn hit(&self, p: V3, r: f64) -> Option<(V3, f64)> {
        let rho2 = p[0] * p[0] + p[1] * p[1];
        let lim = self.radius - r;
        if lim > 0.0 && rho2 <= lim * lim {
            return None;
        }
        let rho = rho2.sqrt();
        let d = self.radius - rho;
        if d >= r || rho == 0.0 {
            return None;
        }
        Some(([-p[0] / rho, -p[1] / rho, 0.0], r - d))
    }
}

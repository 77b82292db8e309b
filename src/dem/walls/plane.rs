//! Horizontal plane wall z = z0 facing up (floor) or down (lid).

use crate::dem::vec3::V3;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    pub z0: f64,
    /// true: the grains are above the plane (floor); false: below (lid).
    pub up: bool,
}

impl Plane {
    /// Unit normal towards the grain and overlap delta = r - distance, when delta > 0.
    #[inline(always)]
    pub fn hit(&self, p: V3, r: f64) -> Option<(V3, f64)> {
        let (d, n) = if self.up {
            (p[2] - self.z0, [0.0, 0.0, 1.0])
        } else {
            (self.z0 - p[2], [0.0, 0.0, -1.0])
        };
        (d < r).then_some((n, r - d))
    }
}

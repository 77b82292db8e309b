//! Conical floor truncated by a flat cap, as surfaces of revolution about z. In the meridian
//! half-plane (rho, z) the floor is the cap segment and the slope line; a grain touches a face
//! when its centre projects onto it, and (raised centre only) the convex ridge circle where the
//! two meet when it projects onto neither. In the funnel the cap and slope meet in a concave
//! valley, where a grain may touch both faces at once (two contacts).
//!
//! Raised centre (`up`): cap z = h for rho <= r_cap, slope z = h - s (rho - r_cap), s = h/R.
//! Funnel (`down`): cap z = 0 for rho <= r_cap, slope z = s (rho - r_cap).
//! The slope extends beyond the side wall, so its outer rim never matters.

use crate::dem::vec3::V3;

/// Which part of the cone floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    Cap,
    Slope,
    /// The ridge circle rho = r_cap, z = h (raised centre only).
    Ridge,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cone {
    /// Apex height h above the rim (up) or depth below it (down) [m].
    pub h: f64,
    /// Cap radius [m].
    pub cap: f64,
    /// Container radius R [m] (sets the slope s = h/R).
    pub radius: f64,
    pub up: bool,
    /// Slope s = h/R and c = 1/sqrt(1 + s^2).
    s: f64,
    c: f64,
    /// Highest floor point inside the cylinder.
    top: f64,
}

impl Cone {
    pub fn new(h: f64, cap: f64, radius: f64, up: bool) -> Self {
        let s = h / radius;
        let top = if up { h } else { s * (radius - cap) };
        Self {
            h,
            cap,
            radius,
            up,
            s,
            c: 1.0 / (1.0 + s * s).sqrt(),
            top,
        }
    }

    /// Normal towards the grain and overlap of `part`, when the grain touches it.
    #[inline(always)]
    pub fn hit(&self, part: Part, p: V3, r: f64) -> Option<(V3, f64)> {
        if p[2] >= self.top + r {
            return None;
        }
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let (ex, ey) = if rho > 0.0 {
            (p[0] / rho, p[1] / rho)
        } else {
            (1.0, 0.0)
        };
        let (s, c) = (self.s, self.c);
        let zc = if self.up { self.h } else { 0.0 };
        let meridian =
            |nr: f64, nz: f64, d: f64| (d < r).then_some(([nr * ex, nr * ey, nz], r - d));
        match part {
            Part::Cap => {
                if rho > self.cap {
                    return None;
                }
                meridian(0.0, 1.0, p[2] - zc)
            }
            Part::Slope => {
                // slope normal in the meridian plane (n_rho, n_z), pointing into the container
                let nr = if self.up { s * c } else { -s * c };
                let d = (rho - self.cap) * nr + (p[2] - zc) * c;
                let foot = rho - d * nr;
                if foot < self.cap {
                    return None;
                }
                meridian(nr, c, d)
            }
            Part::Ridge => {
                if !self.up || rho <= self.cap {
                    return None;
                }
                let nr = s * c;
                let d_slope = (rho - self.cap) * nr + (p[2] - zc) * c;
                if rho - d_slope * nr >= self.cap {
                    return None;
                }
                let (dr, dz) = (rho - self.cap, p[2] - zc);
                let d = dr.hypot(dz);
                if d >= r || d == 0.0 {
                    return None;
                }
                Some(([dr / d * ex, dr / d * ey, dz / d], r - d))
            }
        }
    }

    /// Whether `part` can touch a grain of radius r whose centre is within distance
    /// `reach - r` of p (`reach` = r + the largest relative displacement): a lower bound of
    /// the distance to the part, less than reach. Each bound is 1-Lipschitz in the centre
    /// (distances in the meridian half-plane (rho, z), which is 1-Lipschitz in space):
    /// cap: rho <= cap + margin and z - z_c < reach; slope: distance to its whole line;
    /// ridge: distance to the ridge circle.
    /// Highest floor point inside the cylinder [m].
    pub fn top(&self) -> f64 {
        self.top
    }

    /// A raised cone: whether a centre at p is farther than `reach` from all its parts, as
    /// [`Cone::near`] tests them, by its slope alone: the signed distance d from the slope
    /// line, extended over the cap, exceeds `reach` (by 1e-12 m, for round-off: the cap lies
    /// under the extended line and the ridge on it, so their distances exceed d), and a centre
    /// over the cap or within `reach` of its edge (rho <= r_cap + reach) is `reach` above it.
    #[inline]
    pub fn above(&self, p: V3, reach: f64) -> bool {
        if !self.up {
            return false;
        }
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let (s, c) = (self.s, self.c);
        let d = (rho - self.cap) * (s * c) + (p[2] - self.h) * c;
        d > reach + 1e-12 && (rho > self.cap + reach || p[2] - self.h >= reach)
    }

    pub fn near(&self, part: Part, p: V3, r: f64, reach: f64) -> bool {
        if p[2] >= self.top + reach {
            return false;
        }
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let (s, c) = (self.s, self.c);
        let zc = if self.up { self.h } else { 0.0 };
        match part {
            Part::Cap => rho <= self.cap + (reach - r) && p[2] - zc < reach,
            Part::Slope => {
                let nr = if self.up { s * c } else { -s * c };
                (rho - self.cap) * nr + (p[2] - zc) * c < reach
            }
            Part::Ridge => self.up && (rho - self.cap).hypot(p[2] - zc) < reach,
        }
    }
}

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
        let c = self.c;
        let zc = self.z_cap();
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
                let (nr, d) = self.slope(rho, p[2]);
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
                let (nr, d_slope) = self.slope(rho, p[2]);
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
    pub fn near(&self, part: Part, p: V3, r: f64, reach: f64) -> bool {
        if p[2] >= self.top + reach {
            return false;
        }
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let zc = self.z_cap();
        match part {
            Part::Cap => rho <= self.cap + (reach - r) && p[2] - zc < reach,
            Part::Slope => self.slope(rho, p[2]).1 < reach,
            Part::Ridge => self.up && (rho - self.cap).hypot(p[2] - zc) < reach,
        }
    }

    /// Highest floor point inside the cylinder [m].
    pub fn top(&self) -> f64 {
        self.top
    }

    /// A raised cone: whether a centre at p is farther than `reach` from all its parts, as
    /// [`Cone::near`] tests them, by its slope alone: the signed distance d from the slope
    /// line (`Cone::slope`, as in `near`), extended over the cap, exceeds `reach` (by 1e-12 m,
    /// for round-off: the cap lies under the extended line and the ridge on it, so their
    /// distances exceed d), and a centre over the cap or within `reach` of its edge
    /// (rho <= r_cap + reach) is `reach` above it.
    #[inline]
    pub fn above(&self, p: V3, reach: f64) -> bool {
        if !self.up {
            return false;
        }
        let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
        let d = self.slope(rho, p[2]).1;
        d > reach + 1e-12 && (rho > self.cap + reach || p[2] - self.z_cap() >= reach)
    }

    /// Height z_c of the cap's plane, where the slope line meets it: h for a raised cone, 0
    /// for a sunk one.
    #[inline(always)]
    fn z_cap(&self) -> f64 {
        if self.up {
            self.h
        } else {
            0.0
        }
    }

    /// The slope's normal in the meridian half-plane, its rho component n_rho (n_z = c),
    /// pointing into the container, and the signed distance of (rho, z) from the slope line,
    /// d = (rho - r_cap) n_rho + (z - z_c) c; one expression for `hit`, `near` and `above`,
    /// so that their tests agree to the bit.
    #[inline(always)]
    fn slope(&self, rho: f64, z: f64) -> (f64, f64) {
        let (s, c) = (self.s, self.c);
        let nr = if self.up { s * c } else { -s * c };
        let zc = self.z_cap();
        (nr, (rho - self.cap) * nr + (z - zc) * c)
    }
}

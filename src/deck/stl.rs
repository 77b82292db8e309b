//! Triangulated container walls for LIGGGHTS's `fix mesh/surface` (ASCII STL, metres).
//!
//! A circle of radius R is replaced by a regular polygon of `n` segments whose vertices lie on
//! the circle. The chord midpoints lie at R cos(pi/n), so the wall a grain meets is not
//! rotationally symmetric: its distance from the axis varies by
//! dR = R (1 - cos(pi/n)) ~ pi^2 R / (2 n^2) with period 2 pi / n ([`radial_sag`]). A grain
//! sliding along the side wall sees an n-fold corrugation; the normal of each flat facet is
//! radial only at the facet's centre line, so a wall impact is deflected off radial by up to
//! pi/n (the facet's angular half-width) and gives the grain a tangential impulse of up to
//! sin(pi/n) times the normal one, which can feed the collective rotation Omega (physics.md
//! section 2); tests/liggghts_mesh.rs measures this deflection in LIGGGHTS (largest |alpha|
//! 0.96, 0.67, 0.90 pi/n over ~10 impacts for n = 16, 64, 128). For R = 45 mm, n = 128 gives
//! dR = 13.6 um (0.34 % of a 4 mm grain), n = 64 gives 54 um. The cost of a mesh wall in
//! LIGGGHTS grows with the facet count (neighbour lists of facets per grain); PITFALLS: a
//! 256-segment floor aborted silently in LIGGGHTS 3.8.0 while 128 worked, so `MAX_SEGMENTS` is
//! 128. The side wall is cut into rings so that facets keep an aspect ratio of about
//! `RING_ASPECT` (long slivers are slow in LIGGGHTS's neighbour search and warn).

use crate::config::{Container, Orientation};
use anyhow::{bail, Result};
use std::f64::consts::PI;
use std::fmt::Write;

/// Largest accepted segment count (256 aborted silently in LIGGGHTS 3.8.0, PITFALLS).
pub const MAX_SEGMENTS: u32 = 128;
/// Fewest accepted segments.
pub const MIN_SEGMENTS: u32 = 8;
/// Default segment count.
pub const DEFAULT_SEGMENTS: u32 = 128;
/// Height / arc length of a side-wall facet pair.
pub const RING_ASPECT: f64 = 4.0;

/// A triangle mesh.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    pub facets: Vec<[[f64; 3]; 3]>,
}

/// Largest gap between the circle of radius `r` and its inscribed `n`-gon: r (1 - cos(pi/n)).
pub fn radial_sag(r: f64, n: u32) -> f64 {
    r * (1.0 - (PI / n as f64).cos())
}

fn polar(r: f64, k: u32, n: u32, z: f64) -> [f64; 3] {
    // k = n maps exactly onto k = 0 (closed ring without a round-off seam)
    let t = 2.0 * PI * (k % n) as f64 / n as f64;
    [r * t.cos(), r * t.sin(), z]
}

/// Floor height z_f(r) of the container at rest (config::Orientation).
pub fn floor_height(c: &Container, r: f64) -> f64 {
    let slope = c.cone_apex_height / c.radius;
    match c.orientation {
        Orientation::Up => c.cone_apex_height - slope * (r - c.cap_radius).max(0.0),
        Orientation::Down => slope * (r - c.cap_radius).max(0.0),
        Orientation::Flat => 0.0,
    }
}

impl Mesh {
    fn quad(&mut self, a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) {
        self.facets.push([a, b, c]);
        self.facets.push([a, c, d]);
    }

    /// Cylinder r = `radius` from z0 to z1, `n` segments, rings of height about
    /// `RING_ASPECT` arc lengths.
    pub fn cylinder(radius: f64, z0: f64, z1: f64, n: u32) -> Result<Self> {
        check_segments(n)?;
        if z1 <= z0 || radius <= 0.0 {
            bail!("cylinder mesh: empty (radius {radius:e} m, z {z0:e}..{z1:e} m)");
        }
        let arc = 2.0 * PI * radius / n as f64;
        let rings = ((z1 - z0) / (RING_ASPECT * arc)).ceil().max(1.0) as u32;
        let mut m = Mesh::default();
        for j in 0..rings {
            let za = z0 + (z1 - z0) * j as f64 / rings as f64;
            let zb = z0 + (z1 - z0) * (j + 1) as f64 / rings as f64;
            for k in 0..n {
                m.quad(
                    polar(radius, k, n, za),
                    polar(radius, k + 1, n, za),
                    polar(radius, k + 1, n, zb),
                    polar(radius, k, n, zb),
                );
            }
        }
        Ok(m)
    }

    /// Flat disc of radius `radius` at height z (a fan of `n` triangles).
    pub fn disc(radius: f64, z: f64, n: u32) -> Result<Self> {
        check_segments(n)?;
        let mut m = Mesh::default();
        for k in 0..n {
            m.facets.push([
                [0.0, 0.0, z],
                polar(radius, k, n, z),
                polar(radius, k + 1, n, z),
            ]);
        }
        Ok(m)
    }

    /// The floor of `c`: the cap (a fan) and the cone in radial bands of about `RING_ASPECT` arc
    /// lengths (the cone is ruled along radii, so the bands only bound the facets' aspect),
    /// every vertex exactly on z_f(r) ([`floor_height`]); a flat floor is one disc.
    pub fn floor(c: &Container, n: u32) -> Result<Self> {
        check_segments(n)?;
        if c.orientation == Orientation::Flat || c.cap_radius >= c.radius {
            return Self::disc(c.radius, floor_height(c, 0.0), n);
        }
        let mut m = Self::disc(c.cap_radius, floor_height(c, 0.0), n)?;
        let arc = 2.0 * PI * c.radius / n as f64;
        let bands = ((c.radius - c.cap_radius) / (RING_ASPECT * arc))
            .ceil()
            .max(1.0) as u32;
        for j in 0..bands {
            let ra = c.cap_radius + (c.radius - c.cap_radius) * j as f64 / bands as f64;
            let rb = c.cap_radius + (c.radius - c.cap_radius) * (j + 1) as f64 / bands as f64;
            let (za, zb) = (floor_height(c, ra), floor_height(c, rb));
            for k in 0..n {
                m.quad(
                    polar(ra, k, n, za),
                    polar(rb, k, n, zb),
                    polar(rb, k + 1, n, zb),
                    polar(ra, k + 1, n, za),
                );
            }
        }
        Ok(m)
    }

    /// Unit normal of facet `i` (right-hand rule on its vertex order).
    pub fn normal(&self, i: usize) -> [f64; 3] {
        let [a, b, c] = self.facets[i];
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if l > 0.0 {
            [n[0] / l, n[1] / l, n[2] / l]
        } else {
            [0.0; 3]
        }
    }

    /// ASCII STL text (`%e` shortest round-trip numbers).
    pub fn to_stl(&self, name: &str) -> String {
        let mut s = format!("solid {name}\n");
        for (i, f) in self.facets.iter().enumerate() {
            let n = self.normal(i);
            let _ = writeln!(
                s,
                " facet normal {:e} {:e} {:e}\n  outer loop",
                n[0], n[1], n[2]
            );
            for p in f {
                let _ = writeln!(s, "   vertex {:e} {:e} {:e}", p[0], p[1], p[2]);
            }
            s.push_str("  endloop\n endfacet\n");
        }
        let _ = writeln!(s, "endsolid {name}");
        s
    }
}

fn check_segments(n: u32) -> Result<()> {
    if !(MIN_SEGMENTS..=MAX_SEGMENTS).contains(&n) {
        bail!(
            "mesh resolution {n} segments is outside {MIN_SEGMENTS}..={MAX_SEGMENTS} (LIGGGHTS 3.8.0 aborted silently on a 256-segment floor)"
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sag_is_the_chord_midpoint_gap() {
        let m = Mesh::cylinder(0.045, 0.0, 0.01, 128).unwrap();
        let [a, b, _] = m.facets[0];
        let mid = [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0];
        let gap = 0.045 - (mid[0] * mid[0] + mid[1] * mid[1]).sqrt();
        assert!((gap - radial_sag(0.045, 128)).abs() < 1e-15, "{gap}");
        // pi^2 R / (2 n^2) to leading order
        let approx = PI * PI * 0.045 / (2.0 * 128.0f64.powi(2));
        assert!((radial_sag(0.045, 128) / approx - 1.0).abs() < 1e-4);
    }

    #[test]
    fn floor_vertices_lie_on_the_floor_and_cover_the_disc() {
        let c = Container {
            radius: 0.045,
            height: 0.1,
            cone_apex_height: 0.006,
            cap_radius: 0.003,
            orientation: Orientation::Up,
        };
        let m = Mesh::floor(&c, 64).unwrap();
        let mut area = 0.0;
        for (i, f) in m.facets.iter().enumerate() {
            for p in f {
                let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                assert!((p[2] - floor_height(&c, r)).abs() < 1e-15);
                assert!(r <= 0.045 * (1.0 + 1e-12));
            }
            // normals of the raised floor point up (into the container)
            assert!(m.normal(i)[2] > 0.0, "facet {i}");
            let [a, b, d] = *f;
            let u = [b[0] - a[0], b[1] - a[1]];
            let v = [d[0] - a[0], d[1] - a[1]];
            area += 0.5 * (u[0] * v[1] - u[1] * v[0]);
        }
        // projected area: the inscribed 64-gon, (n/2) R^2 sin(2 pi / n)
        let want = 32.0 * 0.045f64.powi(2) * (2.0 * PI / 64.0).sin();
        assert!((area / want - 1.0).abs() < 1e-12, "{area} vs {want}");
    }

    #[test]
    fn segment_limits_are_enforced() {
        assert!(Mesh::disc(0.01, 0.0, 256).is_err());
        assert!(Mesh::disc(0.01, 0.0, 4).is_err());
        let m = Mesh::cylinder(0.045, 0.0, 0.1, 128).unwrap();
        let arc = 2.0 * PI * 0.045 / 128.0;
        let rings = m.facets.len() / 256;
        assert!(0.1 / rings as f64 <= RING_ASPECT * arc * (1.0 + 1e-12));
        assert!(m.to_stl("side").starts_with("solid side\n facet normal"));
    }
}

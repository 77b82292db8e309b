//! Velocity Verlet exactly as LAMMPS `fix nve/sphere` (with forces from the pair style and
//! `fix gravity`/walls): per step
//! 1. v += (dt/2) F/m,  w += (dt/2) T/I,  x += dt v      (initial_integrate)
//! 2. forces and torques at the new positions, with the half-step velocities
//! 3. v += (dt/2) F/m,  w += (dt/2) T/I                  (final_integrate)
//!
//! with I = 0.4 m R^2 (solid sphere). The per-grain factors (dt/2)/m and (dt/2)/I are
//! computed once ([`coefficients`], the same floating-point operations LAMMPS does every
//! step, so the same bits). The passes that apply them are in [`super::grains`].

use super::state::{State, INERTIA_SPHERE};
use super::vec3::V3;

/// The factors [(dt/2)/m, (dt/2)/(I = 0.4 m R^2)] of every grain, into `out`; returns the
/// factors and the mass when every grain has the same (bit for bit: a bed of equal spheres).
pub fn coefficients(s: &State, dt: f64, out: &mut Vec<[f64; 2]>) -> Option<([f64; 2], f64)> {
    let dtf = 0.5 * dt;
    out.clear();
    out.extend(
        s.radius
            .iter()
            .zip(&s.mass)
            .map(|(&r, &m)| [dtf / m, dtf / (INERTIA_SPHERE * r * r * m)]),
    );
    let (&c0, &m0) = (out.first()?, s.mass.first()?);
    let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
    let equal = out
        .iter()
        .zip(&s.mass)
        .all(|(c, &m)| same(c[0], c0[0]) && same(c[1], c0[1]) && same(m, m0));
    equal.then_some((c0, m0))
}

/// Step 3 for one grain with force f, torque t and factors `coef` (see [`coefficients`]).
#[inline(always)]
pub fn kick(v: &mut V3, w: &mut V3, f: V3, t: V3, coef: [f64; 2]) {
    let [dtfm, dtirot] = coef;
    // written out (a loop over the axes is not always unrolled in the hot passes)
    *v = [v[0] + dtfm * f[0], v[1] + dtfm * f[1], v[2] + dtfm * f[2]];
    *w = [
        w[0] + dtirot * t[0],
        w[1] + dtirot * t[1],
        w[2] + dtirot * t[2],
    ];
}

//! Velocity Verlet exactly as LAMMPS `fix nve/sphere` (with forces from the pair style and
//! `fix gravity`/walls): per step
//! 1. v += (dt/2) F/m,  w += (dt/2) T/I,  x += dt v      (initial_integrate)
//! 2. forces and torques at the new positions, with the half-step velocities
//! 3. v += (dt/2) F/m,  w += (dt/2) T/I                  (final_integrate)
//!
//! with I = 0.4 m R^2 (solid sphere). The per-grain factors (dt/2)/m and (dt/2)/I are
//! computed once ([`coefficients`], the same floating-point operations LAMMPS does every
//! step, so the same bits).

use super::state::{State, INERTIA_SPHERE};
use super::vec3::V3;
use rayon::prelude::*;

/// Step 1 for every grain, then F = T = 0 for the force pass; returns whether some grain
/// has moved more than skin/2 from its position `x_ref` at the last list build (or the list
/// has another length), i.e. whether the Verlet list must be rebuilt.
pub fn initial(s: &mut State, coef: &[[f64; 2]], x_ref: &[V3], skin: f64, dt: f64) -> bool {
    assert_eq!(coef.len(), s.len());
    let lim = 0.25 * skin * skin;
    // a list of another length (none built yet) must be rebuilt anyway
    let stale = x_ref.len() != s.len();
    let zeros;
    let x_ref = if stale {
        zeros = vec![[0.0; 3]; s.len()];
        &zeros[..]
    } else {
        x_ref
    };
    // rayon only splits fixed chunks; the loop inside a chunk is plain (inlined) code
    (
        s.x.par_chunks_mut(CHUNK),
        s.v.par_chunks_mut(CHUNK),
        s.omega.par_chunks_mut(CHUNK),
        s.f.par_chunks_mut(CHUNK),
        s.torque.par_chunks_mut(CHUNK),
        coef.par_chunks(CHUNK),
        x_ref.par_chunks(CHUNK),
    )
        .into_par_iter()
        .map(|(x, v, w, f, t, c, xr)| {
            let mut moved = false;
            for k in 0..x.len() {
                let [dtfm, dtirot] = c[k];
                let (fk, tk, xrk) = (f[k], t[k], xr[k]);
                let (mut xk, mut vk, mut wk) = (x[k], v[k], w[k]);
                for a in 0..3 {
                    vk[a] += dtfm * fk[a];
                    xk[a] += dt * vk[a];
                    wk[a] += dtirot * tk[a];
                }
                (x[k], v[k], w[k]) = (xk, vk, wk);
                f[k] = [0.0; 3];
                t[k] = [0.0; 3];
                let d = [xk[0] - xrk[0], xk[1] - xrk[1], xk[2] - xrk[2]];
                moved |= d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > lim;
            }
            moved
        })
        .reduce(|| false, |a, b| a || b)
        || stale
}

/// Grains per parallel work item of the per-grain passes.
pub const CHUNK: usize = 1024;

/// The factors [(dt/2)/m, (dt/2)/(I = 0.4 m R^2)] of every grain.
pub fn coefficients(s: &State, dt: f64, out: &mut Vec<[f64; 2]>) {
    let dtf = 0.5 * dt;
    out.clear();
    out.extend(
        s.radius
            .iter()
            .zip(&s.mass)
            .map(|(&r, &m)| [dtf / m, dtf / (INERTIA_SPHERE * r * r * m)]),
    );
}

/// Step 3 for one grain with force f, torque t and factors `coef` (see [`coefficients`]).
#[inline(always)]
pub fn kick(v: &mut V3, w: &mut V3, f: V3, t: V3, coef: [f64; 2]) {
    let [dtfm, dtirot] = coef;
    for a in 0..3 {
        v[a] += dtfm * f[a];
        w[a] += dtirot * t[a];
    }
}

/// Step 3 for every grain.
pub fn final_kick(s: &mut State, dt: f64) {
    (
        s.v.par_iter_mut(),
        s.omega.par_iter_mut(),
        s.f.par_iter(),
        s.torque.par_iter(),
    )
        .into_par_iter()
        .zip(s.radius.par_iter().zip(s.mass.par_iter()))
        .with_min_len(512)
        .for_each(|((v, w, f, t), (&r, &m))| {
            let dtf = 0.5 * dt;
            kick(v, w, *f, *t, [dtf / m, dtf / (INERTIA_SPHERE * r * r * m)]);
        });
}

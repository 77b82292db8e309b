//! Velocity Verlet exactly as LAMMPS `fix nve/sphere` (with forces from the pair style and
//! `fix gravity`/walls): per step
//! 1. v += (dt/2) F/m,  w += (dt/2) T/I,  x += dt v      (initial_integrate)
//! 2. forces and torques at the new positions, with the half-step velocities
//! 3. v += (dt/2) F/m,  w += (dt/2) T/I                  (final_integrate)
//!
//! with I = 0.4 m R^2 (solid sphere).

use super::state::{State, INERTIA_SPHERE};
use rayon::prelude::*;

/// Step 1 for every grain.
pub fn initial(s: &mut State, dt: f64) {
    let dtf = 0.5 * dt;
    (
        s.x.par_iter_mut(),
        s.v.par_iter_mut(),
        s.omega.par_iter_mut(),
        s.f.par_iter(),
        s.torque.par_iter(),
    )
        .into_par_iter()
        .zip(s.radius.par_iter().zip(s.mass.par_iter()))
        .with_min_len(512)
        .for_each(|((x, v, w, f, t), (&r, &m))| {
            let dtfm = dtf / m;
            let dtirot = dtf / (INERTIA_SPHERE * r * r * m);
            for a in 0..3 {
                v[a] += dtfm * f[a];
                x[a] += dt * v[a];
                w[a] += dtirot * t[a];
            }
        });
}

/// Step 3 for every grain.
pub fn final_kick(s: &mut State, dt: f64) {
    let dtf = 0.5 * dt;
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
            let dtfm = dtf / m;
            let dtirot = dtf / (INERTIA_SPHERE * r * r * m);
            for a in 0..3 {
                v[a] += dtfm * f[a];
                w[a] += dtirot * t[a];
            }
        });
}

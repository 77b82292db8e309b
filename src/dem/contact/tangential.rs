//! Mindlin tangential force with history and a Coulomb limit (LAMMPS `tangential mindlin NULL
//! 1.0 mu`), the history being the accumulated tangential displacement xi:
//!
//! 1. rotate xi into the current tangent plane, keeping its length (Luding 2008, Eq. 17):
//!    xi <- |xi| (xi - (xi.n) n) / |xi - (xi.n) n|, done when |xi.n| k_t > 1e-10 F_s,crit;
//! 2. xi <- xi + v_t dt;
//! 3. F_t = -k_t xi - eta_t v_t with k_t = 8 G* a;
//! 4. if |F_t| > F_s,crit = mu |F_n|: F_t <- F_s,crit F_t/|F_t| and
//!    xi <- -(F_s,crit F_t/|F_t| + eta_t v_t) / k_t (the spring is reset onto the cone).
//!
//! Step 1 and 2 are skipped while forces are only being set up (`update = false`), as LAMMPS
//! does in its setup phase.

use crate::dem::vec3::{add, dot, norm, scale, sub, V3};

const EPSILON: f64 = 1e-10;

/// Tangential force on the first body of a contact; updates the history `xi` in place.
/// `n` is the unit normal, `vt` the relative tangential velocity at the contact, `kt` the
/// tangential stiffness, `eta_t` the tangential damping, `fs_crit` the Coulomb limit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn mindlin(
    xi: &mut V3,
    n: V3,
    vt: V3,
    kt: f64,
    eta_t: f64,
    fs_crit: f64,
    dt: f64,
    update: bool,
) -> V3 {
    if update {
        let rsht = dot(*xi, n);
        if rsht.abs() * kt > EPSILON * fs_crit {
            let shrmag = norm(*xi);
            let p = sub(*xi, scale(n, rsht));
            let prjmag = norm(p);
            let s = if prjmag > 0.0 { shrmag / prjmag } else { 0.0 };
            *xi = scale(p, s);
        }
        *xi = add(*xi, scale(vt, dt));
    }
    let mut fs = sub(scale(*xi, -kt), scale(vt, eta_t));
    let fsm = norm(fs);
    if fsm > fs_crit {
        if norm(*xi) != 0.0 {
            let r = fs_crit / fsm;
            *xi = scale(add(scale(fs, r), scale(vt, eta_t)), -1.0 / kt);
            fs = scale(fs, r);
        } else {
            fs = [0.0; 3];
        }
    }
    fs
}

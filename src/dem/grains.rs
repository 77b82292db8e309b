//! The per-grain pass of a step: everything a grain needs after the pair forces, and the
//! start of the next step, in one sweep over the grain arrays (velocity Verlet as LAMMPS
//! `fix nve/sphere`, [`integrate`]):
//!
//! 1. walls near the grain, the blade, gravity F_z += m g_eff(t) (completes F_n, T_n);
//! 2. guard flags (non-finite x or v, centre outside the container, wall overlap);
//! 3. final half kick v_n = v_(n-1/2) + (dt/2) F_n/m, w_n = w_(n-1/2) + (dt/2) T_n/I;
//! 4. the next step's initial half kick v_(n+1/2) = v_n + (dt/2) F_n/m (the same two
//!    additions as two separate steps, so the same bits) and drift x_(n+1) = x_n + dt
//!    v_(n+1/2), with the skin check |x_(n+1) - x_ref|^2 > skin^2/4.
//!
//! Step 4 writes into a second set of arrays (`next`: x, v, w and zeroed F, T for the next
//! pair pass) and leaves x_n, v_(n-1/2), w_(n-1/2) and the completed F_n, T_n in place, so a
//! tripped guard can restore the exact state of step n ([`restore_step`]) instead of the
//! half-advanced one. The first pass of a run does only step 4 (from the stored forces), the
//! last only steps 1-3, in place.

use super::blade::{self, BladeState};
use super::contact::{self, Geometry};
use super::integrate;
use super::params::{BladeParams, ContactLaw, Container};
use super::vec3::{add, cross, scale, sub, V3};
use super::walls::{Face, MAX_FACES};

/// Grains per partial sum of the blade torque: member ranges are cut at multiples of it, so
/// the torque (partials summed in order) does not depend on the number of threads.
pub const CHUNK: usize = 64;

/// Constants of one pass.
pub struct Ctx<'a> {
    pub walls: WallCtx<'a>,
    pub blade: Option<(BladeState, BladeParams)>,
    /// Effective gravity along z [m/s^2] (g_eff(t) of the frame).
    pub g_eff: f64,
    pub container: Container,
    /// Escape margin of the guards [m].
    pub margin: f64,
    /// Overlap limit of the guards [m].
    pub overlap_limit: f64,
    /// Apply the final half kick (false while only setting forces up).
    pub kick: bool,
    /// skin^2/4.
    pub skin_limit: f64,
}

/// One member's grains `lo..hi`: the current arrays and, for passes that start the next
/// step, the arrays it is written into.
pub struct Range<'a> {
    pub x: &'a [V3],
    pub v: &'a mut [V3],
    pub w: &'a mut [V3],
    pub f: &'a mut [V3],
    pub t: &'a mut [V3],
    pub next: Option<Next<'a>>,
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    /// [`integrate::coefficients`] of each grain.
    pub coef: &'a [[f64; 2]],
    /// Faces each grain may touch (bit k: face k).
    pub mask: &'a [u8],
    /// Positions at the last list build.
    pub x_ref: &'a [V3],
    /// `MAX_FACES` wall histories per grain.
    pub wall_hist: &'a mut [V3],
    pub blade_hist: &'a mut [V3],
    /// Blade torque partials, one per [`CHUNK`] grains (zeroed by the pass).
    pub blade_torque: &'a mut [f64],
}

/// The arrays of the next step.
pub struct Next<'a> {
    pub x: &'a mut [V3],
    pub v: &'a mut [V3],
    pub w: &'a mut [V3],
    pub f: &'a mut [V3],
    pub t: &'a mut [V3],
}

/// What a pass found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Flags {
    /// Some grain is non-finite, outside, or over the overlap limit at a wall or the blade.
    pub bad: bool,
    /// Some grain moved more than skin/2 from its list position (passes that drift).
    pub moved: bool,
}

impl Flags {
    pub fn merge(self, o: Flags) -> Flags {
        Flags {
            bad: self.bad || o.bad,
            moved: self.moved || o.moved,
        }
    }
}

/// Run steps 1-3 (`FINAL`) and/or step 4 (`INITIAL`) over one range (see the module doc).
/// `INITIAL` needs `r.next`; without it the pass works in place.
pub fn pass<const FINAL: bool, const INITIAL: bool>(c: &Ctx<'_>, r: Range<'_>) -> Flags {
    let n = r.x.len();
    assert!(
        r.v.len() == n
            && r.w.len() == n
            && r.f.len() == n
            && r.t.len() == n
            && r.radius.len() == n
            && r.mass.len() == n
            && r.coef.len() == n
            && r.mask.len() == n
            && r.x_ref.len() == n
            && r.wall_hist.len() == n * MAX_FACES
            && r.blade_hist.len() == n
            && r.blade_torque.len() == n.div_ceil(CHUNK)
    );
    let mut next = r.next;
    if INITIAL {
        let nx = next
            .as_ref()
            .expect("a pass that drifts writes the next arrays");
        assert!(
            nx.x.len() == n
                && nx.v.len() == n
                && nx.w.len() == n
                && nx.f.len() == n
                && nx.t.len() == n
        );
    }
    let dt = c.walls.dt;
    let mut flags = Flags::default();
    // per chunk: steps 1-3 into small buffers, then step 4 from them (two short loops keep
    // their few arrays in registers)
    let mut vbuf = [[0.0; 3]; CHUNK];
    let mut wbuf = [[0.0; 3]; CHUNK];
    for (ch, lo) in (0..n).step_by(CHUNK).enumerate() {
        let hi = (lo + CHUNK).min(n);
        let m = hi - lo;
        let (vb, wb) = (&mut vbuf[..m], &mut wbuf[..m]);
        vb.copy_from_slice(&r.v[lo..hi]);
        wb.copy_from_slice(&r.w[lo..hi]);
        if FINAL {
            let xs = &r.x[lo..hi];
            let (fs, ts) = (&mut r.f[lo..hi], &mut r.t[lo..hi]);
            let (rad, mass, mask, coef) = (
                &r.radius[lo..hi],
                &r.mass[lo..hi],
                &r.mask[lo..hi],
                &r.coef[lo..hi],
            );
            let mut torque = 0.0;
            for k in 0..m {
                let xi = xs[k];
                let (mut fi, mut ti) = (fs[k], ts[k]);
                let (ri, mi) = (rad[k], mass[k]);
                let pc = [xi[0], xi[1], xi[2] - c.walls.zw];
                let mut wall_max: f64 = 0.0;
                if mask[k] != 0 {
                    let i = lo + k;
                    let wh = &mut r.wall_hist[i * MAX_FACES..(i + 1) * MAX_FACES];
                    let wr = scale(wb[k], ri);
                    wall_max = c
                        .walls
                        .walls(mask[k], pc, vb[k], wr, ri, mi, wh, &mut fi, &mut ti);
                }
                if let Some(bl) = &c.blade {
                    let wr = scale(wb[k], ri);
                    let bh = &mut r.blade_hist[lo + k];
                    let (tz, d) = c
                        .walls
                        .blade(bl, xi, vb[k], wr, ri, mi, bh, &mut fi, &mut ti);
                    torque += tz;
                    wall_max = wall_max.max(d);
                }
                fi[2] += mi * c.g_eff;
                fs[k] = fi;
                ts[k] = ti;
                let finite = xi.iter().chain(vb[k].iter()).all(|a| a.is_finite());
                let outside = c.container.escaped(pc, c.margin);
                flags.bad |= !finite || outside || wall_max > c.overlap_limit;
                if c.kick {
                    integrate::kick(&mut vb[k], &mut wb[k], fi, ti, coef[k]);
                }
            }
            r.blade_torque[ch] = torque;
        }
        if INITIAL {
            let nx = next.as_mut().expect("checked above");
            let (xs, xr, fs, ts, coef) = (
                &r.x[lo..hi],
                &r.x_ref[lo..hi],
                &r.f[lo..hi],
                &r.t[lo..hi],
                &r.coef[lo..hi],
            );
            let (ox, ov, ow) = (&mut nx.x[lo..hi], &mut nx.v[lo..hi], &mut nx.w[lo..hi]);
            let mut moved = false;
            for k in 0..m {
                let (mut vi, mut wi) = (vb[k], wb[k]);
                integrate::kick(&mut vi, &mut wi, fs[k], ts[k], coef[k]);
                let mut xn = xs[k];
                for a in 0..3 {
                    xn[a] += dt * vi[a];
                }
                ox[k] = xn;
                ov[k] = vi;
                ow[k] = wi;
                let d = [xn[0] - xr[k][0], xn[1] - xr[k][1], xn[2] - xr[k][2]];
                moved |= d[0] * d[0] + d[1] * d[1] + d[2] * d[2] > c.skin_limit;
            }
            nx.f[lo..hi].fill([0.0; 3]);
            nx.t[lo..hi].fill([0.0; 3]);
            flags.moved |= moved;
        } else {
            r.v[lo..hi].copy_from_slice(vb);
            r.w[lo..hi].copy_from_slice(wb);
        }
    }
    flags
}

/// After a pass with `FINAL && INITIAL` tripped a guard: the final half kick of step n on the
/// arrays it left in place (x_n, v_(n-1/2), w_(n-1/2), F_n, T_n), the same operation as in the
/// pass, so the state is exactly that of step n.
pub fn restore_step(v: &mut [V3], w: &mut [V3], f: &[V3], t: &[V3], coef: &[[f64; 2]]) {
    for i in 0..v.len() {
        integrate::kick(&mut v[i], &mut w[i], f[i], t[i], coef[i]);
    }
}

/// Constants of the wall and blade contacts of one force pass.
pub struct WallCtx<'a> {
    pub faces: &'a [Face],
    pub law: ContactLaw,
    /// Torque lever R - lever_c delta at walls.
    pub lever_c: f64,
    /// Wall displacement and velocity (lab frame; 0 in the container frame).
    pub zw: f64,
    pub vw: V3,
    pub dt: f64,
    pub update: bool,
}

impl WallCtx<'_> {
    /// Contacts of grain (radius ri, mass mi, velocity v, R w = wr, container-frame centre
    /// pc) with the faces in `mask`, added to `fi`/`ti`; the histories of faces it does not
    /// touch are zeroed. Returns the largest overlap (0 when none). Out of line: most grains
    /// are near no wall.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn walls(
        &self,
        mask: u8,
        pc: V3,
        v: V3,
        wr: V3,
        ri: f64,
        mi: f64,
        wh: &mut [V3],
        fi: &mut V3,
        ti: &mut V3,
    ) -> f64 {
        let vr = sub(v, self.vw);
        let mut wall_max: f64 = 0.0;
        for (k, face) in self.faces.iter().enumerate() {
            if mask & (1 << k) == 0 {
                continue;
            }
            match face.hit(pc, ri) {
                Some((n, delta)) => {
                    let g = Geometry {
                        n,
                        delta,
                        r_eff: ri,
                        m_eff: mi,
                    };
                    let cf =
                        contact::evaluate(&self.law, &g, vr, wr, &mut wh[k], self.dt, self.update);
                    *fi = add(*fi, cf.force);
                    *ti = add(
                        *ti,
                        contact::torque(n, cf.tangential, ri - self.lever_c * delta),
                    );
                    wall_max = wall_max.max(delta);
                }
                None => wh[k] = [0.0; 3],
            }
        }
        wall_max
    }

    /// Contact of a grain at x with the blade, added to `fi`/`ti`; returns the z torque on
    /// the blade and the overlap (0, 0 without contact, history zeroed).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn blade(
        &self,
        (b, bp): &(BladeState, BladeParams),
        x: V3,
        v: V3,
        wr: V3,
        ri: f64,
        mi: f64,
        bh: &mut V3,
        fi: &mut V3,
        ti: &mut V3,
    ) -> (f64, f64) {
        match blade::hit(bp, b.theta, self.zw, x, ri) {
            Some((q, n, delta)) => {
                let vb = add(self.vw, cross([0.0, 0.0, b.omega], [q[0], q[1], 0.0]));
                let g = Geometry {
                    n,
                    delta,
                    r_eff: ri,
                    m_eff: mi,
                };
                let cf = contact::evaluate(&self.law, &g, sub(v, vb), wr, bh, self.dt, self.update);
                *fi = add(*fi, cf.force);
                // lever R - delta: the contact point q on the rigid blade, where the reaction
                // acts, so L_z of grains + blade is conserved exactly
                *ti = add(*ti, contact::torque(n, cf.tangential, ri - delta));
                (-(q[0] * cf.force[1] - q[1] * cf.force[0]), delta)
            }
            None => {
                *bh = [0.0; 3];
                (0.0, 0.0)
            }
        }
    }
}

//! The per-grain pass of a step: everything a grain needs after the pair forces, and the
//! start of the next step, in one sweep over the grain arrays (velocity Verlet as LAMMPS
//! `fix nve/sphere`, [`integrate`]):
//!
//! 1. walls near the grain, the blade, gravity F_z += m g_eff(t) (completes F_n, T_n);
//! 2. guard flags (centre outside the container, wall overlap; a non-finite x or v shows as
//!    a failed skin test in step 4 and is confirmed by a scan of the state);
//! 3. final half kick v_n = v_(n-1/2) + (dt/2) F_n/m, w_n = w_(n-1/2) + (dt/2) T_n/I;
//! 4. the next step's initial half kick v_(n+1/2) = v_n + (dt/2) F_n/m (the same two
//!    additions as two separate steps, so the same bits) and drift x_(n+1) = x_n + dt
//!    v_(n+1/2), with the skin check |x_(n+1) - x_ref|^2 > skin^2/4.
//!
//! Step 4 overwrites the state in place (x_(n+1), v_(n+1/2), w_(n+1/2) and zeroed F, T for
//! the next pair pass); a guard that trips there gets the exact state of step n back by a
//! replay from the simulation's last snapshot (`Simulation::run`). The first pass of a run
//! does only step 4 (from the stored forces), the last only steps 1-3.

use super::blade::{self, BladeState, SphereRow, SPHERE_SLOTS};
use super::contact::{self, four, Geometry};
use super::drift;
use super::integrate;
use super::params::{BladeBody, BladeParams, ContactLaw, Escape, WallCurvature};
use super::vec3::{add, all_finite, cross, scale, sub, V3};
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
    /// The guards' escape test.
    pub escape: Escape,
    /// Overlap limit of the guards [m].
    pub overlap_limit: f64,
    /// Apply the final half kick (false while only setting forces up).
    pub kick: bool,
    /// skin^2/4.
    pub skin_limit: f64,
    /// skin_in^2/4 (the inner list's skin).
    pub inner_limit: f64,
    /// A grain within skin_in/2 of x_in is within skin/2 of x_ref until the next inner build
    /// ([`super::neighbor::Neighbor::outer_implied`]; [`drift::Consts::outer_implied`]).
    pub outer_implied: bool,
    /// The drift eight grains at a time where the CPU has AVX-512F
    /// ([`drift::Consts::eight_lanes`]).
    pub eight_lanes: bool,
    /// The factors and the mass of every grain when all are equal
    /// ([`integrate::coefficients`]).
    pub equal: Option<([f64; 2], f64)>,
}

/// One member's grains `lo..hi`: the state arrays (updated in place) and what the pass reads.
pub struct Range<'a> {
    pub x: &'a mut [V3],
    pub v: &'a mut [V3],
    pub w: &'a mut [V3],
    pub f: &'a mut [V3],
    pub t: &'a mut [V3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    /// [`integrate::coefficients`] of each grain.
    pub coef: &'a [[f64; 2]],
    /// Per grain: 0 when F = T = +0 ([`drift::Arrays::loaded`]); the wall and blade contacts
    /// set it, the drift clears it.
    pub loaded: &'a mut [u8],
    /// Faces each grain may touch (bit k: face k).
    pub mask: &'a [u8],
    /// First grain of the range (the grains are `lo..lo + x.len()`).
    pub lo: usize,
    /// The grains of the range with a non-zero mask, in order (absolute indices).
    pub near: &'a [u32],
    /// Positions at the last list build.
    pub x_ref: &'a [V3],
    /// Positions at the last inner list build.
    pub x_in: &'a [V3],
    /// `MAX_FACES` wall histories per grain.
    pub wall_hist: &'a mut [V3],
    /// Blade histories, [`BladeParams::slots`] per grain (one without a blade).
    pub blade_hist: &'a mut [V3],
    /// With a blade of spheres: the sphere (1 + index, 0 for none) of each history slot;
    /// empty otherwise.
    pub blade_ids: &'a mut [u16],
    /// Blade torque partials, one per [`CHUNK`] grains (zeroed by the pass).
    pub blade_torque: &'a mut [f64],
    /// The member's wall contacts awaiting their law (empty between passes; kept from pass
    /// to pass, so that it is not cleared and zeroed each time).
    pub batch: &'a mut WallBatch,
}

/// What a pass found.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Flags {
    /// Some grain left the container or is over the overlap limit at a wall or the blade,
    /// or (a pass that does not drift) has a non-finite x or v.
    pub bad: bool,
    /// A pass that drifts: some grain moved more than skin/2 from its list position, or its
    /// new position is not finite (the caller tells the two apart with [`all_finite_state`]).
    pub moved: bool,
    /// A pass that drifts: some grain moved more than skin_in/2 from its inner-list position.
    pub inner_moved: bool,
}

impl Flags {
    pub fn merge(self, o: Flags) -> Flags {
        Flags {
            bad: self.bad || o.bad,
            moved: self.moved || o.moved,
            inner_moved: self.inner_moved || o.inner_moved,
        }
    }
}

/// Run steps 1-3 (`FINAL`) and/or step 4 (`INITIAL`) over one range (see the module doc).
///
/// Two stages: the walls and the blade ([`contacts`]: the walls over the grains near a wall,
/// the blade over every grain when there is one), adding their forces to F and T in place;
/// then one streaming loop
/// over all grains for gravity, the guards, the kicks and the drift ([`drift`] when the pass
/// drifts).
pub fn pass<const FINAL: bool, const INITIAL: bool>(c: &Ctx<'_>, mut r: Range<'_>) -> Flags {
    let n = r.x.len();
    assert!(
        r.v.len() == n
            && r.w.len() == n
            && r.f.len() == n
            && r.t.len() == n
            && r.radius.len() == n
            && r.mass.len() == n
            && r.coef.len() == n
            && r.loaded.len() == n
            && r.mask.len() == n
            && r.x_ref.len() == n
            && r.x_in.len() == n
            && r.wall_hist.len() == n * MAX_FACES
            && r.blade_hist.len() == n * c.blade.map_or(1, |b| b.1.slots())
            && r.blade_ids.len() == n * c.blade.map_or(0, |b| b.1.sphere_slots())
            && r.blade_torque.len() == n.div_ceil(CHUNK)
    );
    let mut flags = Flags::default();
    if FINAL {
        let (overlap, escaped) = contacts(c, &mut r);
        flags.bad = overlap > c.overlap_limit || escaped;
    }
    let dt = c.walls.dt;
    let (x, v, w, f, t, coef, mass, loaded) = (r.x, r.v, r.w, r.f, r.t, r.coef, r.mass, r.loaded);
    let mut bad = false;
    if INITIAL {
        // drift::Arrays::len checks every array against x
        let consts = drift::Consts {
            g_eff: c.g_eff,
            kick: c.kick,
            dt,
            skin_limit: c.skin_limit,
            inner_limit: c.inner_limit,
            outer_implied: c.outer_implied,
            eight_lanes: c.eight_lanes,
        };
        let arrays = drift::Arrays {
            x,
            v,
            w,
            f,
            t,
            loaded,
            factors: match c.equal {
                Some((coef, mass)) => drift::Factors::All { coef, mass },
                None => drift::Factors::Each { coef, mass },
            },
            x_ref: r.x_ref,
            x_in: r.x_in,
        };
        let (moved, inner_moved) = drift::run::<FINAL>(consts, arrays);
        flags.moved = moved;
        flags.inner_moved = inner_moved;
    } else {
        // every F holds gravity now
        loaded.fill(1);
        for i in 0..n {
            let xi = x[i];
            let (mut vi, mut wi) = (v[i], w[i]);
            let (mut fi, ti) = (f[i], t[i]);
            if FINAL {
                fi[2] += mass[i] * c.g_eff;
                f[i] = fi;
                bad |= !all_finite(xi, vi);
                if c.kick {
                    integrate::kick(&mut vi, &mut wi, fi, ti, coef[i]);
                }
            }
            v[i] = vi;
            w[i] = wi;
        }
    }
    flags.bad |= bad;
    flags
}

/// The wall and blade contacts of a range, added to its F and T in place (step 1 without
/// gravity), the blade torque partials and the escape test. The walls first, over the grains
/// of `r.near` (their contacts evaluated four at a time, [`WallBatch`]), then the blade over
/// every grain: each grain gets its wall terms in face order and then its blade terms, as one
/// grain at a time would add them. Without a blade only the grains of `r.near` are tested for
/// escape: a grain near no wall at the last list build is inside the container until the next
/// (it moves less than the wall margin of the mask), so only those can have left it. Returns
/// the largest overlap (0 when none) and whether some grain left the container.
fn contacts(c: &Ctx<'_>, r: &mut Range<'_>) -> (f64, bool) {
    let mut max: f64 = 0.0;
    let mut escaped = false;
    r.blade_torque.fill(0.0);
    let batch = &mut *r.batch;
    batch.len = 0;
    for k in 0..r.near.len() {
        let i = r.near[k] as usize - r.lo;
        let (xi, ri, mask) = (r.x[i], r.radius[i], r.mask[i]);
        let pc = [xi[0], xi[1], xi[2] - c.walls.zw];
        if c.blade.is_none() {
            escaped |= c.escape.escaped(pc);
        }
        if mask == 0 {
            continue;
        }
        let wh = &mut r.wall_hist[i * MAX_FACES..(i + 1) * MAX_FACES];
        if c.walls.cone_continuous && mask & c.walls.cone_faces != 0 {
            c.walls.carry_cone_history(mask, pc, ri, wh);
        }
        let (vi, mi) = (r.v[i], r.mass[i]);
        let wr = scale(r.w[i], ri);
        let vr = sub(vi, c.walls.vw);
        for (k, face) in c.walls.faces.iter().enumerate() {
            if mask & (1 << k) == 0 {
                continue;
            }
            match face.hit(pc, ri) {
                Some((n, delta)) => {
                    let g = Geometry {
                        n,
                        delta,
                        r_eff: face.r_eff(c.walls.curvature, pc, n, delta, ri),
                        m_eff: mi,
                    };
                    if batch.len == WALL_BATCH {
                        batch.flush(&c.walls, r.f, r.t, r.wall_hist);
                    }
                    let xi_k = r.wall_hist[i * MAX_FACES + k];
                    batch.push(i, k, &g, ri, vr, wr, xi_k);
                    max = max.max(delta);
                }
                None => r.wall_hist[i * MAX_FACES + k] = [0.0; 3],
            }
        }
        r.loaded[i] = 1;
    }
    batch.flush(&c.walls, r.f, r.t, r.wall_hist);
    let Some(bl) = c.blade.as_ref() else {
        return (max, escaped);
    };
    // the blade's angle, the same for every grain of the pass
    let blade_sc = bl.0.theta.sin_cos();
    for i in 0..r.x.len() {
        let (xi, ri) = (r.x[i], r.radius[i]);
        escaped |= c.escape.escaped([xi[0], xi[1], xi[2] - c.walls.zw]);
        // the blade's contacts of a grain that may touch it now or touched it at the last pass
        // (whose history the contact clears); the others, most of the bed, add exactly nothing
        let touch = match bl.1.body {
            BladeBody::Box => {
                r.blade_hist[i] != [0.0; 3] || blade::may_touch_box(&bl.1, c.walls.zw, xi, ri)
            }
            BladeBody::Spheres(row) => {
                r.blade_ids[i * SPHERE_SLOTS] != 0
                    || row.may_touch(blade_sc, bl.1.mid_height(c.walls.zw), xi, ri)
            }
        };
        if !touch {
            continue;
        }
        let (vi, mi) = (r.v[i], r.mass[i]);
        let wr = scale(r.w[i], ri);
        let (mut fi, mut ti) = (r.f[i], r.t[i]);
        let (tz, d) = match bl.1.body {
            BladeBody::Box => {
                let bh = &mut r.blade_hist[i];
                c.walls
                    .blade(bl, blade_sc, xi, vi, wr, ri, mi, bh, &mut fi, &mut ti)
            }
            BladeBody::Spheres(row) => {
                let slots = i * SPHERE_SLOTS..(i + 1) * SPHERE_SLOTS;
                let hist = (&mut r.blade_hist[slots.clone()], &mut r.blade_ids[slots]);
                c.walls.blade_spheres(
                    bl, blade_sc, &row, xi, vi, wr, ri, mi, hist, &mut fi, &mut ti,
                )
            }
        };
        r.blade_torque[i / CHUNK] += tz;
        max = max.max(d);
        r.f[i] = fi;
        r.t[i] = ti;
        r.loaded[i] = 1;
    }
    (max, escaped)
}

/// Most wall contacts [`WallBatch`] holds before it evaluates them.
const WALL_BATCH: usize = 32;

/// Wall contacts collected for the contact law four at a time ([`four::evaluate_walls`],
/// where the CPU has AVX2 and [`WallCtx::lanes`], else one by one: the same bits), with the
/// grain (index in the range) and face of each, in the order they were found. One per member
/// of the team, kept between passes (6.4 kB, which a fresh one per pass zeroed: 2.5 % of the
/// step's instructions at N = 2600).
pub struct WallBatch {
    input: [four::WallInputs; WALL_BATCH / 4],
    out: [four::WallOutputs; WALL_BATCH / 4],
    slot: [(u32, u8); WALL_BATCH],
    len: usize,
}

impl Default for WallBatch {
    fn default() -> Self {
        Self {
            input: [Default::default(); WALL_BATCH / 4],
            out: [Default::default(); WALL_BATCH / 4],
            slot: [(0, 0); WALL_BATCH],
            len: 0,
        }
    }
}

impl WallBatch {
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn push(&mut self, i: usize, k: usize, g: &Geometry, ri: f64, vr: V3, wr: V3, xi: V3) {
        let c = self.len;
        self.input[c / 4].set(c % 4, g, ri, vr, wr, xi);
        // range indices are below 2^32 (the near list stores them as u32), k < MAX_FACES
        self.slot[c] = (i as u32, k as u8);
        self.len += 1;
    }

    /// Evaluate the collected contacts and add them in order to the forces `f`, torques `t`
    /// of their grains, writing their histories (`wh`, [`MAX_FACES`] per grain); empties the
    /// batch. The unused lanes of the last group hold earlier or zero inputs, whose results
    /// are not read.
    #[inline(never)]
    fn flush(&mut self, w: &WallCtx<'_>, f: &mut [V3], t: &mut [V3], wh: &mut [V3]) {
        let args = (w.dt, w.update, w.lever_c);
        for q in 0..self.len.div_ceil(4) {
            let (input, out) = (&self.input[q], &mut self.out[q]);
            if w.lanes {
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `lanes` only where the CPU has AVX2 (`four::available`).
                unsafe {
                    four::evaluate_walls(&w.law, args, input, out)
                };
            } else {
                four::evaluate_walls_scalar(&w.law, args, input, out, self.len - 4 * q);
            }
        }
        for c in 0..self.len {
            let (i, k) = (self.slot[c].0 as usize, self.slot[c].1 as usize);
            let (o, l) = (&self.out[c / 4], c % 4);
            f[i] = add(f[i], four::Outputs::lane(&o.force, l));
            t[i] = add(t[i], four::Outputs::lane(&o.torque, l));
            wh[i * MAX_FACES + k] = four::Outputs::lane(&o.xi, l);
        }
        self.len = 0;
    }
}

/// Whether every position and velocity is finite.
pub fn all_finite_state(x: &[V3], v: &[V3]) -> bool {
    x.iter().zip(v).all(|(a, b)| all_finite(*a, *b))
}

/// Constants of the wall and blade contacts of one force pass.
pub struct WallCtx<'a> {
    pub faces: &'a [Face],
    pub law: ContactLaw,
    /// Contact law of the blade's spheres ([`BladeBody::Spheres`]): the pair law.
    pub sphere_law: ContactLaw,
    /// Torque lever R - lever_c delta at walls.
    pub lever_c: f64,
    /// R* of wall contacts ([`Face::r_eff`]).
    pub curvature: WallCurvature,
    /// One history for the parts of the cone floor ([`super::params::ConeHistory::Continuous`]).
    pub cone_continuous: bool,
    /// The cone floor's faces (bit k: face k is a part of the cone, [`Face::Cone`]).
    pub cone_faces: u8,
    /// Wall displacement and velocity (lab frame; 0 in the container frame).
    pub zw: f64,
    pub vw: V3,
    pub dt: f64,
    pub update: bool,
    /// The wall contact law four contacts at a time ([`four::evaluate_walls`]; only where
    /// [`four::available`]).
    pub lanes: bool,
}

impl WallCtx<'_> {
    /// [`super::params::ConeHistory::Continuous`]: a part of the cone floor that the grain
    /// touches now without a history takes over that of another part (the contact crossed a
    /// seam), before the contact loop zeroes the histories of the parts it does not touch. The
    /// parts of a raised cone are touched one at a time.
    #[inline(never)]
    fn carry_cone_history(&self, mask: u8, pc: V3, ri: f64, wh: &mut [V3]) {
        let cone = |j: usize| self.cone_faces & (1 << j) != 0;
        // the grain's cone faces in order
        let mut near = mask & self.cone_faces;
        while near != 0 {
            let k = near.trailing_zeros() as usize;
            near &= near - 1;
            if wh[k] == [0.0; 3] && self.faces[k].hit(pc, ri).is_some() {
                let from = (0..self.faces.len()).find(|&j| j != k && cone(j) && wh[j] != [0.0; 3]);
                if let Some(j) = from {
                    wh[k] = wh[j];
                    wh[j] = [0.0; 3];
                }
                return;
            }
        }
    }

    /// Contact of a grain at x with the blade (the box; `sc`: sin and cos of its angle), added
    /// to `fi`/`ti`; returns the z torque on the blade and the overlap (0, 0 without contact,
    /// history zeroed).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn blade(
        &self,
        (b, bp): &(BladeState, BladeParams),
        sc: (f64, f64),
        x: V3,
        v: V3,
        wr: V3,
        ri: f64,
        mi: f64,
        bh: &mut V3,
        fi: &mut V3,
        ti: &mut V3,
    ) -> (f64, f64) {
        match blade::hit(bp, sc, self.zw, x, ri) {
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

    /// Contacts of a grain at x with the spheres of the blade `row` ([`SphereRow`]; `sc`: sin
    /// and cos of its angle), added to `fi`/`ti`; `hist` holds the tangential histories of
    /// the spheres it touched at the last pass and the spheres' ids (0: empty slot), and keeps
    /// those it touches now, in the order [`SphereRow::touching`] finds them. Returns the z
    /// torque on the blade and the largest overlap (2 R_i when it touches more than
    /// [`SPHERE_SLOTS`], for the guards).
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    pub fn blade_spheres(
        &self,
        (b, bp): &(BladeState, BladeParams),
        sc: (f64, f64),
        row: &SphereRow,
        x: V3,
        v: V3,
        wr: V3,
        ri: f64,
        mi: f64,
        (hist, ids): (&mut [V3], &mut [u16]),
        fi: &mut V3,
        ti: &mut V3,
    ) -> (f64, f64) {
        // the slots are filled from the first, the rest zero: an empty first slot means no
        // contact at the last pass, and nothing to copy or clear (most grains, most steps)
        let (mut old_ids, mut old_hist) = ([0u16; SPHERE_SLOTS], [[0.0; 3]; SPHERE_SLOTS]);
        if ids[0] != 0 {
            old_ids.copy_from_slice(ids);
            old_hist.copy_from_slice(hist);
            ids.fill(0);
            hist.fill([0.0; 3]);
        }
        let a = row.radius;
        let r_eff = ri * a / (ri + a);
        let m_eff = mi * row.mass / (mi + row.mass);
        let w = b.omega;
        let wr = add(wr, [0.0, 0.0, a * w]);
        let (mut tz, mut max, mut m) = (0.0, 0.0f64, 0);
        row.touching(sc, bp.mid_height(self.zw), x, ri, |id, q, n, delta| {
            if m == SPHERE_SLOTS {
                max = max.max(2.0 * ri);
                return;
            }
            let mut h = old_ids
                .iter()
                .position(|&o| o == id)
                .map_or([0.0; 3], |k| old_hist[k]);
            // the sphere's centre moves with the blade: v_w + w z x q
            let vq = add(self.vw, [-w * q[1], w * q[0], 0.0]);
            let g = Geometry {
                n,
                delta,
                r_eff,
                m_eff,
            };
            let cf = contact::evaluate(
                &self.sphere_law,
                &g,
                sub(v, vq),
                wr,
                &mut h,
                self.dt,
                self.update,
            );
            *fi = add(*fi, cf.force);
            let lever = ri - 0.5 * delta;
            *ti = add(*ti, contact::torque(n, cf.tangential, lever));
            // the reaction -F at the contact point c = x - (R_i - delta/2) n
            let cp = sub(x, scale(n, lever));
            tz -= cp[0] * cf.force[1] - cp[1] * cf.force[0];
            ids[m] = id;
            hist[m] = h;
            m += 1;
            max = max.max(delta);
        });
        (tz, max)
    }
}

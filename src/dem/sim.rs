//! The simulation: grains, walls, blade and the ordered stages of one step
//! (initial kick and drift with the skin check -> list rebuild when needed -> pair forces
//! (Newton's third law, [`pairs`]) -> per grain: walls near it, blade, gravity, final kick
//! -> guards).

use super::blade::{self, BladeState};
use super::contact::{self, Geometry};
use super::counters::Counters;
use super::integrate;
use super::neighbor::Neighbor;
use super::pairs;
use super::params::{BladeParams, ContactLaw, Params};
use super::state::State;
use super::vec3::{add, cross, scale, sub, V3};
use super::walls::{self, Face, MAX_FACES};
use rayon::prelude::*;
use std::time::Instant;

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemError {
    #[error("step {step} (t = {time:.6e} s): grain {grain} at ({x:.6e}, {y:.6e}, {z:.6e}) m: {reason}", x = position[0], y = position[1], z = position[2])]
    Guard {
        step: u64,
        time: f64,
        grain: u64,
        position: V3,
        reason: String,
    },
    #[error("invalid DEM setup: {0}")]
    Setup(String),
}

/// A running native DEM simulation.
pub struct Simulation {
    pub params: Params,
    pub state: State,
    pub nbr: Neighbor,
    pub faces: Vec<Face>,
    /// Wall contact history, `MAX_FACES` slots per grain.
    pub wall_hist: Vec<V3>,
    pub blade: Option<BladeState>,
    /// Blade contact history, one slot per grain.
    pub blade_hist: Vec<V3>,
    /// Steps done; the time is t0 + step dt.
    pub step: u64,
    pub t0: f64,
    pub counters: Counters,
    /// Per grain: the faces it may touch until the next list rebuild (bit k: face k), from
    /// [`walls::near_mask`] at the list's reference positions.
    wall_mask: Vec<u8>,
    /// Per grain: largest wall or blade overlap, blade torque contribution, and whether its
    /// position or velocity is non-finite or it left the container.
    grain_scratch: Vec<(f64, f64, bool)>,
    /// Largest pair overlap of the last force pass.
    pair_max_overlap: f64,
    /// Per grain: the half-kick factors of [`integrate::coefficients`].
    kick: Vec<[f64; 2]>,
    /// Grains with a non-zero wall mask.
    near_walls: u64,
    /// Test every face for every grain (no wall culling; for verification).
    every_face: bool,
    /// Buffers of the grain re-sort.
    perm: Vec<u32>,
    inv: Vec<u32>,
    buf3: Vec<V3>,
    buf1: Vec<f64>,
    buf_id: Vec<u64>,
    pool: std::sync::Arc<rayon::ThreadPool>,
}

impl Simulation {
    /// Set up a simulation at time `t0` and compute the initial forces (no history update, as
    /// LAMMPS's setup).
    pub fn new(params: Params, state: State, t0: f64) -> Result<Self, DemError> {
        if params.dt.is_nan() || params.dt <= 0.0 || params.skin.is_nan() || params.skin <= 0.0 {
            return Err(DemError::Setup(format!(
                "dt = {} and skin = {} must be positive",
                params.dt, params.skin
            )));
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(params.threads.max(1))
            .build()
            .map_err(|e| DemError::Setup(e.to_string()))?;
        let pool = std::sync::Arc::new(pool);
        let n = state.len();
        let faces = walls::faces(&params.container);
        let blade = params.blade.map(|_| BladeState::default());
        let mut sim = Self {
            nbr: Neighbor::new(params.skin, state.max_radius()),
            faces,
            wall_hist: vec![[0.0; 3]; n * MAX_FACES],
            blade,
            blade_hist: vec![[0.0; 3]; n],
            step: 0,
            t0,
            counters: Counters::default(),
            wall_mask: Vec::new(),
            grain_scratch: vec![(0.0, 0.0, false); n],
            pair_max_overlap: 0.0,
            near_walls: 0,
            every_face: false,
            kick: Vec::new(),
            perm: Vec::new(),
            inv: Vec::new(),
            buf3: Vec::new(),
            buf1: Vec::new(),
            buf_id: Vec::new(),
            pool,
            params,
            state,
        };
        sim.nbr.rebuild(&sim.state.x);
        sim.update_wall_mask();
        integrate::coefficients(&sim.state, sim.params.dt, &mut sim.kick);
        sim.compute_forces(false);
        Ok(sim)
    }

    /// Test every wall face for every grain each step (`true`) instead of only the faces a
    /// grain can reach before the next list rebuild (the default). The results are the same
    /// bit for bit; this is for checking that.
    pub fn set_every_face(&mut self, on: bool) {
        self.every_face = on;
        self.update_wall_mask();
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.t0 + self.step as f64 * self.params.dt
    }

    /// Recompute forces for the current state without updating histories (after restoring a
    /// checkpoint the stored forces are used instead; this is for setups).
    pub fn setup_forces(&mut self) {
        self.compute_forces(false);
    }

    /// Advance `n` steps.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        let pool = self.pool.clone();
        pool.install(|| {
            for _ in 0..n {
                self.advance_inner()?;
            }
            Ok(())
        })
    }

    /// One velocity-Verlet step.
    pub fn advance(&mut self) -> Result<(), DemError> {
        self.run(1)
    }

    /// One step: initial half kick and drift (zeroing forces, checking the skin), list
    /// rebuild when needed, pair forces, then per grain walls, blade, gravity and the final
    /// half kick, then the guards.
    fn advance_inner(&mut self) -> Result<(), DemError> {
        let dt = self.params.dt;
        let mut t = Instant::now();
        let moved = integrate::initial(
            &mut self.state,
            &self.kick,
            &self.nbr.x_ref,
            self.params.skin,
            dt,
        );
        if let Some(b) = self.blade.as_mut() {
            let inertia = self.params.blade.map_or(1.0, |p| p.inertia);
            b.omega += 0.5 * dt * b.torque / inertia;
            b.theta += dt * b.omega;
        }
        self.step += 1;
        Counters::lap(&mut self.counters.integrate, &mut t);
        if moved {
            if self.params.reorder {
                self.reorder();
                integrate::coefficients(&self.state, dt, &mut self.kick);
            }
            self.nbr.rebuild(&self.state.x);
            self.update_wall_mask();
        }
        Counters::lap(&mut self.counters.neighbor, &mut t);
        self.pair_forces(true);
        Counters::lap(&mut self.counters.pairs, &mut t);
        let bad = self.grain_forces(true, true);
        if let Some(b) = self.blade.as_mut() {
            let inertia = self.params.blade.map_or(1.0, |p| p.inertia);
            b.omega += 0.5 * dt * b.torque / inertia;
        }
        Counters::lap(&mut self.counters.grains, &mut t);
        let r = self.check_guards(bad);
        Counters::lap(&mut self.counters.guards, &mut t);
        self.counters.steps += 1;
        r
    }

    /// Forces and torques of the current state from zero (setup: no kick, `update` as given).
    fn compute_forces(&mut self, update: bool) {
        let pool = self.pool.clone();
        pool.install(|| {
            for a in [&mut self.state.f, &mut self.state.torque] {
                a.iter_mut().for_each(|v| *v = [0.0; 3]);
            }
            self.pair_forces(update);
            self.grain_forces(update, false);
        });
    }

    /// Add the grain-grain forces and torques (see [`pairs`]).
    fn pair_forces(&mut self, update: bool) {
        let s = &mut self.state;
        let g = pairs::Grains {
            x: &s.x,
            v: &s.v,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
        };
        let st = pairs::pass(
            &mut self.nbr,
            g,
            &mut s.f,
            &mut s.torque,
            &self.params.pair,
            self.params.dt,
            update,
        );
        self.pair_max_overlap = st.max_overlap;
        self.counters.contacts += st.contacts;
        self.counters.listed_pairs += self.nbr.pairs.len() as u64;
        self.counters.near_walls += self.near_walls;
    }

    /// Per grain, after the pair forces: the walls it may touch (its [`walls::near_mask`]),
    /// the blade, gravity, then (`kick`) the final half kick; sets the per-grain guard scratch
    /// and the blade torque. Returns whether some grain is non-finite, outside the container or
    /// over the overlap limit at a wall.
    fn grain_forces(&mut self, update: bool, kick: bool) -> bool {
        let p = &self.params;
        let dt = p.dt;
        let time = self.time();
        let wall_law = p.wall;
        let lever_c = p.wall_lever_overlap;
        let zw = p.drive.wall_z(time);
        let vw = [0.0, 0.0, p.drive.wall_vz(time)];
        let geff = p.drive.g_eff(time);
        let faces = &self.faces;
        let container = p.container;
        let margin = p.guards.escape_margin;
        let floor_top = container.floor_top();
        let r_out2 = (container.radius + margin).powi(2);
        let blade = self.blade.map(|b| (b, p.blade.expect("blade params")));
        let lim = p.guards.max_overlap_fraction * 2.0 * self.state.max_radius();
        let State {
            x,
            v,
            omega,
            radius,
            mass,
            f: forces,
            torque: torques,
            ..
        } = &mut self.state;
        let (x, radius, mass, wall_mask, kc) = (&*x, &*radius, &*mass, &self.wall_mask, &self.kick);
        let wc = WallCtx {
            faces,
            law: wall_law,
            lever_c,
            zw,
            vw,
            dt,
            update,
        };
        #[allow(clippy::too_many_arguments)]
        let body = |i: usize,
                    v: &mut V3,
                    w: &mut V3,
                    f: &mut V3,
                    tq: &mut V3,
                    wh: &mut [V3],
                    bh: &mut V3,
                    scratch: &mut (f64, f64, bool)|
         -> bool {
            let mut fi = *f;
            let mut ti = *tq;
            let (ri, mi) = (radius[i], mass[i]);
            let pc = [x[i][0], x[i][1], x[i][2] - zw];
            let wr = scale(*w, ri);
            let mut wall_max: f64 = 0.0;
            let mask = wall_mask[i];
            if mask != 0 {
                wall_max = wc.walls(mask, pc, *v, wr, ri, mi, wh, &mut fi, &mut ti);
            }
            let mut btz = 0.0;
            if let Some(bl) = &blade {
                let (t, d) = wc.blade(bl, x[i], *v, wr, ri, mi, bh, &mut fi, &mut ti);
                btz = t;
                wall_max = wall_max.max(d);
            }
            fi[2] += mi * geff;
            *f = fi;
            *tq = ti;
            let finite = x[i].iter().chain(v.iter()).all(|a| a.is_finite());
            let rho2 = pc[0] * pc[0] + pc[1] * pc[1];
            let outside = (container.side_and_lid
                && (rho2 > r_out2 || pc[2] > container.height + margin))
                || (container.has_floor
                    && pc[2] < floor_top - margin
                    && pc[2] < container.floor_at(rho2.sqrt()) - margin);
            if kick {
                integrate::kick(v, w, fi, ti, kc[i]);
            }
            let bad = !finite || outside;
            *scratch = (wall_max, btz, bad);
            bad || wall_max > lim
        };
        // each grain writes only its own slots: the split among threads does not matter;
        // rayon splits fixed chunks, the loop inside a chunk is plain code
        const C: usize = integrate::CHUNK;
        let bad = (
            v.par_chunks_mut(C),
            omega.par_chunks_mut(C),
            forces.par_chunks_mut(C),
            torques.par_chunks_mut(C),
            self.wall_hist.par_chunks_mut(C * MAX_FACES),
            self.blade_hist.par_chunks_mut(C),
            self.grain_scratch.par_chunks_mut(C),
        )
            .into_par_iter()
            .enumerate()
            .map(|(c, (v, w, f, t, wh, bh, sc))| {
                let mut bad = false;
                for (k, whk) in wh.chunks_mut(MAX_FACES).enumerate() {
                    bad |= body(
                        c * C + k,
                        &mut v[k],
                        &mut w[k],
                        &mut f[k],
                        &mut t[k],
                        whk,
                        &mut bh[k],
                        &mut sc[k],
                    );
                }
                bad
            })
            .reduce(|| false, |a, b| a || b);
        if let Some(b) = self.blade.as_mut() {
            b.torque = self.grain_scratch.iter().map(|s| s.1).sum();
        }
        bad
    }

    /// Recompute which faces each grain may touch until the next rebuild, from the list's
    /// reference positions with the walls at rest; a grain moves at most skin/2 from them and
    /// the walls at most the drive amplitude (lab frame) from rest. The histories of faces a
    /// grain cannot touch are zeroed (they are not touching now, so the contact law would
    /// zero them too).
    fn update_wall_mask(&mut self) {
        let p = &self.params;
        let amp = match p.drive.frame {
            crate::dem::params::Frame::Lab => p.drive.amplitude.abs(),
            crate::dem::params::Frame::Container => 0.0,
        };
        let margin = (0.5 * p.skin + amp) * 1.001;
        let s = &self.state;
        let n = s.len();
        self.wall_mask.clear();
        for i in 0..n {
            let xr = self.nbr.x_ref.get(i).copied().unwrap_or(s.x[i]);
            let m = if self.every_face {
                u8::MAX
            } else {
                walls::near_mask(&self.faces, xr, s.radius[i], margin)
            };
            for (k, h) in self.wall_hist[i * MAX_FACES..(i + 1) * MAX_FACES]
                .iter_mut()
                .enumerate()
            {
                if m & (1 << k) == 0 {
                    *h = [0.0; 3];
                }
            }
            self.wall_mask.push(m);
        }
        self.near_walls = self.wall_mask.iter().filter(|&&m| m != 0).count() as u64;
    }

    /// Guard rails, from the flags of the force pass: overlap beyond the allowed fraction of
    /// the diameter, a non-finite position or velocity, a grain outside the container (by more
    /// than the escape margin). Reports the first grain in index order; `bad` says whether the
    /// grain pass flagged one, and the pair pass's largest overlap is checked here.
    fn check_guards(&self, bad: bool) -> Result<(), DemError> {
        let s = &self.state;
        let lim = self.params.guards.max_overlap_fraction * 2.0 * s.max_radius();
        if !bad && self.pair_max_overlap <= lim {
            return Ok(());
        }
        // slow path: per-grain overlaps to find the first offending grain
        let mut pair_max = Vec::new();
        let g = pairs::Grains {
            x: &s.x,
            v: &s.v,
            omega: &s.omega,
            radius: &s.radius,
            mass: &s.mass,
        };
        pairs::max_overlap_per_grain(&self.nbr, g, &mut pair_max);
        let overlap = |i: usize| pair_max[i].max(self.grain_scratch[i].0);
        let Some(i) = (0..s.len()).position(|i| overlap(i) > lim || self.grain_scratch[i].2) else {
            return Ok(());
        };
        let x = s.x[i];
        let reason = if !x.iter().chain(s.v[i].iter()).all(|a| a.is_finite()) {
            "non-finite position or velocity".to_string()
        } else if self.grain_scratch[i].2 {
            "left the container".to_string()
        } else {
            format!("overlap {:.3e} m exceeds {:.3e} m", overlap(i), lim)
        };
        Err(DemError::Guard {
            step: self.step,
            time: self.time(),
            grain: s.id[i],
            position: x,
            reason,
        })
    }

    /// Sort the grains by the cell of the pair-list grid they are in (see
    /// [`Neighbor::cell_order`]), keeping their ids, and carry every per-grain array and the
    /// pair histories over. Pairs whose orientation flips (new i > new j) get their history
    /// negated, which is exact: the contact law is odd under exchanging the two grains.
    fn reorder(&mut self) {
        let n = self.state.len();
        if n < 2 {
            return;
        }
        let mut perm = std::mem::take(&mut self.perm);
        self.nbr.cell_order(&self.state.x, &mut perm);
        // perm[new] = old
        fn apply<T: Copy>(v: &mut [T], perm: &[u32], width: usize, buf: &mut Vec<T>) {
            buf.clear();
            buf.extend(perm.iter().flat_map(|&o| {
                let o = o as usize * width;
                v[o..o + width].iter().copied()
            }));
            v.copy_from_slice(buf);
        }
        let s = &mut self.state;
        let b3 = &mut self.buf3;
        for a in [
            &mut s.x,
            &mut s.v,
            &mut s.omega,
            &mut s.f,
            &mut s.torque,
            &mut self.blade_hist,
        ] {
            apply(a, &perm, 1, b3);
        }
        apply(&mut self.wall_hist, &perm, MAX_FACES, b3);
        apply(&mut s.radius, &perm, 1, &mut self.buf1);
        apply(&mut s.mass, &perm, 1, &mut self.buf1);
        apply(&mut s.id, &perm, 1, &mut self.buf_id);
        self.inv.clear();
        self.inv.resize(n, 0);
        for (new, &old) in perm.iter().enumerate() {
            self.inv[old as usize] = new as u32;
        }
        self.nbr.renumber(&self.inv);
        self.perm = perm;
    }

    /// Total angular momentum about the origin: sum m r x v + I w [kg m^2/s].
    pub fn angular_momentum(&self) -> V3 {
        let s = &self.state;
        let mut l = [0.0; 3];
        for i in 0..s.len() {
            let orb = scale(cross(s.x[i], s.v[i]), s.mass[i]);
            let spin = scale(
                s.omega[i],
                super::state::INERTIA_SPHERE * s.mass[i] * s.radius[i] * s.radius[i],
            );
            l = add(l, add(orb, spin));
        }
        l
    }

    /// Kinetic energy, translational plus rotational [J] (`State::kinetic_energy` in the frame of
    /// the simulation).
    pub fn kinetic_energy(&self) -> f64 {
        self.state.kinetic_energy(0.0)
    }

    /// Rebuild the derived per-grain data after a checkpoint restore (wall masks from the
    /// restored reference positions, scratch sized to the grains).
    pub(crate) fn resize_scratch(&mut self) {
        self.grain_scratch
            .resize(self.state.len(), (0.0, 0.0, false));
        self.update_wall_mask();
        integrate::coefficients(&self.state, self.params.dt, &mut self.kick);
    }
}

/// Constants of the wall and blade contacts of one force pass.
struct WallCtx<'a> {
    faces: &'a [Face],
    law: ContactLaw,
    /// Torque lever R - lever_c delta at walls.
    lever_c: f64,
    /// Wall displacement and velocity (lab frame; 0 in the container frame).
    zw: f64,
    vw: V3,
    dt: f64,
    update: bool,
}

impl WallCtx<'_> {
    /// Contacts of grain (radius ri, mass mi, velocity v, R w = wr, container-frame centre
    /// pc) with the faces in `mask`, added to `fi`/`ti`; the histories of faces it does not
    /// touch are zeroed. Returns the largest overlap (0 when none). Out of line: most grains
    /// are near no wall.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn walls(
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
    fn blade(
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

//! The simulation: grains, walls, blade and the ordered stages of one step
//! (integrate -> neighbour check -> pair forces -> per-grain reduction with walls, blade and
//! gravity -> final kick -> guards).

use super::blade::{self, BladeState};
use super::contact::{self, Geometry};
use super::counters::Counters;
use super::integrate;
use super::neighbor::Neighbor;
use super::params::Params;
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

/// Mutable per-grain slots of the force pass: force, torque, wall histories, blade history,
/// scratch (largest overlap, blade torque, guard flag).
type GrainSlots<'a> = (
    &'a mut V3,
    &'a mut V3,
    &'a mut [V3],
    &'a mut V3,
    &'a mut (f64, f64, bool),
);

/// Force output of one pair slot.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairOut {
    /// Force on i (j gets -f).
    pub f: V3,
    /// Torques on i and on j.
    pub t: [V3; 2],
    /// Overlap (0 when not touching).
    pub delta: f64,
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
    pair_out: Vec<PairOut>,
    /// Per grain: largest overlap (pairs, walls, blade), blade torque contribution, and
    /// whether its position or velocity is non-finite or it left the container.
    grain_scratch: Vec<(f64, f64, bool)>,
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
            pair_out: Vec::new(),
            grain_scratch: vec![(0.0, 0.0, false); n],
            pool,
            params,
            state,
        };
        sim.nbr.rebuild(&sim.state.x);
        sim.compute_forces(false);
        Ok(sim)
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

    fn advance_inner(&mut self) -> Result<(), DemError> {
        let dt = self.params.dt;
        let mut t = Instant::now();
        integrate::initial(&mut self.state, dt);
        if let Some(b) = self.blade.as_mut() {
            let inertia = self.params.blade.map_or(1.0, |p| p.inertia);
            b.omega += 0.5 * dt * b.torque / inertia;
            b.theta += dt * b.omega;
        }
        self.step += 1;
        Counters::lap(&mut self.counters.integrate, &mut t);
        if self.nbr.needs_rebuild(&self.state.x) {
            if self.params.reorder {
                self.reorder();
            }
            self.nbr.rebuild(&self.state.x);
        }
        Counters::lap(&mut self.counters.neighbor, &mut t);
        self.compute_forces_timed(true, &mut t);
        integrate::final_kick(&mut self.state, dt);
        if let Some(b) = self.blade.as_mut() {
            let inertia = self.params.blade.map_or(1.0, |p| p.inertia);
            b.omega += 0.5 * dt * b.torque / inertia;
        }
        Counters::lap(&mut self.counters.integrate, &mut t);
        let r = self.check_guards();
        Counters::lap(&mut self.counters.guards, &mut t);
        self.counters.steps += 1;
        r
    }

    fn compute_forces(&mut self, update: bool) {
        let mut t = Instant::now();
        let pool = self.pool.clone();
        pool.install(|| self.compute_forces_timed(update, &mut t));
    }

    fn compute_forces_timed(&mut self, update: bool, t: &mut Instant) {
        let p = &self.params;
        let dt = p.dt;
        let time = self.time();
        let s = &self.state;
        // ---- pair forces, one slot per listed pair
        self.pair_out
            .resize(self.nbr.pairs.len(), PairOut::default());
        let law = p.pair;
        self.nbr
            .pairs
            .par_iter()
            .zip(self.nbr.hist.par_iter_mut())
            .zip(self.pair_out.par_iter_mut())
            .with_min_len(256)
            .for_each(|((pr, xi), out)| {
                let (i, j) = (pr[0] as usize, pr[1] as usize);
                let d = sub(s.x[i], s.x[j]);
                let rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let (ri, rj) = (s.radius[i], s.radius[j]);
                let radsum = ri + rj;
                if rsq >= radsum * radsum {
                    *xi = [0.0; 3];
                    *out = PairOut::default();
                    return;
                }
                let r = rsq.sqrt();
                let n = scale(d, 1.0 / r);
                let delta = radsum - r;
                let (mi, mj) = (s.mass[i], s.mass[j]);
                let g = Geometry {
                    n,
                    delta,
                    r_eff: ri * rj / radsum,
                    m_eff: mi * mj / (mi + mj),
                };
                let vr = sub(s.v[i], s.v[j]);
                let wr = add(scale(s.omega[i], ri), scale(s.omega[j], rj));
                let cf = contact::evaluate(&law, &g, vr, wr, xi, dt, update);
                *out = PairOut {
                    f: cf.force,
                    t: [
                        contact::torque(n, cf.tangential, ri - 0.5 * delta),
                        contact::torque(n, cf.tangential, rj - 0.5 * delta),
                    ],
                    delta,
                };
            });
        Counters::lap(&mut self.counters.pairs, t);
        // ---- per grain: sum pair slots in fixed order, walls, blade, gravity
        let wall_law = p.wall;
        let lever_c = p.wall_lever_overlap;
        let zw = p.drive.wall_z(time);
        let vw = [0.0, 0.0, p.drive.wall_vz(time)];
        let geff = p.drive.g_eff(time);
        let faces = &self.faces;
        let container = p.container;
        let margin = p.guards.escape_margin;
        let floor_top = container.floor_top();
        let pair_out = &self.pair_out;
        let csr_start = &self.nbr.csr_start;
        let seg_start = &self.nbr.seg_start;
        let csr = &self.nbr.csr;
        let blade = self.blade.map(|b| (b, p.blade.expect("blade params")));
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
        let (x, v, omega, radius, mass) = (&*x, &*v, &*omega, &*radius, &*mass);
        let body = |(i, (f, tq, wh, bh, scratch)): (usize, GrainSlots<'_>)| {
            let mut fi = [0.0; 3];
            let mut ti = [0.0; 3];
            let mut dmax: f64 = 0.0;
            // own pairs (contiguous, i side), then those where this grain is j
            for o in &pair_out[seg_start[i] as usize..seg_start[i + 1] as usize] {
                dmax = dmax.max(o.delta);
                fi = add(fi, o.f);
                ti = add(ti, o.t[0]);
            }
            for &k in &csr[csr_start[i] as usize..csr_start[i + 1] as usize] {
                let o = &pair_out[k as usize];
                dmax = dmax.max(o.delta);
                fi = sub(fi, o.f);
                ti = add(ti, o.t[1]);
            }
            let (ri, mi) = (radius[i], mass[i]);
            let pc = [x[i][0], x[i][1], x[i][2] - zw];
            let vr = sub(v[i], vw);
            let wr = scale(omega[i], ri);
            let mut wall_max = dmax;
            let rho2 = pc[0] * pc[0] + pc[1] * pc[1];
            let finite = x[i].iter().chain(v[i].iter()).all(|a| a.is_finite());
            let outside = (container.side_and_lid
                && (rho2 > (container.radius + margin).powi(2)
                    || pc[2] > container.height + margin))
                || (container.has_floor
                    && pc[2] < floor_top - margin
                    && pc[2] < container.floor_at(rho2.sqrt()) - margin);
            for (k, face) in faces.iter().enumerate() {
                match face.hit(pc, ri) {
                    Some((n, delta)) => {
                        let g = Geometry {
                            n,
                            delta,
                            r_eff: ri,
                            m_eff: mi,
                        };
                        let cf = contact::evaluate(&wall_law, &g, vr, wr, &mut wh[k], dt, update);
                        fi = add(fi, cf.force);
                        ti = add(ti, contact::torque(n, cf.tangential, ri - lever_c * delta));
                        wall_max = wall_max.max(delta);
                    }
                    None => wh[k] = [0.0; 3],
                }
            }
            let mut btz = 0.0;
            if let Some((b, bp)) = blade {
                match blade::hit(&bp, b.theta, zw, x[i], ri) {
                    Some((q, n, delta)) => {
                        let vb = add(vw, cross([0.0, 0.0, b.omega], [q[0], q[1], 0.0]));
                        let g = Geometry {
                            n,
                            delta,
                            r_eff: ri,
                            m_eff: mi,
                        };
                        let cf =
                            contact::evaluate(&wall_law, &g, sub(v[i], vb), wr, bh, dt, update);
                        fi = add(fi, cf.force);
                        // lever R - delta: the contact point q on the rigid blade, where the
                        // reaction acts, so L_z of grains + blade is conserved exactly
                        ti = add(ti, contact::torque(n, cf.tangential, ri - delta));
                        btz = -(q[0] * cf.force[1] - q[1] * cf.force[0]);
                        wall_max = wall_max.max(delta);
                    }
                    None => *bh = [0.0; 3],
                }
            }
            fi[2] += mi * geff;
            *f = fi;
            *tq = ti;
            *scratch = (wall_max, btz, !finite || outside);
        };
        if rayon::current_num_threads() > 1 {
            (
                forces.par_iter_mut(),
                torques.par_iter_mut(),
                self.wall_hist.par_chunks_mut(MAX_FACES),
                self.blade_hist.par_iter_mut(),
                self.grain_scratch.par_iter_mut(),
            )
                .into_par_iter()
                .enumerate()
                .with_min_len(256)
                .for_each(body);
        } else {
            forces
                .iter_mut()
                .zip(torques.iter_mut())
                .zip(self.wall_hist.chunks_mut(MAX_FACES))
                .zip(self.blade_hist.iter_mut())
                .zip(self.grain_scratch.iter_mut())
                .enumerate()
                .for_each(|(i, ((((f, tq), wh), bh), sc))| body((i, (f, tq, wh, bh, sc))));
        }
        if let Some(b) = self.blade.as_mut() {
            b.torque = self.grain_scratch.iter().map(|s| s.1).sum();
        }
        Counters::lap(&mut self.counters.grains, t);
    }

    /// Guard rails, from the per-grain flags of the force pass: overlap beyond the allowed
    /// fraction of the diameter, a non-finite position or velocity, a grain outside the
    /// container (by more than the escape margin). Reports the first grain in index order.
    fn check_guards(&self) -> Result<(), DemError> {
        let s = &self.state;
        let lim = self.params.guards.max_overlap_fraction * 2.0 * s.max_radius();
        let Some(i) = self.grain_scratch.iter().position(|g| g.0 > lim || g.2) else {
            return Ok(());
        };
        let x = s.x[i];
        let reason = if !x.iter().chain(s.v[i].iter()).all(|a| a.is_finite()) {
            "non-finite position or velocity".to_string()
        } else if self.grain_scratch[i].2 {
            "left the container".to_string()
        } else {
            format!(
                "overlap {:.3e} m exceeds {:.3e} m",
                self.grain_scratch[i].0, lim
            )
        };
        Err(DemError::Guard {
            step: self.step,
            time: self.time(),
            grain: s.id[i],
            position: x,
            reason,
        })
    }

    /// Sort the grains by the cell (z, y, x order, cells of the pair-list size) they are in,
    /// keeping their ids, and carry every per-grain array and the pair histories over. Pairs
    /// whose orientation flips (new i > new j) get their history negated, which is exact: the
    /// contact law is odd under exchanging the two grains.
    fn reorder(&mut self) {
        let n = self.state.len();
        if n < 2 {
            return;
        }
        let perm = self.nbr.cell_order(&self.state.x);
        // perm[new] = old
        let s = &mut self.state;
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32], buf: &mut Vec<T>) {
            buf.clear();
            buf.extend(perm.iter().map(|&o| v[o as usize]));
            std::mem::swap(v, buf);
        }
        let mut b3: Vec<V3> = Vec::with_capacity(n);
        apply(&mut s.x, &perm, &mut b3);
        apply(&mut s.v, &perm, &mut b3);
        apply(&mut s.omega, &perm, &mut b3);
        apply(&mut s.f, &perm, &mut b3);
        apply(&mut s.torque, &perm, &mut b3);
        apply(&mut self.blade_hist, &perm, &mut b3);
        let mut b1: Vec<f64> = Vec::with_capacity(n);
        apply(&mut s.radius, &perm, &mut b1);
        apply(&mut s.mass, &perm, &mut b1);
        let mut bid: Vec<u64> = Vec::with_capacity(n);
        apply(&mut s.id, &perm, &mut bid);
        let wh: Vec<V3> = perm
            .iter()
            .flat_map(|&o| {
                self.wall_hist[o as usize * MAX_FACES..(o as usize + 1) * MAX_FACES]
                    .iter()
                    .copied()
            })
            .collect();
        self.wall_hist = wh;
        let mut inv = vec![0u32; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        self.nbr.renumber(&inv);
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

    /// Kinetic energy, translational plus rotational [J].
    pub fn kinetic_energy(&self) -> f64 {
        let s = &self.state;
        (0..s.len())
            .map(|i| {
                let v2 = s.v[i].iter().map(|a| a * a).sum::<f64>();
                let w2 = s.omega[i].iter().map(|a| a * a).sum::<f64>();
                0.5 * s.mass[i] * v2
                    + 0.5 * super::state::INERTIA_SPHERE * s.mass[i] * s.radius[i].powi(2) * w2
            })
            .sum()
    }

    /// Replace internal buffers after a checkpoint restore (pair slots sized to the list).
    pub(crate) fn resize_scratch(&mut self) {
        self.pair_out
            .resize(self.nbr.pairs.len(), PairOut::default());
        self.grain_scratch
            .resize(self.state.len(), (0.0, 0.0, false));
    }
}

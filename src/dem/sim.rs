//! The simulation: grains, walls, blade and the ordered stages of one step
//! (initial kick and drift with the skin check -> list rebuild when needed -> pair forces
//! (Newton's third law, [`pairs`]) -> per grain: walls near it, blade, gravity, final kick
//! -> guards). Within a run the final kick of one step and the initial kick and drift of the
//! next are one sweep over the grains ([`grains`]); parallel stages run on a [`Team`].

use super::blade::{self, BladeState, SPHERE_SLOTS};
use super::checkpoint;
use super::counters::Counters;
use super::grains::{self, Flags, WallCtx};
use super::integrate;
use super::neighbor::Neighbor;
use super::pairs;
use super::params::{ConeHistory, Params};
use super::state::{permute, PermuteBuffers, State};
use super::team::{self, Disjoint, Team};
use super::vec3::{add, all_finite, cross, scale, V3};
use super::walls::{self, Face, MAX_FACES};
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

/// Fewest grains per thread: a smaller bed runs on fewer threads than asked for (the stages
/// of a step of 500 grains take a few microseconds, comparable to a fork-join). The results
/// do not depend on the number of threads.
pub const GRAINS_PER_THREAD: usize = 1000;

/// Steps between two snapshots of a run (see [`Simulation::run`]): at N = 2600 a snapshot
/// (~1 MB) costs about as much as a few steps, and a replay at most this many steps.
pub const SNAPSHOT_EVERY: u64 = 1 << 14;

/// The checkpoint tag of snapshots.
const SNAPSHOT_TAG: &str = "snapshot";

/// A checkpoint in memory of a whole step of the run, with the parameters it ran under.
struct Snapshot {
    step: u64,
    bytes: Vec<u8>,
    params: Params,
}

impl Snapshot {
    fn of(sim: &Simulation) -> Self {
        Self {
            step: sim.step,
            bytes: checkpoint::encode(sim, SNAPSHOT_TAG, &[]),
            params: sim.params.clone(),
        }
    }
}

/// How a run of steps stopped at a guard: at its last step (the state is that step's), or in
/// the middle (the state advanced in place into the next step).
enum Trip {
    AtEnd,
    Midway,
}

/// Wrapping sum of words, each mixed with its position (x ^ i), so that a change of any word,
/// or two words swapped, changes it (a cheap test of a state changed between runs, not a
/// hash: an xor and an add per word, four lanes at a time).
#[derive(Default)]
struct Digest {
    sum: u64,
    at: u64,
}

impl Digest {
    fn word(&mut self, w: u64) {
        self.sum = self.sum.wrapping_add(w ^ self.at);
        self.at += 1;
    }
    fn words(&mut self, a: &[f64]) {
        let quads = a.chunks_exact(4);
        let rest = quads.remainder();
        let mut acc = [0u64; 4];
        let mut at = [0, 1, 2, 3].map(|l| self.at + l);
        for q in quads {
            for l in 0..4 {
                acc[l] = acc[l].wrapping_add(q[l].to_bits() ^ at[l]);
                at[l] += 4;
            }
        }
        self.at += (a.len() - rest.len()) as u64;
        for x in acc {
            self.sum = self.sum.wrapping_add(x);
        }
        for x in rest {
            self.word(x.to_bits());
        }
    }
    fn finish(&self) -> u64 {
        self.sum ^ self.at
    }
}

/// `v` with one slot per member of `team` (kept once sized).
fn member_slots<'a>(
    v: &'a mut Vec<std::time::Duration>,
    team: &Team,
) -> &'a mut [std::time::Duration] {
    v.resize(team.threads(), std::time::Duration::ZERO);
    v
}

/// The grains `lo..hi` of member `m` of a team of `members` in the per-grain stages: those of
/// its pair blocks (`starts`, [`pairs::member_starts`]; in its core's cache from the pair
/// pass), cut at multiples of [`grains::CHUNK`], or before the first list build equal shares.
fn member_grains(starts: Option<&[usize]>, n: usize, members: usize, m: usize) -> (usize, usize) {
    match starts {
        Some(st) => {
            let cut = |k: usize| (st[k].div_ceil(grains::CHUNK) * grains::CHUNK).min(n);
            (cut(m), cut(m + 1))
        }
        None => team::share(n, grains::CHUNK, members, m),
    }
}

/// Blade history slots per grain ([`super::params::BladeParams::slots`]; one without a blade).
pub fn blade_slots(p: &Params) -> usize {
    p.blade.map_or(1, |b| b.slots())
}

/// Sphere id slots per grain ([`super::params::BladeParams::sphere_slots`]; none without a
/// blade).
pub fn sphere_slots(p: &Params) -> usize {
    p.blade.map_or(0, |b| b.sphere_slots())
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
    /// Blade contact history, [`Simulation::blade_slots`] per grain.
    pub blade_hist: Vec<V3>,
    /// With a blade of spheres: the sphere of each slot of `blade_hist` (1 + its index, 0 for
    /// none); empty otherwise.
    pub blade_ids: Vec<u16>,
    /// Steps done; the time is t0 + step dt.
    pub step: u64,
    pub t0: f64,
    pub counters: Counters,
    /// Per grain: the faces it may touch until the next inner-list build (bit k: face k),
    /// from [`walls::near_mask`] at the inner list's positions (see `update_wall_mask`).
    wall_mask: Vec<u8>,
    /// Per grain: the faces it may touch until the next outer-list build, from
    /// [`walls::near_mask`] at the outer list's positions with the margin of the inner masks
    /// plus skin/2 (see `update_wall_mask`); and the outer build (`nbr.builds`) it is of.
    wall_outer: Vec<u8>,
    wall_outer_at: Option<u64>,
    /// The grains with a non-zero outer mask, in index order.
    wall_outer_near: Vec<u32>,
    /// The grains with a non-zero wall mask, in index order.
    wall_near: Vec<u32>,
    /// A checkpoint of an earlier whole step of this run, from which a guard that trips in
    /// the middle of a step (after the state was advanced in place) replays to that step.
    snapshot: Option<Snapshot>,
    /// [`Simulation::digest`] of the state the last `run` left: one that differs at the next
    /// `run` was changed in between, and the snapshot no longer leads to it.
    exit_digest: u64,
    /// Steps between snapshots.
    snapshot_every: u64,
    /// Blade torque partials, one per [`grains::CHUNK`] grains.
    blade_partials: Vec<f64>,
    /// Per member: its wall contacts awaiting their law ([`grains::WallBatch`]; each on its
    /// own cache lines, as a member writes its batch's count at every contact).
    wall_batches: Vec<team::Line<grains::WallBatch>>,
    /// Largest pair overlap of the last force pass.
    pair_max_overlap: f64,
    /// The largest grain radius, fixed at [`Simulation::new`] (as the neighbour cutoff is).
    max_radius: f64,
    /// Per grain: the half-kick factors of [`integrate::coefficients`].
    kick: Vec<[f64; 2]>,
    /// The factors and the mass of every grain when all are equal (a bed of equal spheres).
    equal: Option<([f64; 2], f64)>,
    /// Per grain: 0 when its force and torque are +0 (the pair pass and the wall and blade
    /// contacts set it, the drift clears it: [`super::drift::Arrays::loaded`]); all set at
    /// the start of every run, so that forces put into the state between runs are read.
    loaded: Vec<u8>,
    /// Grains with a non-zero wall mask.
    near_walls: u64,
    /// Test every face for every grain (no wall culling; for verification).
    every_face: bool,
    /// The drift reads and zeroes every grain's force and torque and its own factors (no
    /// skipping of force-free grains, no factors shared by equal grains; for verification).
    full_drift: bool,
    /// The drift four grains at a time even where the CPU has AVX-512F (for verification;
    /// the pair law's the same in `nbr.four_lanes`).
    four_lanes: bool,
    /// Buffers of the grain re-sort.
    perm: Vec<u32>,
    sort_bufs: PermuteBuffers,
    team: std::sync::Arc<Team>,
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
        // below about a thousand grains per thread the stages are too short to share
        let threads = params.threads.min(state.len() / GRAINS_PER_THREAD).max(1);
        let team = Team::new(threads).map_err(|e| DemError::Setup(e.to_string()))?;
        let team = std::sync::Arc::new(team);
        let n = state.len();
        let faces = walls::faces(&params.container);
        let blade = params.blade.map(|_| BladeState::default());
        let mut sim = Self {
            nbr: Neighbor::new(params.skin, state.max_radius()),
            faces,
            wall_hist: vec![[0.0; 3]; n * MAX_FACES],
            blade,
            blade_hist: vec![[0.0; 3]; n * blade_slots(&params)],
            blade_ids: vec![0; n * sphere_slots(&params)],
            step: 0,
            t0,
            counters: Counters::default(),
            wall_mask: Vec::new(),
            wall_outer: Vec::new(),
            wall_outer_at: None,
            wall_outer_near: Vec::new(),
            wall_near: Vec::new(),
            snapshot: None,
            exit_digest: 0,
            snapshot_every: SNAPSHOT_EVERY,
            blade_partials: vec![0.0; n.div_ceil(grains::CHUNK)],
            wall_batches: Vec::new(),
            pair_max_overlap: 0.0,
            max_radius: state.max_radius(),
            near_walls: 0,
            every_face: false,
            full_drift: false,
            four_lanes: false,
            kick: Vec::new(),
            equal: None,
            loaded: vec![1; n],
            perm: Vec::new(),
            sort_bufs: PermuteBuffers::default(),
            team,
            params,
            state,
        };
        sim.nbr.rebuild(&sim.team, &sim.state.x);
        sim.update_wall_mask(false);
        sim.equal = integrate::coefficients(&sim.state, sim.params.dt, &mut sim.kick);
        sim.compute_forces(false);
        Ok(sim)
    }

    /// Test every wall face for every grain each step (`true`) instead of only the faces a
    /// grain can reach before the next list rebuild (the default). The results are the same
    /// bit for bit; this is for checking that.
    pub fn set_every_face(&mut self, on: bool) {
        self.every_face = on;
        self.update_wall_mask(false);
    }

    /// Test every listed pair at every step (`true`) instead of the inner list of pairs near
    /// contact (the default). The results are the same bit for bit; this is for checking that.
    pub fn set_full_pair_scan(&mut self, on: bool) {
        self.nbr.full_scan = on;
    }

    /// Evaluate the grain-grain and the wall contact law one contact at a time (`true`)
    /// instead of four at a time where the CPU has AVX2 (the default). The results are the
    /// same bit for bit; this is for checking that.
    pub fn set_scalar_contact_law(&mut self, on: bool) {
        self.nbr.scalar_law = on;
    }

    /// Test the listed pairs' distances one pair at a time (`true`) instead of four at a time
    /// where the CPU has AVX2 (the default). The same pairs are selected, so the results are
    /// the same bit for bit; this is for checking that.
    pub fn set_scalar_pair_filter(&mut self, on: bool) {
        self.nbr.scalar_filter = on;
    }

    /// Drift every grain with its force, torque and factors read from their arrays (`true`)
    /// instead of skipping the force-free grains and using the one set of factors of equal
    /// grains (the default). The results are the same bit for bit; this is for checking that.
    pub fn set_full_drift(&mut self, on: bool) {
        self.full_drift = on;
    }

    /// Drift four grains at a time and evaluate the pair contact law for four contacts at a
    /// time (AVX2, `true`) instead of eight (AVX-512F, the default) where the CPU has both. The
    /// results are the same bit for bit; this is for checking that.
    pub fn set_four_lanes(&mut self, on: bool) {
        self.four_lanes = on;
        self.nbr.four_lanes = on;
    }

    /// Steps between the snapshots a tripped guard replays from (default [`SNAPSHOT_EVERY`];
    /// shorter for tests of the replay).
    pub fn set_snapshot_interval(&mut self, steps: u64) {
        self.snapshot_every = steps.max(1);
        self.snapshot = None;
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.t0 + self.step as f64 * self.params.dt
    }

    /// Recompute forces for the current state without updating histories (after restoring a
    /// checkpoint the stored forces are used instead; this is for setups).
    pub fn setup_forces(&mut self) {
        self.snapshot = None;
        self.compute_forces(false);
    }

    /// Advance `n` steps. The state between runs (and after an error) is that of a whole step:
    /// positions, velocities, forces and torques of the same step.
    ///
    /// The per-grain pass advances the state in place, so a guard that trips after it (a
    /// grain out of the container, an overlap over the limit, a non-finite grain) finds the
    /// next step half begun. The step's exact state is then rebuilt by a replay from a
    /// snapshot, a checkpoint in memory ([`checkpoint::encode`]) of an earlier whole step of
    /// this trajectory, taken every `snapshot_every` steps (and anew when the state or the
    /// parameters were changed between two runs, which [`Simulation::digest`] tells): the run
    /// from a checkpoint is the uninterrupted run bit for bit, so the replay ends in the state
    /// the failing step had.
    pub fn run(&mut self, n: u64) -> Result<(), DemError> {
        if n == 0 {
            return Ok(());
        }
        let changed = self.digest() != self.exit_digest;
        if changed
            || self
                .snapshot
                .as_ref()
                .is_some_and(|s| s.params != self.params)
        {
            self.snapshot = None;
        }
        let mut left = n;
        let out = loop {
            if left == 0 {
                break Ok(());
            }
            let every = self.snapshot_every;
            let due = self
                .snapshot
                .as_ref()
                .is_none_or(|s| self.step >= s.step + every);
            if due {
                self.snapshot = Some(Snapshot::of(self));
            }
            let s0 = self.snapshot.as_ref().map_or(self.step, |s| s.step);
            // chunks end at the next snapshot's step (a run split in two is the same run)
            let m = left.min(s0 + every - self.step);
            match self.steps(m) {
                Ok(()) => left -= m,
                Err(Trip::AtEnd) => break Err(self.diagnose()),
                Err(Trip::Midway) => break Err(self.replay()),
            }
        };
        self.exit_digest = self.digest();
        out
    }

    /// After a guard tripped in the middle of step `self.step`: back to the snapshot and run
    /// to that step again, which ends there in the whole-step state (the last step of a run
    /// does not advance the state), and the guard's error.
    fn replay(&mut self) -> DemError {
        let target = self.step;
        let snap = self.snapshot.take().expect("a run holds a snapshot");
        let counters = self.counters.clone();
        checkpoint::decode(&snap.bytes, self, SNAPSHOT_TAG).expect("the snapshot decodes");
        assert!(snap.step < target, "the snapshot precedes the failing step");
        // the same guard trips at the replay's last step (or, a non-finite grain, is only
        // seen by the scan the error runs)
        let again = self.steps(target - snap.step);
        assert!(
            !matches!(again, Err(Trip::Midway)) && self.step == target,
            "the replay from step {} did not reach step {target}",
            snap.step
        );
        self.counters = counters;
        self.snapshot = Some(snap);
        self.diagnose()
    }

    /// A digest of the state a run leaves and the next one starts from (step, time origin,
    /// positions, velocities, spins, blade), to tell whether it was changed between two runs:
    /// a wrapping sum of the words' bits, each mixed with its position. (The methods that
    /// change the forces or the grains, `setup_forces` and a checkpoint restore, drop the
    /// snapshot themselves.)
    fn digest(&self) -> u64 {
        let s = &self.state;
        let mut h = Digest::default();
        h.word(self.step);
        h.word(self.t0.to_bits());
        for a in [&s.x, &s.v, &s.omega] {
            h.words(a.as_flattened());
        }
        if let Some(b) = &self.blade {
            h.words(&[b.theta, b.omega, b.torque]);
        }
        h.finish()
    }

    /// `n` steps (`n` >= 1) from a whole-step state; see [`Simulation::run`] for what a trip
    /// leaves.
    fn steps(&mut self, n: u64) -> Result<(), Trip> {
        let dt = self.params.dt;
        let lim = self.overlap_limit();
        let mut t = Instant::now();
        self.loaded.clear();
        self.loaded.resize(self.state.len(), 1);
        // step 1 of the first step, from the stored forces
        let first = self.grain_pass::<false, true>(true, true);
        let mut moved = first.moved;
        if first.inner_moved {
            self.nbr.inner_stale = true;
        }
        self.start_next_step();
        Counters::lap(&mut self.counters.integrate, &mut t);
        // the stages' busy times count from here
        self.team
            .take_busy(&mut [std::time::Duration::ZERO; team::MAX_THREADS]);
        for k in 1..=n {
            if moved {
                if self.params.reorder {
                    self.reorder();
                    self.equal = integrate::coefficients(&self.state, dt, &mut self.kick);
                }
                // the pair pass that follows builds the inner list, and the wall mask with it
                self.nbr.rebuild(&self.team, &self.state.x);
            }
            Counters::lap(&mut self.counters.neighbor, &mut t);
            self.team
                .take_busy(member_slots(&mut self.counters.neighbor_busy, &self.team));
            self.pair_forces(true);
            Counters::lap(&mut self.counters.pairs, &mut t);
            self.team
                .take_busy(member_slots(&mut self.counters.pairs_busy, &self.team));
            let last = k == n;
            let flags = if last {
                self.grain_pass::<true, false>(true, true)
            } else {
                self.grain_pass::<true, true>(true, true)
            };
            Counters::lap(&mut self.counters.grains, &mut t);
            self.team
                .take_busy(member_slots(&mut self.counters.grains_busy, &self.team));
            self.blade_half_kick();
            self.counters.steps += 1;
            // a failed skin test may also be a non-finite grain (the pass left x_(n+1),
            // v_(n+1/2))
            let non_finite =
                !last && flags.moved && !grains::all_finite_state(&self.state.x, &self.state.v);
            if flags.bad || non_finite || self.pair_max_overlap > lim {
                return Err(if last { Trip::AtEnd } else { Trip::Midway });
            }
            if !last {
                moved = flags.moved;
                if flags.inner_moved {
                    self.nbr.inner_stale = true;
                }
                self.start_next_step();
            }
            Counters::lap(&mut self.counters.guards, &mut t);
        }
        Ok(())
    }

    /// One velocity-Verlet step.
    pub fn advance(&mut self) -> Result<(), DemError> {
        self.run(1)
    }

    /// After a pass that drifted: the blade gets its initial half kick and turns, and the step
    /// counter moves on.
    fn start_next_step(&mut self) {
        self.blade_half_kick();
        if let Some(b) = self.blade.as_mut() {
            b.theta += self.params.dt * b.omega;
        }
        self.step += 1;
    }

    /// Half kick of the blade from its torque: w += (dt/2) tau / I.
    fn blade_half_kick(&mut self) {
        if let (Some(b), Some(bp)) = (self.blade.as_mut(), self.params.blade) {
            b.omega += 0.5 * self.params.dt * b.torque / bp.inertia;
        }
    }

    /// Overlap limit of the guards: a fraction of the largest diameter [m].
    fn overlap_limit(&self) -> f64 {
        self.params.guards.max_overlap_fraction * 2.0 * self.max_radius
    }

    /// Forces and torques of the current state from zero (setup: no kick, `update` as given).
    fn compute_forces(&mut self, update: bool) {
        for a in [&mut self.state.f, &mut self.state.torque] {
            a.iter_mut().for_each(|v| *v = [0.0; 3]);
        }
        self.pair_forces(update);
        self.grain_pass::<true, false>(update, false);
    }

    /// Add the grain-grain forces and torques (see [`pairs`]).
    fn pair_forces(&mut self, update: bool) {
        let inner_builds = self.nbr.inner_builds;
        let (g, f, t) = pairs::Grains::with_forces(&mut self.state);
        let st = pairs::pass(
            &self.team,
            &mut self.nbr,
            g,
            pairs::Forces {
                f,
                t,
                loaded: &mut self.loaded,
            },
            &self.params.pair,
            self.params.dt,
            update,
        );
        self.pair_max_overlap = st.max_overlap;
        if self.nbr.inner_builds != inner_builds {
            self.update_wall_mask(true);
        }
        self.counters.contacts += st.contacts;
        self.counters.listed_pairs += self.nbr.pairs.len() as u64;
        self.counters.inner_pairs += self.nbr.inner_len.iter().map(|&l| l as u64).sum::<u64>();
        self.counters.near_walls += self.near_walls;
    }

    /// The per-grain pass of [`grains`] over all grains, shared among the team in ranges cut
    /// at multiples of [`grains::CHUNK`] next to where the members' pair blocks start
    /// ([`pairs::member_starts`]): walls, blade, gravity and (`kick`) the final half
    /// kick when `FINAL`, the next step's initial kick and drift in place when
    /// `INITIAL`. With `FINAL` sets the blade torque (its partials summed in order).
    fn grain_pass<const FINAL: bool, const INITIAL: bool>(
        &mut self,
        update: bool,
        kick: bool,
    ) -> Flags {
        let p = &self.params;
        let time = self.time();
        let n = self.state.len();
        // before a list's first build its reference positions are any (the pass reports the
        // grains as moved): a copy of the positions the pass overwrites
        let stale = self.nbr.x_ref.len() != n;
        let inner_stale = self.nbr.x_in.len() != n;
        let skin_limit = 0.25 * p.skin * p.skin;
        let inner_limit = 0.25 * self.nbr.skin_in * self.nbr.skin_in;
        let ctx = grains::Ctx {
            walls: WallCtx {
                faces: &self.faces,
                law: p.wall,
                sphere_law: p.pair,
                lever_c: p.wall_lever_overlap,
                curvature: p.wall_curvature,
                cone_continuous: p.cone_history == ConeHistory::Continuous,
                cone_faces: self
                    .faces
                    .iter()
                    .enumerate()
                    .filter(|(_, f)| matches!(f, Face::Cone(..)))
                    .fold(0, |m, (k, _)| m | 1 << k),
                zw: p.drive.wall_z(time),
                vw: [0.0, 0.0, p.drive.wall_vz(time)],
                dt: p.dt,
                update,
                lanes: !self.nbr.scalar_law && crate::dem::contact::four::available(),
            },
            blade: self.blade.map(|b| (b, p.blade.expect("blade params"))),
            g_eff: p.drive.g_eff(time),
            escape: p.container.escape(p.guards.escape_margin),
            overlap_limit: self.overlap_limit(),
            kick,
            skin_limit,
            inner_limit,
            outer_implied: !stale
                && !inner_stale
                && !self.full_drift
                && self.nbr.outer_implied(skin_limit, inner_limit),
            eight_lanes: !self.four_lanes,
            equal: self.equal.filter(|_| !self.full_drift),
        };
        if self.full_drift {
            self.loaded.fill(1);
        }
        let copy = if stale || inner_stale {
            self.state.x.clone()
        } else {
            Vec::new()
        };
        let x_ref = if stale {
            &copy[..]
        } else {
            &self.nbr.x_ref[..]
        };
        let x_in = if inner_stale {
            &copy[..]
        } else {
            &self.nbr.x_in[..]
        };
        let s = &mut self.state;
        let (radius, mass) = (&s.radius[..], &s.mass[..]);
        let (x, v, w, f, t) = (
            Disjoint::new(&mut s.x),
            Disjoint::new(&mut s.v),
            Disjoint::new(&mut s.omega),
            Disjoint::new(&mut s.f),
            Disjoint::new(&mut s.torque),
        );
        let loaded = Disjoint::new(&mut self.loaded);
        let (wh, bh, bi, bt) = (
            Disjoint::new(&mut self.wall_hist),
            Disjoint::new(&mut self.blade_hist),
            Disjoint::new(&mut self.blade_ids),
            Disjoint::new(&mut self.blade_partials),
        );
        let (bs, ss) = (blade_slots(p), sphere_slots(p));
        let (coef, mask, near) = (&self.kick[..], &self.wall_mask[..], &self.wall_near[..]);
        let members = self.team.threads();
        let starts = pairs::member_starts(&self.nbr, members);
        if self.wall_batches.len() < members {
            self.wall_batches.resize_with(members, Default::default);
        }
        let batches = Disjoint::new(&mut self.wall_batches);
        let job = |m: usize| -> Flags {
            let (lo, hi) = member_grains(starts.as_deref(), n, members, m);
            let (c0, c1) = (lo.div_ceil(grains::CHUNK), hi.div_ceil(grains::CHUNK));
            // SAFETY: the members' ranges lo..hi (and their chunk ranges) are disjoint, and
            // each array is taken once per member.
            let r = unsafe {
                grains::Range {
                    x: x.range(lo, hi),
                    v: v.range(lo, hi),
                    w: w.range(lo, hi),
                    f: f.range(lo, hi),
                    t: t.range(lo, hi),
                    radius: &radius[lo..hi],
                    mass: &mass[lo..hi],
                    coef: &coef[lo..hi],
                    loaded: loaded.range(lo, hi),
                    mask: &mask[lo..hi],
                    lo,
                    near: &near[near.partition_point(|&g| (g as usize) < lo)
                        ..near.partition_point(|&g| (g as usize) < hi)],
                    x_ref: &x_ref[lo..hi],
                    x_in: &x_in[lo..hi],
                    wall_hist: wh.range(lo * MAX_FACES, hi * MAX_FACES),
                    blade_hist: bh.range(lo * bs, hi * bs),
                    blade_ids: bi.range(lo * ss, hi * ss),
                    blade_torque: bt.range(c0, c1),
                    batch: &mut batches.range(m, m + 1)[0].0,
                }
            };
            grains::pass::<FINAL, INITIAL>(&ctx, r)
        };
        let mut flags = self.team.reduce(&job, Flags::merge);
        flags.moved |= stale;
        flags.inner_moved |= inner_stale;
        if let (true, Some(b)) = (FINAL, self.blade.as_mut()) {
            b.torque = self.blade_partials.iter().sum();
        }
        flags
    }

    /// Recompute which faces each grain may touch until the next list build: `from_inner`
    /// (right after an inner build), from the inner list's positions `x_in`, from which a grain
    /// moves at most skin_in/2 before the next inner build; otherwise (setups, restores) from
    /// the outer list's `x_ref` with skin/2; the walls at rest; the walls move at most the drive
    /// amplitude (lab frame) from rest. The histories of faces a grain cannot touch are zeroed
    /// (they are not touching now, so the contact law would zero them too): after an inner
    /// build only those its last mask had (the masks are re-sorted with the grains), the others
    /// being zero already. Each member of the
    /// team does the grains it takes in the per-grain pass ([`member_grains`]), so that the
    /// masks and histories stay in its core's cache.
    ///
    /// After an inner build a grain first passes the outer mask (`wall_outer`, computed at the
    /// first inner build after each outer build): faces from `x_ref` within the inner margin
    /// plus skin/2, which `x_in` is within (else the outer list would have been rebuilt). The
    /// face bounds of [`walls::near_mask`] are 1-Lipschitz in the centre, so a grain with no
    /// outer face has no face from `x_in` either; the others get the mask they would get
    /// without it. Until the next outer build only the grains with an outer face
    /// (`wall_outer_near`) are visited: the others have no face and no history already.
    fn update_wall_mask(&mut self, from_inner: bool) {
        let p = &self.params;
        let amp = match p.drive.frame {
            crate::dem::params::Frame::Lab => p.drive.amplitude.abs(),
            crate::dem::params::Frame::Container => 0.0,
        };
        let s = &self.state;
        let n = s.len();
        let inner = from_inner && self.nbr.x_in.len() == n && self.nbr.x_ref.len() == n;
        let (reference, skin) = if inner {
            (&self.nbr.x_in, self.nbr.skin_in)
        } else {
            (&self.nbr.x_ref, p.skin)
        };
        let margin = (0.5 * skin + amp) * 1.001;
        let outer_margin = (0.5 * p.skin + 0.5 * skin + amp) * 1.001;
        let fresh_outer = inner && self.wall_outer_at != Some(self.nbr.builds);
        self.wall_outer_at = if inner { Some(self.nbr.builds) } else { None };
        let inside = walls::Interior::of(&self.faces);
        let (faces, every_face) = (&self.faces[..], self.every_face);
        let x_ref = &self.nbr.x_ref;
        self.wall_mask.resize(n, 0);
        self.wall_outer.resize(n, 0);
        let (mask, outer, hist) = (
            Disjoint::new(&mut self.wall_mask),
            Disjoint::new(&mut self.wall_outer),
            Disjoint::new(&mut self.wall_hist),
        );
        let members = self.team.threads();
        let starts = pairs::member_starts(&self.nbr, members);
        let near = |x: V3, r: f64, margin: f64| walls::mask_of(faces, &inside, x, r, margin);
        // grain i's masks and histories
        let update = |i: usize, mask: &mut u8, outer: &mut u8, hist: &mut [V3]| {
            let ri = s.radius[i];
            if fresh_outer {
                *outer = near(x_ref[i], ri, outer_margin);
            }
            let m = if every_face {
                u8::MAX
            } else if inner && *outer == 0 {
                0
            } else {
                near(reference.get(i).copied().unwrap_or(s.x[i]), ri, margin)
            };
            // a history is written only for the faces of the grain's mask, so after an inner
            // build only those of its last mask can be non-zero; after a setup or restore any
            // can
            let stale = if from_inner { *mask & !m } else { !m };
            if stale != 0 {
                for (k, h) in hist.iter_mut().enumerate() {
                    if stale & (1 << k) != 0 {
                        *h = [0.0; 3];
                    }
                }
            }
            *mask = m;
        };
        // after the first inner build of an outer list, a grain with no outer face has no
        // face, and keeps none: only the grains with one are updated
        let quick = inner && !fresh_outer && !every_face;
        let outer_near = &self.wall_outer_near;
        self.team.run(&|m| {
            let (lo, hi) = member_grains(starts.as_deref(), n, members, m);
            // SAFETY: the members' ranges lo..hi are disjoint.
            let (mask, outer, hist) = unsafe {
                (
                    mask.range(lo, hi),
                    outer.range(lo, hi),
                    hist.range(lo * MAX_FACES, hi * MAX_FACES),
                )
            };
            let mut one = |j: usize| {
                let h = &mut hist[j * MAX_FACES..(j + 1) * MAX_FACES];
                update(lo + j, &mut mask[j], &mut outer[j], h);
            };
            if quick {
                let at = |i: usize| outer_near.partition_point(|&g| (g as usize) < i);
                for &g in &outer_near[at(lo)..at(hi)] {
                    one(g as usize - lo);
                }
            } else {
                (0..hi - lo).for_each(one);
            }
        });
        if fresh_outer {
            self.wall_outer_near.clear();
            let outer = &self.wall_outer;
            self.wall_outer_near
                .extend((0..n as u32).filter(|&i| outer[i as usize] != 0));
        }
        let mask = &self.wall_mask;
        self.wall_near.clear();
        if quick {
            let near = self.wall_outer_near.iter().copied();
            self.wall_near
                .extend(near.filter(|&i| mask[i as usize] != 0));
        } else {
            self.wall_near
                .extend((0..n as u32).filter(|&i| mask[i as usize] != 0));
        }
        self.near_walls = self.wall_near.len() as u64;
    }

    /// The guard error of the current state (after a pass flagged one): overlap beyond the
    /// allowed fraction of the diameter (with another grain, a wall or the blade), a
    /// non-finite position or velocity, a grain outside the container (by more than the
    /// escape margin). Reports the first grain in index order.
    fn diagnose(&self) -> DemError {
        let s = &self.state;
        let p = &self.params;
        let lim = self.overlap_limit();
        let mut pair_max = Vec::new();
        pairs::max_overlap_per_grain(&self.nbr, pairs::Grains::of(s), &mut pair_max);
        let zw = p.drive.wall_z(self.time());
        let body_overlap = |i: usize| -> f64 {
            let (x, r) = (s.x[i], s.radius[i]);
            let pc = [x[0], x[1], x[2] - zw];
            let walls = self
                .faces
                .iter()
                .filter_map(|f| f.hit(pc, r))
                .fold(0.0f64, |m, h| m.max(h.1));
            let blade = match (self.blade, p.blade) {
                (Some(b), Some(bp)) => blade::overlap(&bp, b.theta, zw, x, r),
                _ => 0.0,
            };
            walls.max(blade)
        };
        let escape = p.container.escape(p.guards.escape_margin);
        for (i, &pair) in pair_max.iter().enumerate() {
            let x = s.x[i];
            let pc = [x[0], x[1], x[2] - zw];
            let reason = if !all_finite(x, s.v[i]) {
                "non-finite position or velocity".to_string()
            } else if escape.escaped(pc) {
                "left the container".to_string()
            } else {
                let overlap = pair.max(body_overlap(i));
                if overlap <= lim {
                    continue;
                }
                format!("overlap {overlap:.3e} m exceeds {lim:.3e} m")
            };
            return DemError::Guard {
                step: self.step,
                time: self.time(),
                grain: s.id[i],
                position: x,
                reason,
            };
        }
        DemError::Guard {
            step: self.step,
            time: self.time(),
            grain: 0,
            position: [f64::NAN; 3],
            reason: "a guard tripped but no grain fails it on re-examination".to_string(),
        }
    }

    /// Sort the grains by the cell of the pair-list grid they are in (see
    /// [`Neighbor::cell_order`]), keeping their ids, and carry every per-grain array and the
    /// pair histories over. Pairs whose orientation flips (new i > new j) get their history
    /// negated, which is exact: the contact law is odd under exchanging the two grains. The team
    /// shares each array's permutation (a gather into ranges of the new order: the same values
    /// for any team); the cell sort itself is one member's. N = 2600, two threads: one re-sort
    /// 59-76 us, of which the cell sort 31-39 us and the permutations 23-30 us; one thread
    /// 72-112 us; N = 50 000: 3.4-5.1 ms against 4.3-6.2 ms (temporary timers, three runs of
    /// the bench).
    fn reorder(&mut self) {
        let n = self.state.len();
        if n < 2 {
            return;
        }
        let mut perm = std::mem::take(&mut self.perm);
        self.nbr.cell_order(&self.state.x, &mut perm);
        // perm[new] = old
        let (bufs, team) = (&mut self.sort_bufs, &*self.team);
        self.state.permute(team, &perm, bufs);
        permute(
            team,
            &mut self.wall_hist,
            &perm,
            MAX_FACES,
            &mut bufs.wall_hist,
        );
        if self.wall_mask.len() == n {
            // with the histories, so that a grain's mask still names its non-zero ones
            permute(team, &mut self.wall_mask, &perm, 1, &mut bufs.u8);
        }
        permute(
            team,
            &mut self.blade_hist,
            &perm,
            blade_slots(&self.params),
            &mut bufs.blade_hist,
        );
        if !self.blade_ids.is_empty() {
            permute(
                team,
                &mut self.blade_ids,
                &perm,
                SPHERE_SLOTS,
                &mut bufs.u16,
            );
        }
        permute(team, &mut self.loaded, &perm, 1, &mut bufs.u8);
        self.nbr.renumber(&self.team, &perm);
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
        self.snapshot = None;
        let n = self.state.len();
        self.blade_partials.resize(n.div_ceil(grains::CHUNK), 0.0);
        self.loaded.clear();
        self.loaded.resize(n, 1);
        self.update_wall_mask(false);
        self.equal = integrate::coefficients(&self.state, self.params.dt, &mut self.kick);
    }
}

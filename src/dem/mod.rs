//! The native DEM: a pure library (no workflow or schema knowledge) for monodisperse
//! frictional spheres in a shaken cylinder with a conical floor, with the contact law of the
//! generated LAMMPS decks (physics.md section 5):
//!
//! - [`contact`]: Hertz normal force F = (4/3) E* a delta, a = sqrt(R* delta), with the
//!   `tsuji`, `viscoelastic` (LAMMPS) or restitution (LIGGGHTS) damping, Mindlin tangential
//!   force k_t = 8 G* a with history and a Coulomb limit; torques with the lever arm
//!   R_i - delta/2 (contact point), which conserves angular momentum exactly;
//! - [`walls`]: analytic plane, cylinder and cone-with-cap surfaces; a wall is a sphere of the
//!   wall contact law's material with infinite radius and mass (the engine gives it the grains'
//!   material: E* = E/(2(1 - nu^2)), not LAMMPS's stock E/(2(1 - nu)), PITFALLS item 1);
//! - [`params::Drive`]: container frame g_eff(t) = -g + A w^2 sin(w (t - t_s)), or lab frame
//!   walls at z_w(t) = A sin(w (t - t_s)) whose velocity enters damping and friction;
//! - [`blade`]: a rigid plate rotating about z;
//! - [`integrate`]: velocity Verlet as LAMMPS `fix nve/sphere`; [`grains`]: the per-grain
//!   pass (walls near a grain, gravity, guards, final kick of one step fused with the initial
//!   kick and drift of the next), its streaming loop in [`drift`] (scalar, and AVX2 with the
//!   same bits);
//! - [`neighbor`]: cell list + Verlet list with skin and an inner list of the pairs near
//!   contact, contact history in flat arrays;
//! - [`pairs`]: grain-grain forces by blocks of the pair list (Newton's third law);
//! - [`team`]: the threads of the step loop (spinning fork-join, fixed ranges);
//! - [`checkpoint`]: complete state, bit-for-bit resume; [`dump`]: LAMMPS text dumps;
//! - [`counters`]: time per stage.
//!
//! Parallel stages write disjoint ranges cut independently of timing, and every sum runs in a
//! fixed order, so results are bitwise identical for any thread count.

/// Version of the DEM's numerics: bumped whenever a change alters a single bit of a run (the
/// native engine's identity in the run stage's hash, so that a change elsewhere in the tool does
/// not rerun days of simulation). `tests/dem_bits.rs` holds the final-state hash of a reference
/// run beside this version and fails when the bits change without a bump.
pub const VERSION: &str = "0.2.2";

pub mod blade;
pub mod checkpoint;
pub mod contact;
pub mod counters;
pub mod drift;
pub mod dump;
pub mod filter;
pub mod grains;
pub mod integrate;
pub mod neighbor;
pub mod pairs;
pub mod params;
pub mod sim;
pub mod state;
pub mod team;
pub mod vec3;
pub mod walls;

pub use params::{
    BladeBody, BladeParams, ConeHistory, ContactLaw, Container, Drive, Floor, Frame, Guards,
    Params, WallCurvature,
};
pub use sim::{DemError, Simulation};
pub use state::State;

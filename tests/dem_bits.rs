//! The native DEM's bits belong to its version: a reference run (a shaken 150-grain bed with the
//! engine's blade of fused spheres, container frame, a raised cone with a cap and its one
//! contact history, 12 000 steps) ends in a state whose hash
//! is recorded here beside `shaker::dem::VERSION`. A change of the numerics that alters any bit
//! fails this test until the version is bumped and the hash renewed, so the run stage's hash
//! (which carries the DEM's version, not the tool's) never keeps a stale result.

mod dem_support;
use dem_support::*;
use shaker::dem::{blade::SphereRow, BladeBody, BladeParams, ConeHistory, Simulation, State};

/// (DEM version, blake3 of the final state's bits) of the reference run.
const REFERENCE: (&str, &str) = (
    "0.2.2",
    "7b7ced9298b5a4dfd8e48d82970ee58dfd1f237bfcec77e0c97dd24ccb63bb96",
);

fn reference_run() -> Simulation {
    let (mut p, container) = small_shaken_cone();
    // the engine's defaults (engine::native::dem_params)
    assert_eq!(p.cone_history, ConeHistory::Continuous);
    p.blade = Some(BladeParams {
        length: 0.02,
        thickness: 0.003,
        height: 0.006,
        bottom: 0.002 + 0.0045,
        inertia: 2e-8,
        body: BladeBody::Spheres(SphereRow::fused(0.02, 0.003, 0.006, 2e-8)),
    });
    p.reorder = true;
    let s = State::lattice_in_container(&container, p.blade.as_ref(), 150, R, RHO, 0.3, 5)
        .expect("bed");
    let mut sim = Simulation::new(p, s, 0.0).expect("setup");
    sim.run(12_000).expect("reference run");
    sim
}

fn state_hash(sim: &Simulation) -> String {
    let mut h = blake3::Hasher::new();
    let s = &sim.state;
    for a in [&s.x, &s.v, &s.omega, &s.f, &s.torque] {
        for v in a.iter() {
            for c in v {
                h.update(&c.to_bits().to_le_bytes());
            }
        }
    }
    for id in &s.id {
        h.update(&id.to_le_bytes());
    }
    if let Some(b) = &sim.blade {
        h.update(format!("{b:?}").as_bytes());
    }
    h.finalize().to_hex().to_string()
}

#[test]
fn the_reference_run_has_the_bits_of_this_dem_version() {
    let sim = reference_run();
    let hash = state_hash(&sim);
    let blade = sim.blade.as_ref().expect("the reference run has a blade");
    assert!(
        blade.omega != 0.0 && blade.theta != 0.0,
        "the grains must have moved the blade: {blade:?}"
    );
    assert_eq!(
        (shaker::dem::VERSION, hash.as_str()),
        REFERENCE,
        "the DEM's bits changed: bump shaker::dem::VERSION (src/dem/mod.rs) and renew REFERENCE"
    );
}

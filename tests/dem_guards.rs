//! Guard rails: a run stops with the step, the grain id and its position when an overlap
//! exceeds the allowed fraction of the diameter, a value turns non-finite, or a grain leaves
//! the container.

mod dem_support;
use dem_support::*;
use shaker::dem::contact::damping::Damping;
use shaker::dem::{Container, DemError, Drive, Floor, Simulation};

/// Two soft grains meeting at 20 m/s (the first spinning at `spin`, the second offset by
/// `dy` sideways): the peak overlap would be 7 % of d, above the 5 % limit set here.
fn head_on(spin: [f64; 3], dy: f64) -> Simulation {
    let mut p = params(
        1e-7,
        0.3,
        Damping::restitution(0.9),
        Container::none(),
        Drive::gravity(0.0),
    );
    p.guards.max_overlap_fraction = 0.05;
    sim(
        p,
        &[
            ([0.0; 3], [10.0, 0.0, 0.0], spin),
            ([2.0 * R + 1e-6, dy, 0.0], [-10.0, 0.0, 0.0], [0.0; 3]),
        ],
    )
}

#[test]
fn excessive_overlap_stops_the_run() {
    let mut s = head_on([0.0; 3], 0.0);
    let err = s.run(100_000).unwrap_err();
    match &err {
        DemError::Guard {
            step,
            grain,
            reason,
            ..
        } => {
            assert!(*step > 0 && *step < 100_000);
            assert!(*grain == 1 || *grain == 2);
            assert!(reason.contains("overlap"), "{reason}");
        }
        other => panic!("{other}"),
    }
    let msg = err.to_string();
    assert!(msg.contains("step") && msg.contains("grain"), "{msg}");
}

#[test]
fn grain_leaving_the_container_stops_the_run() {
    let c = Container {
        radius: 0.01,
        height: 0.03,
        floor: Floor::Flat,
        side_and_lid: true,
        has_floor: true,
    };
    let p = params(
        1e-6,
        0.3,
        Damping::restitution(0.9),
        c,
        Drive::gravity(9.81),
    );
    // a grain placed beyond the side wall (escape margin 1 cm in the helper) drifting out
    let mut s = sim(
        p,
        &[
            ([0.0, 0.0, 0.01], [0.0; 3], [0.0; 3]),
            ([0.0205, 0.0, 0.01], [1.0, 0.0, 0.0], [0.0; 3]),
        ],
    );
    let err = s.run(10_000).unwrap_err();
    match err {
        DemError::Guard {
            grain,
            reason,
            position,
            ..
        } => {
            assert_eq!(grain, 2);
            assert!(reason.contains("left the container"), "{reason}");
            assert!(position[0] > 0.02);
        }
        other => panic!("{other}"),
    }
}

#[test]
fn non_finite_state_stops_the_run() {
    let p = params(
        1e-6,
        0.3,
        Damping::restitution(0.9),
        Container::floor_only(),
        Drive::gravity(9.81),
    );
    let mut s = sim(p, &[([0.0, 0.0, 0.01], [f64::NAN, 0.0, 0.0], [0.0; 3])]);
    match s.advance().unwrap_err() {
        DemError::Guard {
            step,
            grain,
            reason,
            ..
        } => {
            assert_eq!((step, grain), (1, 1));
            assert!(reason.contains("non-finite"), "{reason}");
        }
        other => panic!("{other}"),
    }
}

/// A run that trips a guard in the middle (where the pass has already started the next step)
/// stops in exactly the state of the failing step: the same bits as a run that stops there
/// because it reached its end (the last step of a run works in place).
#[test]
fn a_tripped_guard_leaves_the_state_of_its_step() {
    let mk = || head_on([0.0, 30.0, 0.0], 1e-4);
    let mut a = mk();
    let step = match a.run(100_000).unwrap_err() {
        DemError::Guard { step, .. } => step,
        other => panic!("{other}"),
    };
    assert!(step > 2);
    let mut b = mk();
    b.run(step - 1).expect("no guard before the failing step");
    assert!(b.run(1).is_err());
    assert_eq!((a.step, &a.state), (b.step, &b.state));
    assert_eq!(a.nbr.hist, b.nbr.hist);
}

/// The replay that rebuilds a tripped step starts from the run's last snapshot: with
/// snapshots every 7 steps (the trip far from the first one) the run stops in the same state
/// as with the default interval and as a run that ends at that step.
#[test]
fn the_replay_from_any_snapshot_gives_the_state_of_the_step() {
    let mk = || head_on([0.0, 30.0, 0.0], 1e-4);
    let mut a = mk();
    let step = match a.run(100_000).unwrap_err() {
        DemError::Guard { step, .. } => step,
        other => panic!("{other}"),
    };
    let mut b = mk();
    b.set_snapshot_interval(7);
    assert!(b.run(100_000).is_err());
    assert!(
        step > 3 * 7,
        "the trip at step {step} should be several snapshots in"
    );
    let mut c = mk();
    c.run(step - 1).expect("no guard before the failing step");
    assert!(c.run(1).is_err());
    for other in [&b, &c] {
        assert_eq!((a.step, &a.state), (other.step, &other.state));
        assert_eq!(a.nbr.hist, other.nbr.hist);
    }
}

/// A state changed between two runs (here every velocity, as the container-frame kick does)
/// is a new start: the replay after a trip begins from a snapshot of the changed state, not
/// from one taken before the change.
#[test]
fn a_state_changed_between_runs_is_replayed_from_the_change() {
    let kick = |s: &mut Simulation| s.state.v.iter_mut().for_each(|v| v[0] *= 1.01);
    let mk = || {
        let mut s = head_on([0.0, 30.0, 0.0], 1e-4);
        s.run(10).expect("before the kick");
        kick(&mut s);
        s
    };
    let mut a = mk();
    let step = match a.run(100_000).unwrap_err() {
        DemError::Guard { step, .. } => step,
        other => panic!("{other}"),
    };
    let mut c = mk();
    c.run(step - 11).expect("no guard before the failing step");
    assert!(c.run(1).is_err());
    assert_eq!((a.step, &a.state), (c.step, &c.state));
    assert_eq!(a.nbr.hist, c.nbr.hist);
}

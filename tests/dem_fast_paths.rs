//! The fast paths of the native DEM change no bit of the result: testing only the wall faces
//! a grain can reach before the next list rebuild, only the pairs of the inner list (near
//! contact), the contact law four pair or wall contacts at a time (where the CPU has AVX2;
//! eight pair contacts with AVX-512F), and a drift that skips force-free grains, shares the factors of equal grains and runs eight
//! grains at a time (where the CPU has AVX-512F), gives the same trajectory as testing every
//! face of every grain and every listed pair at every step with the law evaluated contact by
//! contact and every grain's force and factors read four grains at a time, in the
//! lab frame (moving walls) and the container frame, over a shaken bed on a raised cone floor
//! with a cap (cap, slope and ridge contacts).

mod dem_support;
use dem_support::*;
use shaker::dem::contact::damping::Damping;
use shaker::dem::{Container, Drive, Floor, Frame, Simulation, State};

fn bed(frame: Frame, every_face: bool) -> Simulation {
    let drive = shaking(40.0, 0.0, frame);
    let container = Container {
        radius: 0.012,
        height: 0.06,
        floor: Floor::Up {
            h: 0.0016,
            cap: 0.003,
        },
        side_and_lid: true,
        has_floor: true,
    };
    let p = params(
        1e-6,
        0.4,
        Damping::tsuji_for_restitution(0.8),
        container,
        drive,
    );
    let s = State::lattice_in_container(&container, None, 150, R, RHO, 0.3, 11).expect("bed");
    let mut sim = Simulation::new(p, s, 0.0).expect("setup");
    sim.set_every_face(every_face);
    sim.set_full_pair_scan(every_face);
    sim.set_scalar_contact_law(every_face);
    sim.set_scalar_pair_filter(every_face);
    sim.set_full_drift(every_face);
    sim.set_four_lanes(every_face);
    sim
}

#[test]
fn wall_culling_and_the_inner_list_change_no_bit() {
    for frame in [Frame::Lab, Frame::Container] {
        let mut a = bed(frame, false);
        let mut b = bed(frame, true);
        let (mut wall_contacts, mut pair_contacts) = (0, 0);
        for _ in 0..20 {
            a.run(1_000).expect("culled");
            b.run(1_000).expect("every face");
            assert_eq!(a.state, b.state, "{frame:?} at step {}", a.step);
            assert_eq!(a.wall_hist, b.wall_hist, "{frame:?} at step {}", a.step);
            assert_eq!(a.nbr.hist, b.nbr.hist, "{frame:?} at step {}", a.step);
            wall_contacts += a.wall_hist.iter().filter(|h| **h != [0.0; 3]).count();
            pair_contacts += a.nbr.hist.iter().filter(|h| **h != [0.0; 3]).count();
        }
        assert!(a.nbr.builds > 3, "no list rebuild in {frame:?}");
        assert!(wall_contacts > 0, "no wall contact in {frame:?}");
        assert!(pair_contacts > 0, "no pair contact in {frame:?}");
        // the inner list was rebuilt many times between list builds, and the full scan
        // tested every listed pair
        assert!(
            a.nbr.inner_builds > 2 * a.nbr.builds,
            "{} inner builds",
            a.nbr.inner_builds
        );
        assert!(
            b.nbr.inner_builds > 19_000,
            "{} full scans",
            b.nbr.inner_builds
        );
    }
}

/// One and two threads give the same bits on a bed large enough to be shared (the per-grain
/// pass cut into two ranges, the pair blocks into two runs with waits at the edge), over
/// list rebuilds with grain re-sorting, with wall and pair contacts.
#[test]
fn threads_change_no_bit() {
    let (g, f, gamma) = (9.81, 200.0, 40.0);
    let w = 2.0 * std::f64::consts::PI * f;
    let container = Container {
        radius: 0.04,
        height: 0.12,
        floor: Floor::Up {
            h: 0.004,
            cap: 0.006,
        },
        side_and_lid: true,
        has_floor: true,
    };
    let run = |threads: usize| {
        let drive = Drive {
            gravity: g,
            amplitude: gamma * g / (w * w),
            omega: w,
            start: 0.0,
            frame: Frame::Container,
        };
        let mut p = params(
            1e-6,
            0.4,
            Damping::tsuji_for_restitution(0.8),
            container,
            drive,
        );
        p.threads = threads;
        p.reorder = true;
        let s = State::lattice_in_container(&container, None, 2400, R, RHO, 0.3, 5).expect("bed");
        let mut sim = Simulation::new(p, s, 0.0).expect("setup");
        sim.run(4000).expect("run");
        sim
    };
    let a = run(1);
    let b = run(2);
    assert!(a.nbr.builds > 1, "no list rebuild");
    assert!(a.nbr.hist.iter().any(|h| *h != [0.0; 3]), "no pair contact");
    assert!(
        a.wall_hist.iter().any(|h| *h != [0.0; 3]),
        "no wall contact"
    );
    assert_eq!(a.state, b.state);
    assert_eq!(a.nbr.hist, b.nbr.hist);
    assert_eq!(a.wall_hist, b.wall_hist);
}

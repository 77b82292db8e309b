//! The drive frames and the blade: the lab frame (moving walls whose velocity enters damping
//! and friction) is the container frame seen from the lab, and a grain hitting the blade
//! exchanges angular momentum about z with it.

mod dem_support;
use dem_support::*;
use shaker::dem::contact::damping::Damping;
use shaker::dem::{BladeBody, BladeParams, Container, Drive, Floor, Frame, Simulation, State};

fn shaken(frame: Frame, dt: f64) -> Simulation {
    let (g, f, gamma) = (9.81, 100.0, 3.0);
    let w = 2.0 * std::f64::consts::PI * f;
    let a = gamma * g / (w * w);
    let drive = Drive {
        gravity: g,
        amplitude: a,
        omega: w,
        start: 0.0,
        frame,
    };
    let container = Container {
        radius: 0.01,
        height: 0.05,
        floor: Floor::Up {
            h: 0.002,
            cap: 0.003,
        },
        side_and_lid: true,
        has_floor: true,
    };
    let p = params(
        dt,
        0.4,
        Damping::tsuji_for_restitution(0.8),
        container,
        drive,
    );
    // in the lab frame the grains start with the container's velocity A w (z_w = A sin w t)
    let v0 = if frame == Frame::Lab { a * w } else { 0.0 };
    let mut s = State::default();
    // one grain near the side wall moving into it, one above the sloped floor, one spinning
    s.push(
        [0.0075, 0.0, 0.006],
        [0.3, 0.1, v0 - 0.2],
        [0.0, 0.0, 50.0],
        R,
        RHO,
    );
    s.push(
        [-0.004, 0.002, 0.004],
        [0.0, 0.0, v0],
        [0.0, 0.0, 0.0],
        R,
        RHO,
    );
    s.push(
        [0.0, -0.004, 0.009],
        [0.05, 0.0, v0 - 0.1],
        [20.0, 0.0, 0.0],
        R,
        RHO,
    );
    Simulation::new(p, s, 0.0).expect("setup")
}

/// Largest difference of positions and velocities (lab minus wall motion vs container frame)
/// over 8 ms, and the number of wall contacts seen.
fn frame_difference(dt: f64) -> (f64, f64, usize) {
    let mut lab = shaken(Frame::Lab, dt);
    let mut box_frame = shaken(Frame::Container, dt);
    let chunk = (1e-4 / dt).round() as u64;
    let (mut dx, mut dv, mut hits) = (0.0f64, 0.0f64, 0usize);
    for _ in 0..80 {
        lab.run(chunk).expect("lab");
        box_frame.run(chunk).expect("container");
        let t = lab.time();
        let zw = lab.params.drive.wall_z(t);
        let vw = lab.params.drive.wall_vz(t);
        for i in 0..3 {
            for k in 0..3 {
                let (oz, ov) = if k == 2 { (zw, vw) } else { (0.0, 0.0) };
                dx = dx.max((lab.state.x[i][k] - oz - box_frame.state.x[i][k]).abs());
                dv = dv.max((lab.state.v[i][k] - ov - box_frame.state.v[i][k]).abs());
            }
        }
        hits += lab
            .wall_hist
            .iter()
            .filter(|h| h.iter().any(|a| *a != 0.0))
            .count();
    }
    (dx, dv, hits)
}

#[test]
fn lab_frame_equals_container_frame() {
    // the frames differ only by the time discretisation: the difference is small and falls
    // with dt. It is first order: the dissipative forces use half-step velocities (as LAMMPS),
    // and the lab frame subtracts the wall velocity at the full step, so the relative velocity
    // differs by A w^2 dt / 2 between the frames; halving dt must halve the difference.
    let (dx1, dv1, hits) = frame_difference(2e-7);
    let (dx2, dv2, _) = frame_difference(1e-7);
    eprintln!("dt 2e-7: {dx1:e} m, {dv1:e} m/s; dt 1e-7: {dx2:e} m, {dv2:e} m/s");
    assert!(hits > 0, "no frictional wall contact was exercised");
    assert!(dx1 < 1e-8 && dv1 < 1e-4, "{dx1} {dv1}");
    assert!(
        dx2 < 0.55 * dx1 && dv2 < 0.55 * dv1,
        "no convergence: {dx1} -> {dx2}, {dv1} -> {dv2}"
    );
    // the frame matters: with walls held still in the lab the motion differs
    let mut still = shaken(Frame::Lab, 2e-7);
    still.params.drive.amplitude = 0.0;
    let mut box_frame = shaken(Frame::Container, 2e-7);
    still.run(20_000).expect("still");
    box_frame.run(20_000).expect("container");
    let d = (still.state.x[1][2] - box_frame.state.x[1][2]).abs();
    assert!(d > 1e-5, "{d}");
}

/// Both blade bodies: the box (wall contact law at the closest point) and the decks' fused
/// spheres (pair contact law per sphere, several at once in the valleys between them).
#[test]
fn grain_hitting_the_blade_conserves_angular_momentum_about_z() {
    let row = shaker::dem::blade::SphereRow::fused(0.03, 0.004, 0.01, 2e-7);
    for body in [BladeBody::Box, BladeBody::Spheres(row)] {
        blade_lz_case(body);
    }
}

fn blade_lz_case(body: BladeBody) {
    let blade = BladeParams {
        length: 0.03,
        thickness: 0.004,
        height: 0.01,
        bottom: 0.0,
        inertia: 2e-7,
        body,
    };
    let mut p = params(
        1e-7,
        0.5,
        Damping::tsuji_for_restitution(0.8),
        Container::none(),
        Drive::gravity(0.0),
    );
    p.blade = Some(blade);
    let mut s = State::default();
    // a spinning grain flying in -y towards the blade face at x = 10 mm, off its centre height
    s.push(
        [0.010, 0.002 + R + 1e-5, 0.004],
        [0.1, -0.8, 0.05],
        [0.0, 0.0, 80.0],
        R,
        RHO,
    );
    let mut sim = Simulation::new(p, s, 0.0).expect("setup");
    let lz = |sim: &Simulation| {
        let st = &sim.state;
        let m = st.mass[0];
        m * (st.x[0][0] * st.v[0][1] - st.x[0][1] * st.v[0][0])
            + 0.4 * m * R * R * st.omega[0][2]
            + blade.inertia * sim.blade.expect("blade").omega
    };
    let l0 = lz(&sim);
    sim.run(3_000).expect("run");
    let l1 = lz(&sim);
    let b = sim.blade.expect("blade");
    assert!(
        b.omega < -1.0,
        "{body:?}: the blade was not pushed clockwise: {}",
        b.omega
    );
    assert!(sim.state.v[0][1] > 0.0, "the grain did not rebound");
    // the blade is only a torque about z: L_z of grain + blade is conserved (spins, orbital)
    assert!(
        (l1 - l0).abs() < 1e-9 * l0.abs().max(blade.inertia * b.omega.abs()),
        "{body:?}: L_z {l0} -> {l1}"
    );
    assert!(b.theta < 0.0);
}

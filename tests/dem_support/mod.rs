//! Shared setup of the DEM tests: small systems of 4 mm steel-like spheres.
#![allow(dead_code)]

use shaker::dem::contact::damping::Damping;
use shaker::dem::{
    ConeHistory, ContactLaw, Container, Drive, Guards, Params, Simulation, State, WallCurvature,
};

pub const R: f64 = 0.002;
pub const RHO: f64 = 7850.0;
pub const E: f64 = 2e9;
pub const NU: f64 = 0.3;

pub fn params(dt: f64, mu: f64, damping: Damping, container: Container, drive: Drive) -> Params {
    Params {
        dt,
        pair: ContactLaw::pair(E, NU, mu, damping),
        wall: ContactLaw::rigid_wall(E, NU, mu, damping),
        wall_lever_overlap: 0.5,
        wall_curvature: WallCurvature::Flat,
        cone_history: ConeHistory::Continuous,
        container,
        drive,
        blade: None,
        skin: 4e-4,
        threads: 1,
        reorder: false,
        guards: Guards {
            max_overlap_fraction: 0.2,
            escape_margin: 0.01,
        },
    }
}

/// Sinusoidal shaking at f = 200 Hz and peak acceleration `gamma` g, starting at `start`.
pub fn shaking(gamma: f64, start: f64, frame: shaker::dem::Frame) -> Drive {
    let (g, f) = (9.81, 200.0);
    let w = 2.0 * std::f64::consts::PI * f;
    Drive {
        gravity: g,
        amplitude: gamma * g / (w * w),
        omega: w,
        start,
        frame,
    }
}

pub fn sim(p: Params, grains: &[([f64; 3], [f64; 3], [f64; 3])]) -> Simulation {
    let mut s = State::default();
    for (x, v, w) in grains {
        s.push(*x, *v, *w, R, RHO);
    }
    Simulation::new(p, s, 0.0).expect("setup")
}

pub fn mass() -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

/// Run until grains 0 and 1 have touched and separated again; returns the maximum overlap.
pub fn collide_pair(s: &mut Simulation, max_steps: u64) -> f64 {
    let mut touched = false;
    let mut dmax: f64 = 0.0;
    for _ in 0..max_steps {
        s.advance().expect("step");
        let x = &s.state.x;
        let d = ((x[0][0] - x[1][0]).powi(2)
            + (x[0][1] - x[1][1]).powi(2)
            + (x[0][2] - x[1][2]).powi(2))
        .sqrt();
        let delta = 2.0 * R - d;
        if delta > 0.0 {
            touched = true;
            dmax = dmax.max(delta);
        } else if touched {
            s.advance().expect("step");
            return dmax;
        }
    }
    panic!("no complete collision in {max_steps} steps");
}

/// Run a grain against the walls until it has touched one and left again; max overlap.
pub fn bounce(s: &mut Simulation, max_steps: u64) -> f64 {
    let mut touched = false;
    let mut dmax: f64 = 0.0;
    for _ in 0..max_steps {
        s.advance().expect("step");
        let delta = R - s.state.x[0][2];
        if delta > 0.0 {
            touched = true;
            dmax = dmax.max(delta);
        } else if touched {
            s.advance().expect("step");
            return dmax;
        }
    }
    panic!("no complete bounce in {max_steps} steps");
}

/// The small shaken container of the DEM reference runs (tests/dem_bits.rs, dem_blade.rs):
/// R = 15 mm, 60 mm high, a raised cone (h = 2 mm, cap 3 mm), Gamma = 30 from t = 2 ms in the
/// container frame, dt = 1e-6 s, mu = 0.3, e = 0.9; no blade.
pub fn small_shaken_cone() -> (Params, Container) {
    let drive = shaking(30.0, 0.002, shaker::dem::Frame::Container);
    let container = Container {
        radius: 0.015,
        height: 0.06,
        floor: shaker::dem::Floor::Up {
            h: 0.002,
            cap: 0.003,
        },
        side_and_lid: true,
        has_floor: true,
    };
    let p = params(
        1e-6,
        0.3,
        Damping::tsuji_for_restitution(0.9),
        container,
        drive,
    );
    (p, container)
}

//! The audit for the native DEM (`crate::dem`), run in-process with the same typed values as
//! the LAMMPS and LIGGGHTS decks: grain-grain law `ContactLaw::pair` (Hertz-Mindlin, Tsuji
//! damping), walls of the grains' material (`ContactLaw::pair` for the wall, as the LAMMPS
//! `hertz/material` and LIGGGHTS decks of the audit), wall lever arm R - delta/2.
//!
//! The moving-wall check uses the native engine's only moving wall, the lab-frame floor
//! z_w = A sin(w t): a grain resting on it at Gamma < 1 follows it with the quasi-static Hertz
//! overlap of m (g + a_wall(t)); a wall velocity missing from the damping adds a damping force
//! eta v_wall (several weights here) and shifts the overlap by a multiple of itself.

use super::checks::{
    self, slide_check, HertzDamping, SLIDE_E, SLIDE_MU, SLIDE_VN, SLIDE_VT, WALL_E,
};
use super::expect;
use super::{
    angmom_change, Check, Material, Oblique, ANGMOM_TOL, MEANING_ANGMOM, MEANING_MOVING_WALL,
};
use crate::dem::contact::damping::Damping;
use crate::dem::{
    ConeHistory, ContactLaw, Container, Drive, Frame, Guards, Params, Simulation, State,
    WallCurvature,
};
use anyhow::{Context, Result};

fn params(m: &Material, dt: f64, e: f64, container: Container, drive: Drive) -> Params {
    let law = ContactLaw::pair(m.young, m.poisson, m.friction, Damping::tsuji_from_input(e));
    Params {
        dt,
        pair: law,
        wall: law,
        wall_lever_overlap: 0.5,
        wall_curvature: WallCurvature::Flat,
        cone_history: ConeHistory::Continuous,
        container,
        drive,
        blade: None,
        skin: 0.1 * m.diameter,
        threads: 1,
        // grains are addressed by index below: keep the storage order
        reorder: false,
        guards: Guards::default(),
    }
}

fn sim(p: Params, grains: &[([f64; 3], [f64; 3], [f64; 3])], m: &Material) -> Result<Simulation> {
    let mut s = State::default();
    for (x, v, w) in grains {
        s.push(*x, *v, *w, m.radius(), m.density);
    }
    Simulation::new(p, s, 0.0).context("native DEM setup")
}

/// Run `n` steps sampling `f` every `every` steps (and at the start).
fn sample<T>(
    s: &mut Simulation,
    n: u64,
    every: u64,
    mut f: impl FnMut(&Simulation) -> T,
) -> Result<Vec<T>> {
    let mut out = vec![f(s)];
    for _ in 0..n / every {
        s.run(every).context("native DEM run")?;
        out.push(f(s));
    }
    Ok(out)
}

fn tail_mean(v: &[f64], from: f64) -> f64 {
    let t = &v[(v.len() as f64 * from) as usize..];
    t.iter().sum::<f64>() / t.len() as f64
}

/// Every native check.
pub fn audit(m: &Material) -> Result<Vec<Check>> {
    let mut out = Vec::new();
    let none = Container::none();

    // angular momentum across the oblique contact
    let o = Oblique::default();
    let g: Vec<_> = (0..2).map(|i| (o.x[i], o.v[i], o.omega[i])).collect();
    let mut s = sim(
        params(m, o.dt, m.restitution, none, Drive::gravity(0.0)),
        &g,
        m,
    )?;
    let rows = sample(&mut s, o.steps, 50, |s| {
        let (a, b) = (s.state.x[0], s.state.x[1]);
        let r = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        (s.angular_momentum(), r)
    })?;
    let rmin = rows.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    let n = rows.len();
    let mut c = Check::new(
        "angmom/native",
        angmom_change(rows[0].0, rows[n - 1].0),
        0.0,
        ANGMOM_TOL,
        "1",
    )
    .meaning(MEANING_ANGMOM)
    .detail(format!(
        "|dL|/|L| across one contact; min r12/d = {:.5}",
        rmin / m.diameter
    ));
    if !(rmin < m.diameter && rows[0].1 > m.diameter && rows[n - 1].1 > m.diameter) {
        c.pass = false;
        c.detail = "no complete contact".into();
    }
    out.push(c);

    // static overlap on a plane wall
    let mass = m.mass();
    let delta = expect::hertz_static_overlap(mass, 9.81, m.e_star(), m.radius());
    let floor = Container::floor_only();
    let mut s = sim(
        params(m, 1e-6, WALL_E, floor, Drive::gravity(9.81)),
        &[([0.0, 0.0, m.radius()], [0.0; 3], [0.0; 3])],
        m,
    )?;
    let z = sample(&mut s, 30_000, 100, |s| s.state.x[0][2])?;
    out.push(checks::static_overlap(
        tail_mean(&z, 0.7),
        m,
        "Hertz with E* = E/(2(1-nu^2)), wall of the grain material (ContactLaw::pair)",
    ));

    // head-on restitution
    let x = m.radius() + 0.0002;
    let mut s = sim(
        params(m, 1e-7, m.restitution, none, Drive::gravity(0.0)),
        &[
            ([-x, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0; 3]),
            ([x, 0.0, 0.0], [-0.5, 0.0, 0.0], [0.0; 3]),
        ],
        m,
    )?;
    s.run(8000).context("native DEM run")?;
    let e = s.state.v[0][0] - s.state.v[1][0];
    out.push(checks::restitution(
        "restitution/native-hertz-tsuji",
        -e,
        HertzDamping::Tsuji,
        m,
        |want| {
            format!(
                "input e = {} to Tsuji's alpha(e); its contact ODE gives {want:.4}",
                m.restitution
            )
        },
    ));

    // friction torque lever arm at a wall: sliding impact
    let soft = Material {
        young: SLIDE_E,
        friction: SLIDE_MU,
        ..*m
    };
    let mut s = sim(
        params(&soft, 2e-7, m.restitution, floor, Drive::gravity(0.0)),
        &[(
            [0.0, 0.0, m.radius() + 1e-4],
            [SLIDE_VT, 0.0, -SLIDE_VN],
            [0.0; 3],
        )],
        &soft,
    )?;
    s.run(6000).context("native DEM run")?;
    out.push(slide_check(
        s.state.omega[0][1],
        s.state.x[0][2],
        m,
        HertzDamping::Tsuji,
    ));

    // moving floor (lab frame), Gamma = 0.5 at 50 Hz
    let w = 2.0 * std::f64::consts::PI * 50.0;
    let amp = 0.5 * 9.81 / (w * w);
    let drive = Drive {
        gravity: 9.81,
        amplitude: amp,
        omega: w,
        start: 0.0,
        frame: Frame::Lab,
    };
    let mut s = sim(
        params(m, 1e-6, WALL_E, floor, drive),
        &[(
            [0.0, 0.0, m.radius() - delta],
            [0.0, 0.0, amp * w],
            [0.0; 3],
        )],
        m,
    )?;
    let (r, es) = (m.radius(), m.e_star());
    let dev = sample(&mut s, 40_000, 20, |s| {
        let t = s.time();
        let d = r - (s.state.x[0][2] - s.params.drive.wall_z(t));
        let a_w = -amp * w * w * (w * t).sin();
        d - expect::hertz_static_overlap(mass, 9.81 + a_w, es, r)
    })?;
    let last = &dev[dev.len() / 2..];
    let rms = (last.iter().map(|v| v * v).sum::<f64>() / last.len() as f64).sqrt() / delta;
    out.push(
        Check::new("wall/moving-floor", rms, 0.0, 0.05, "1")
            .meaning(MEANING_MOVING_WALL)
            .detail(format!(
                "rms of (delta - delta_qs(t)) / delta_0 on a lab-frame floor at Gamma = 0.5, 50 Hz: delta_qs from m (g + a_wall(t)); a wall velocity missing from the damping shifts delta by eta v_wall / k (A w = {:.4} m/s)",
                amp * w
            )),
    );
    Ok(out)
}

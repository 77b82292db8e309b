//! Values derived from a validated point: drive amplitude, grain mass, Hertz contact time and
//! the time-step bounds.

use super::schema::{Grains, Orientation};
use super::Point;
use serde::Serialize;
use std::f64::consts::PI;

/// Standard gravity used everywhere in the tool [m/s^2] (the reference decks use 9.81).
pub const G: f64 = 9.81;

/// Steps per contact time of the recommended time step.
pub const STEPS_PER_CONTACT_RECOMMENDED: f64 = 50.0;
/// Fewest steps per contact time accepted (physics.md: 1/20 to 1/70 are usual).
pub const STEPS_PER_CONTACT_MIN: f64 = 20.0;

/// Numbers derived from one resolved sweep point.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Derived {
    /// Angular frequency w = 2 pi f [rad/s].
    pub omega_drive: f64,
    /// Shaking amplitude A = Gamma g / (2 pi f)^2 [m].
    pub amplitude: f64,
    /// Peak container velocity A w [m/s].
    pub peak_wall_speed: f64,
    /// Impact speed used for the contact time: 2 A w, the largest relative speed of a grain
    /// launched by the floor and meeting it again, at least 0.1 m/s [m/s].
    pub impact_speed: f64,
    /// Grain mass m = rho pi d^3 / 6 [kg].
    pub grain_mass: f64,
    /// Pair effective modulus E* = E / (2 (1 - nu^2)) [Pa].
    pub effective_modulus: f64,
    /// Wall effective modulus: the container is of the grains' material, so a wall contact is one
    /// with a sphere of infinite radius of that material, E* = E / (2 (1 - nu^2)) [Pa] (what the
    /// unpatched LAMMPS walls get wrong, PITFALLS item 1).
    pub wall_effective_modulus: f64,
    /// Hertz contact time t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5) of two grains at `impact_speed` [s].
    pub contact_time: f64,
    /// Recommended time step t_c / 50 [s].
    pub recommended_timestep: f64,
    /// Largest time step accepted, t_c / 20 [s].
    pub max_timestep: f64,
    /// The time step in use [s]: `run.timestep`, or when absent the largest step not above
    /// t_c / 50 that divides `run.output_interval` ([`super::schedule::default_timestep`]).
    pub timestep: f64,
    /// Height of the floor's highest point at rest [m].
    pub floor_top: f64,
    /// Volume inside the container below the lid, floor excluded [m^3].
    pub container_volume: f64,
    /// Largest N that fits at random close packing (phi = 0.64) [-].
    pub max_grains: u64,
    /// Blade moment of inertia about z [kg m^2] (when a blade is present).
    pub blade_inertia: Option<f64>,
}

/// Grain mass m = rho pi d^3 / 6.
pub fn grain_mass(g: &Grains) -> f64 {
    g.density * PI * g.diameter.powi(3) / 6.0
}

/// Hertz contact duration of two equal spheres (diameter d, mass m) meeting at speed v:
/// t_c = 2.87 (m*^2 / (R* E*^2 v))^(1/5), m* = m/2, R* = d/4, E* = E / (2 (1 - nu^2)).
pub fn hertz_contact_time(g: &Grains, v: f64) -> f64 {
    let m_eff = grain_mass(g) / 2.0;
    let r_eff = g.diameter / 4.0;
    let e_eff = g.young_modulus / (2.0 * (1.0 - g.poisson_ratio.powi(2)));
    2.87 * (m_eff * m_eff / (r_eff * e_eff * e_eff * v)).powf(0.2)
}

/// Height of the highest floor point at rest: the cap (up), the rim (down) or 0 (flat).
pub fn floor_top(c: &super::schema::Container) -> f64 {
    match c.orientation {
        Orientation::Up => c.cone_apex_height,
        Orientation::Down => c.cone_apex_height * (1.0 - c.cap_radius / c.radius),
        Orientation::Flat => 0.0,
    }
}

/// Volume between the floor z_f(r) and the lid: int_0^R 2 pi r (H - z_f(r)) dr, with z_f the
/// flat cap for r < r_cap and the cone (slope h/R) beyond it.
pub fn container_volume(c: &super::schema::Container) -> f64 {
    let (r, h, a) = (c.radius, c.cone_apex_height, c.cap_radius);
    let cyl = PI * r * r * c.height;
    // Volume under the surface z(r) = s (r - a) for a <= r <= R (s = h/R): 2 pi s int (r - a) r dr.
    let s = h / r;
    let under_rising = 2.0 * PI * s * ((r.powi(3) - a.powi(3)) / 3.0 - a * (r * r - a * a) / 2.0);
    match c.orientation {
        Orientation::Flat => cyl,
        // up: solid fills z <= h - s (r - a): cylinder of height h minus the rising part's volume.
        Orientation::Up => cyl - (PI * r * r * h - under_rising),
        // down: the floor z(r) = s (r - a) rises from the cap at z = 0 to the rim.
        Orientation::Down => cyl - under_rising,
    }
}

/// Moment of inertia of a rectangular plate (length L along x, thickness t along y) about z
/// through its centre: I = M (L^2 + t^2) / 12, M = rho L t H.
pub fn plate_inertia(density: f64, length: f64, thickness: f64, height: f64) -> f64 {
    let mass = density * length * thickness * height;
    mass * (length * length + thickness * thickness) / 12.0
}

impl Derived {
    pub fn of(p: &Point) -> Self {
        let sys = &p.config.system;
        let g = &sys.grains;
        let omega_drive = 2.0 * PI * p.config.drive.frequency;
        let amplitude = p.gamma * G / (omega_drive * omega_drive);
        let peak_wall_speed = amplitude * omega_drive;
        let impact_speed = (2.0 * peak_wall_speed).max(0.1);
        let contact_time = hertz_contact_time(g, impact_speed);
        let recommended_timestep = contact_time / STEPS_PER_CONTACT_RECOMMENDED;
        let container_volume = container_volume(&sys.container);
        let grain_volume = PI * g.diameter.powi(3) / 6.0;
        let blade = &sys.blade;
        let blade_inertia = blade.enabled.then(|| {
            blade.inertia.unwrap_or_else(|| {
                plate_inertia(
                    blade.density.unwrap_or(0.0),
                    blade.length,
                    blade.thickness,
                    blade.height,
                )
            })
        });
        Self {
            omega_drive,
            amplitude,
            peak_wall_speed,
            impact_speed,
            grain_mass: grain_mass(g),
            effective_modulus: g.young_modulus / (2.0 * (1.0 - g.poisson_ratio.powi(2))),
            wall_effective_modulus: g.young_modulus / (2.0 * (1.0 - g.poisson_ratio.powi(2))),
            contact_time,
            recommended_timestep,
            max_timestep: contact_time / STEPS_PER_CONTACT_MIN,
            timestep: p.config.run.timestep.unwrap_or_else(|| {
                super::schedule::default_timestep(
                    recommended_timestep,
                    p.config.run.output_interval,
                )
            }),
            floor_top: floor_top(&sys.container),
            container_volume,
            max_grains: (0.64 * container_volume / grain_volume).floor() as u64,
            blade_inertia,
        }
    }
}

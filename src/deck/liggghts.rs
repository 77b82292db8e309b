//! LIGGGHTS 3.8.0 decks for the shaken cylinder: the same system as `deck::lammps` from the
//! same point (its [`lammps::plan`] gives every number: time step, steps, drive, box, insertion
//! lattice), with LIGGGHTS's own syntax: the templates `lammps_inputs/liggghts/in.shaker` and
//! `mesh.lmp` (and `lammps_inputs/{header,series}.lmp`), filled by [`render`].
//!
//! Files of a run directory: `in.shaker` (the deck), `grains.data` (atom_style granular: the
//! grains on a random subset of the insertion lattice, small random velocities with zero total
//! momentum and zero L_z), `side.stl`, `floor.stl`, `lid.stl` (walls, `deck::stl`). Outputs:
//! `series.dat` (fix print: step, Omega, Omega_I, z_w, kinetic energy, bed height
//! (`deck::lammps::bulk_series`)[, blade omega], `%.15g`), `dump.bin` (binary, old
//! header without magic), optionally `dump.txt` and `spin.txt` (id radius omega, `%.17g`), and
//! `log.liggghts`.
//!
//! Physics (physics.md section 5): `pair_style gran model hertz tangential history`: Hertz
//! normal force k_n = (4/3) E* sqrt(R* delta) with LIGGGHTS's restitution damping
//! gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), beta = ln e / sqrt(ln^2 e + pi^2),
//! S_n = 2 E* sqrt(R* delta); tangential spring k_t = 8 G* sqrt(R* delta) with history,
//! damping gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*), S_t = 8 G* sqrt(R* delta), Coulomb limit
//! mu |F_n|. The walls are STL meshes of the grains' material (atom type 2 with the grains' E
//! and nu, so the wall E* = E / (2 (1 - nu^2)) like the LAMMPS deck's corrected walls) and the
//! wall friction in the type pair (1, 2).
//!
//! Restitution: with `damping = "restitution"` the configured e is LIGGGHTS's input (its own
//! law, as the native `Damping::Restitution`); with `damping = "tsuji"` e is the physical
//! head-on restitution and the input is the e_in whose LIGGGHTS law restitutes e
//! ([`input_restitution`]: 0.8999996 for 0.9; the reduced Hertz ODE of LIGGGHTS's law gives
//! 0.9000004 for 0.9, and the real LIGGGHTS bounce 0.90002 at dt = 1e-7). `viscoelastic` has no LIGGGHTS counterpart.
//!
//! Drive (physics.md section 1, time origin t_s = end of settling): LIGGGHTS 3.8.0 accepts
//! `fix gravity v_geff vector 0 0 -1` with an equal-style variable (checked: a free grain
//! follows v_z = -g t + (Gamma g / w)(1 - cos w t)), so the container frame is the same as in
//! LAMMPS: static meshes, g_eff(t) = -g + A w^2 sin(w (t - t_s)) and the grains' v_z shifted by
//! -A w at t_s. The lab frame moves the meshes with `fix move/mesh ... wiggle amplitude 0 0 A
//! period 2pi/w`, defined after the settling run: LIGGGHTS's wiggle is A sin(w (t - t_def))
//! from the time t_def the fix is defined (not LAMMPS wall/gran's A (1 - cos w t),
//! PITFALLS item 5), so defining it at t_s gives z_w = A sin(w (t - t_s)).
//!
//! Blade: the same fused spheres as the LAMMPS deck (`lammps::BladeGeom`, atom type 3, the
//! grains' material), one `fix rigid single` body with force off and only the z torque on
//! (LIGGGHTS 3.8.0 accepts the LAMMPS syntax); gravity, integration, walls and Omega act on the
//! grains (type 1) only, and the blade's omega_z is the fifth column of `series.dat`.
//! Not available: restarts (a LIGGGHTS run always starts afresh).

use super::lammps::{self, Plan};
use super::stl::{self, Mesh};
use super::template::{
    self,
    Value::{self, Int, Num, Word},
};
use super::{num, Deck};
use crate::config::{Damping, Frame, Point};
use crate::deck::restitution;
use crate::series::AXIS_R2_MIN;
use anyhow::{bail, Result};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use std::fmt::Write;

/// Name of the deck.
pub const MAIN: &str = "in.shaker";
/// Name of the grains' data file.
pub const DATA: &str = "grains.data";
/// Name of the on-the-fly series file.
pub const SERIES: &str = "series.dat";
/// Name of the binary dump.
pub const DUMP_BIN: &str = "dump.bin";
/// Name of the text dump.
pub const DUMP_TXT: &str = "dump.txt";
/// Columns of the dumps (the old binary header does not name them).
pub const DUMP_COLUMNS: [&str; 8] = ["id", "type", "x", "y", "z", "vx", "vy", "vz"];
/// Name of the spin dump (with the text dump): [`SPIN_COLUMNS`], `%.17g`.
pub const SPIN_TXT: &str = "spin.txt";
/// Columns of the spin dump.
pub const SPIN_COLUMNS: [&str; 5] = ["id", "radius", "omegax", "omegay", "omegaz"];
/// Name of the blade's binary dump.
pub const BLADE_BIN: &str = "blade.bin";
/// Columns of the blade's dump.
pub const BLADE_COLUMNS: [&str; 10] = [
    "id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz",
];
/// Young moduli above this need `hard_particles yes` in SI units.
pub const SOFT_LIMIT: f64 = 1e9;

/// Deck options that are not part of the physics configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Segments of the circular meshes (`stl::MIN_SEGMENTS..=stl::MAX_SEGMENTS`).
    pub segments: u32,
    /// Also write a text dump (`%.10g`).
    pub text_dump: bool,
    /// Start from this state instead of the deck's own lattice insertion ([`grains`]): an
    /// `atom_style sphere` data file (`deck::data::write_lammps_data`); its type-1 grains
    /// (positions, velocities, angular velocities) become the grains of [`DATA`], whose
    /// `atom_style granular` columns are the same (id type diameter density x y z;
    /// id vx vy vz wx wy wz), diameter and density from the configuration.
    pub initial_state: Option<std::path::PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            segments: stl::DEFAULT_SEGMENTS,
            text_dump: false,
            initial_state: None,
        }
    }
}

/// The LIGGGHTS input restitution whose law (alpha = -sqrt(5) beta(e_in)) restitutes `e` in a
/// head-on Hertz impact (bisection on `restitution::hertz_restitution`).
pub fn input_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 1.0;
    }
    let (mut lo, mut hi) = (1e-6f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution::hertz_restitution(restitution::liggghts_alpha(mid)) < e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The coefficientRestitution LIGGGHTS is given for the point's damping law.
pub fn deck_restitution(point: &Point) -> Result<f64> {
    let g = &point.config.system.grains;
    match g.damping {
        Damping::Restitution => Ok(g.restitution),
        Damping::Tsuji => Ok(input_restitution(g.restitution)),
        Damping::Viscoelastic => bail!(
            "system.grains.damping = \"viscoelastic\" has no LIGGGHTS counterpart (use \"restitution\" or \"tsuji\")"
        ),
    }
}

/// Grain positions and velocities of the data file: a random subset (seeded by the point's
/// seed) of the lattice sites `plan` uses, uniform velocities of rms speed 5 cm/s with the
/// mean velocity and the rigid rotation Omega_I = sum L_z / sum r^2 removed.
pub fn grains(point: &Point, p: &Plan) -> Vec<([f64; 3], [f64; 3])> {
    let a = p.lattice;
    let n = (p.ins_radius / a).ceil() as i64 + 1;
    let k0 = ((p.ins_z[0] / a) + 0.5).round() as i64;
    let k1 = ((p.ins_z[1] / a) - 0.5).round() as i64;
    let mut sites = vec![];
    for k in k0..=k1 {
        for i in -n..n {
            for j in -n..n {
                let (x, y) = ((i as f64 + 0.5) * a, (j as f64 + 0.5) * a);
                if x * x + y * y <= p.ins_radius * p.ins_radius {
                    sites.push([x, y, k as f64 * a]);
                }
            }
        }
    }
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(point.seed);
    sites.shuffle(&mut rng);
    sites.truncate(point.config.run.n_grains as usize);
    let v_max = 0.05; // uniform on [-v, v]^3: rms speed v
    let mut v: Vec<[f64; 3]> = sites
        .iter()
        .map(|_| {
            [
                rng.random_range(-v_max..v_max),
                rng.random_range(-v_max..v_max),
                rng.random_range(-v_max..v_max),
            ]
        })
        .collect();
    let m = v.len().max(1) as f64;
    let mean: Vec<f64> = (0..3)
        .map(|k| v.iter().map(|u| u[k]).sum::<f64>() / m)
        .collect();
    for u in &mut v {
        for k in 0..3 {
            u[k] -= mean[k];
        }
    }
    let (mut lz, mut r2) = (0.0, 0.0);
    for (x, u) in sites.iter().zip(&v) {
        lz += x[0] * u[1] - x[1] * u[0];
        r2 += x[0] * x[0] + x[1] * x[1];
    }
    let om = if r2 > 0.0 { lz / r2 } else { 0.0 };
    for (x, u) in sites.iter().zip(v.iter_mut()) {
        u[0] += om * x[1];
        u[1] -= om * x[0];
    }
    sites.into_iter().zip(v).collect()
}

/// Grains (position, velocity, angular velocity) of the data file: the given initial state,
/// or the deck's own insertion ([`grains`], at rest).
fn data_grains(point: &Point, p: &Plan, opts: &Options) -> Result<Vec<[[f64; 3]; 3]>> {
    let Some(path) = opts.initial_state.as_ref().or(point.initial_bed.as_ref()) else {
        return Ok(grains(point, p)
            .into_iter()
            .map(|(x, v)| [x, v, [0.0; 3]])
            .collect());
    };
    let st = crate::deck::data::read_lammps_data(path)?;
    if st.len() as u64 != point.config.run.n_grains {
        bail!(
            "{}: {} grains, run.n_grains is {}",
            path.display(),
            st.len(),
            point.config.run.n_grains
        );
    }
    Ok((0..st.len())
        .map(|i| [st.x[i], st.v[i], st.omega[i]])
        .collect())
}

fn data_file(point: &Point, p: &Plan, opts: &Options) -> Result<String> {
    let g = &point.config.system.grains;
    let atoms = data_grains(point, p, opts)?;
    let blade: Vec<(f64, f64)> = p
        .blade
        .as_ref()
        .map(|b| b.centres.clone())
        .unwrap_or_default();
    if (atoms.len() as u64) < point.config.run.n_grains {
        bail!(
            "the insertion lattice holds {} sites, {} grains asked",
            atoms.len(),
            point.config.run.n_grains
        );
    }
    let mut s = format!(
        "shaker {} grains, point {} (seed {})\n\n{} atoms\n3 atom types\n\n",
        env!("CARGO_PKG_VERSION"),
        point.id,
        point.seed,
        atoms.len() + blade.len()
    );
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{} {} {ax}lo {ax}hi", num(p.box_lo[k]), num(p.box_hi[k]));
    }
    s.push_str("\nAtoms\n\n");
    for (i, [x, _, _]) in atoms.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} 1 {} {} {} {} {}",
            i + 1,
            num(g.diameter),
            num(g.density),
            num(x[0]),
            num(x[1]),
            num(x[2])
        );
    }
    let (bd, brho) = p
        .blade
        .as_ref()
        .map(|b| (b.sphere_diameter, b.density))
        .unwrap_or_default();
    for (k, (x, z)) in blade.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} 3 {} {} {} 0e0 {}",
            atoms.len() + k + 1,
            num(bd),
            num(brho),
            num(*x),
            num(*z)
        );
    }
    s.push_str("\nVelocities\n\n");
    for (i, [_, v, w]) in atoms.iter().enumerate() {
        let _ = writeln!(
            s,
            "{} {} {} {} {} {} {}",
            i + 1,
            num(v[0]),
            num(v[1]),
            num(v[2]),
            num(w[0]),
            num(w[1]),
            num(w[2])
        );
    }
    for k in 0..blade.len() {
        let _ = writeln!(s, "{} 0e0 0e0 0e0 0e0 0e0 0e0", atoms.len() + k + 1);
    }
    Ok(s)
}

/// The meshes (name, mesh) of the container of `point` with `segments` segments; the side wall
/// reaches from one grain diameter below the floor's lowest point to the lid (all meshes move
/// together in the lab frame).
pub fn meshes(point: &Point, segments: u32) -> Result<Vec<(&'static str, Mesh)>> {
    let c = &point.config.system.container;
    let z0 = stl::floor_height(c, c.radius).min(stl::floor_height(c, 0.0))
        - point.config.system.grains.diameter;
    Ok(vec![
        ("side", Mesh::cylinder(c.radius, z0, c.height, segments)?),
        ("floor", Mesh::floor(c, segments)?),
        ("lid", Mesh::disc(c.radius, c.height, segments)?),
    ])
}

/// The fresh-start deck (lammps_inputs/liggghts/in.shaker and mesh.lmp), the data file and
/// the meshes.
pub fn render(point: &Point, opts: &Options) -> Result<Deck> {
    let p = lammps::plan(point)?;
    let g = &point.config.system.grains;
    let t = template::get("liggghts/in.shaker");
    let mesh = template::get("liggghts/mesh.lmp");
    let meshes = meshes(point, opts.segments)?;
    let mut s = super::header(point, "LIGGGHTS 3.8.0 deck")?;
    s += &t.text("screen")?;
    s += &t.text("settings")?;
    if g.young_modulus > SOFT_LIMIT {
        s += &t.fill("hard_particles", &[("E", Num(g.young_modulus))])?;
    }
    s += &t.text("data")?;
    if p.blade.is_some() {
        s += &t.text("blade_groups")?;
    }
    s += &t.fill("contact", &contact(point, &p)?)?;
    let (ts, w, dt) = (Num(p.settle_time), Num(p.omega), Num(p.dt));
    s += &t.fill(
        "drive",
        &[("ts", ts), ("a", Num(p.amplitude)), ("w", w), ("dt", dt)],
    )?;
    let lab = p.frame == Frame::Lab;
    s += &super::gravity(t, &p)?;

    let facets: usize = meshes.iter().map(|(_, m)| m.facets.len()).sum();
    let radius = point.config.system.container.radius;
    s += &mesh.fill(
        "meshes",
        &[
            ("facets", Int(facets as u64)),
            ("segments", Int(opts.segments.into())),
            ("sag", Num(stl::radial_sag(radius, opts.segments))),
        ],
    )?;
    s += &t.text("integrate")?;
    if let Some(b) = &p.blade {
        s += &t.fill(
            "blade",
            &[("n", Int(b.centres.len() as u64)), ("z", Num(b.z_bottom))],
        )?;
    }
    s += &t.fill("omega", &[("axis", Num(AXIS_R2_MIN))])?;
    s += &super::shared_series(point, &p)?;
    s += &outputs(&p, opts)?;
    s += &t.fill("settle", &[("steps", Int(p.settle_steps))])?;
    if lab {
        let period = 2.0 * std::f64::consts::PI / p.omega;
        s += &mesh.fill(
            "wiggle",
            &[("a", Num(p.amplitude)), ("period", Num(period))],
        )?;
    } else {
        s += &t.fill("kick", &[("v", Num(-p.amplitude * p.omega))])?;
    }
    s += &t.fill("shake", &[("steps", Int(p.total_steps - p.settle_steps))])?;
    let mut files = vec![
        (MAIN.to_string(), s),
        (DATA.to_string(), data_file(point, &p, opts)?),
    ];
    for (name, m) in &meshes {
        files.push((format!("{name}.stl"), m.to_stl(name)));
    }
    Ok(Deck { files })
}

/// The values of section contact: the materials of the three atom types (grains, walls,
/// blade: all the grains' E and nu), LIGGGHTS's input restitution, the friction of the
/// grain-grain and grain-wall pairs, the neighbour skin d / 10 and the time step.
fn contact(point: &Point, p: &Plan) -> Result<Vec<(&'static str, Value)>> {
    let g = &point.config.system.grains;
    let law = match g.damping {
        Damping::Tsuji => "Tsuji",
        Damping::Restitution => "Restitution",
        Damping::Viscoelastic => "Viscoelastic",
    };
    Ok(vec![
        ("skin", Num(0.1 * g.diameter)),
        ("E", Num(g.young_modulus)),
        ("nu", Num(g.poisson_ratio)),
        ("e", Num(deck_restitution(point)?)),
        ("e_conf", Num(g.restitution)),
        ("law", Word(law)),
        ("mu", Num(g.friction)),
        ("mu_w", Num(g.wall_friction.unwrap_or(g.friction))),
        ("dt", Num(p.dt)),
    ])
}

/// The series file, thermo and the dumps (sections outputs, dump, dump_blade, dump_text).
fn outputs(p: &Plan, opts: &Options) -> Result<String> {
    let t = template::get("liggghts/in.shaker");
    let blade = p.blade.is_some();
    let ring = p.ring.is_some();
    let mut s = t.fill(
        "outputs",
        &[
            ("every", Int(p.output_every)),
            ("blade_value", Word(if blade { " ${bomega}" } else { "" })),
            ("ring_value", Word(if ring { " ${OmR}" } else { "" })),
            ("blade_title", Word(if blade { " bomega" } else { "" })),
            ("ring_title", Word(if ring { " OmR" } else { "" })),
            ("thermo_every", Int(p.thermo_every)),
        ],
    )?;
    if let Some(n) = p.dump_every {
        let every = [("every", Int(n))];
        s += &t.fill("dump", &every)?;
        if blade {
            s += &t.fill("dump_blade", &every)?;
        }
        if opts.text_dump {
            s += &t.fill("dump_text", &every)?;
        }
    }
    Ok(s)
}

//! LAMMPS decks (Debian 20220106 = 29 Sep 2021 code) for the shaken cylinder.
//!
//! Files of a run directory:
//! - `in.shaker`: fresh start (segment 0): settings, box, grains (and blade), `include in.model`,
//!   then the settling and shaking runs;
//! - `in.model`: the physics and the outputs, shared by `in.shaker` and the resume decks;
//! - `in.resume` ([`render_resume`]): `read_restart` of the newest restart file, `include in.model`,
//!   and the runs left.
//!
//! Outputs of segment k (0 = fresh start, k = k-th resume): `series.k.dat` (fix ave/time: step,
//! Omega, Omega_I, blade omega, wall position, kinetic energy, bed height; [`bulk_series`]),
//! `dump.k.bin` / `dump.k.txt` (with the text dump also `spin.k.txt`: id radius omega, %.17g), `restart.<step>`.
//!
//! The drive (physics.md section 1; time origin at the end of settling t_s = settle_time):
//! lab frame z_w(t) = A sin(w (t - t_s)) for t > t_s; container frame g_eff(t) = -g + A w^2
//! sin(w (t - t_s)), and the grains get the velocity -A w at t_s (the lab wall starts at speed
//! +A w), so z_lab = z_container + z_w(t) and v_lab = v_container + A w cos(w (t - t_s)) hold
//! exactly in both modes from t_s on. Time in the drive is `step * dt` (read_restart resets
//! LAMMPS's `time`).
//!
//! Blade mount (physics.md section 1): in both frames the blade's axle is static in the deck's
//! coordinates, so in the container frame it moves with the container (lid mount) and in the
//! lab frame it is fixed in the lab (the schema's clearance then includes A).
//!
//! Continuation: `write_restart` keeps the contact histories, but LAMMPS recomputes the forces
//! of the restart step with full-step velocities, so a resumed run with velocity-dependent
//! damping continues the uninterrupted one closely, not bit for bit (tests/lammps_resume.rs).

use super::restitution;
use super::{num, Deck};
use crate::config::{Damping, Frame, Orientation, Point, G};
use crate::series::AXIS_R2_MIN;
use anyhow::{bail, Result};
use std::fmt::Write;

/// Boltzmann constant of LAMMPS's `units si` [J/K].
const BOLTZ_SI: f64 = 1.380649e-23;

/// Name of the main input of a fresh start.
pub const MAIN: &str = "in.shaker";
/// Name of the shared physics/output include file.
pub const MODEL: &str = "in.model";
/// Name of the resume input.
pub const RESUME: &str = "in.resume";

/// Options of a deck that are not part of the physics configuration.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Options {
    /// Also write text dumps (`%.10g`) beside the binary ones.
    pub text_dump: bool,
    /// The `lmp` that runs the deck carries `patches/0003-fix-wall-gran-material-mixing`
    /// (`shaker engine build --patched`): its walls already use E / (2 (1 - nu^2)), so E itself
    /// is passed instead of the stock build's workaround E / (1 + nu) (PITFALLS item 1).
    pub patched_walls: bool,
    /// Start from this state instead of inserting grains: an `atom_style sphere` data file
    /// (type-1 grains, 2 atom types, the box of [`plan`]; `engine::bed::write_lammps_data`).
    /// The deck carries a verbatim copy as [`INITIAL_DATA`] and `read_data`s it in place of
    /// the lattice, `create_atoms ... subset` and `velocity create` lines; settling, the
    /// container-frame kick, shaking and the outputs are unchanged.
    pub initial_state: Option<std::path::PathBuf>,
}

/// Name of the deck's copy of [`Options::initial_state`].
pub const INITIAL_DATA: &str = "initial.data";

/// The blade as the deck builds it: a single row of fused spheres in the x-z plane.
#[derive(Debug, Clone, PartialEq)]
pub struct BladeGeom {
    /// Sphere diameter (= blade thickness) [m].
    pub sphere_diameter: f64,
    /// Sphere centres (x, z) [m], y = 0; symmetric about the axis so the centre of mass is on it.
    pub centres: Vec<(f64, f64)>,
    /// Sphere density that gives the configured moment of inertia about z [kg/m^3]:
    /// I = rho V_s sum_i (x_i^2 + (2/5) a^2), a the sphere radius, V_s its volume.
    pub density: f64,
    /// Lower edge and top of the blade [m].
    pub z_bottom: f64,
    pub z_top: f64,
}

/// Every number the deck uses, derived from the point.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub dt: f64,
    pub settle_steps: u64,
    pub total_steps: u64,
    pub output_every: u64,
    pub dump_every: Option<u64>,
    pub restart_every: Option<u64>,
    pub thermo_every: u64,
    pub amplitude: f64,
    pub omega: f64,
    pub settle_time: f64,
    pub frame: Frame,
    /// Tsuji input (or the viscoelastic eta_n0) of `pair_coeff`.
    pub damping_coeff: f64,
    /// Young modulus passed to the walls of the stock build: E / (1 + nu) (PITFALLS item 1);
    /// a patched build gets E ([`Options::patched_walls`]).
    pub wall_modulus: f64,
    /// Tangential stiffness coefficient 8 G* = 2 E / ((2 - nu)(1 + nu)) passed to pair and walls
    /// (PITFALLS item 4b).
    pub kt: f64,
    pub seed: u32,
    pub blade: Option<BladeGeom>,
    pub box_lo: [f64; 3],
    pub box_hi: [f64; 3],
    /// Lowest z of the side wall and of the up-cone region [m].
    pub z_bottom: f64,
    /// Insertion region: radius and z range of the lattice sites, lattice spacing [m].
    pub ins_radius: f64,
    pub ins_z: [f64; 2],
    pub lattice: f64,
    /// `[r_min, r_max]` of the series `omega_ring` (`[analysis] omega_ring`), when it is set.
    pub ring: Option<[f64; 2]>,
}

/// Lattice sites x = (i + 1/2) a, y = (j + 1/2) a inside radius r, outside the blade slot.
fn sites_per_layer(a: f64, r: f64, slot: Option<(f64, f64)>) -> u64 {
    let n = (r / a).ceil() as i64 + 1;
    let mut count = 0;
    for i in -n..n {
        for j in -n..n {
            let (x, y) = ((i as f64 + 0.5) * a, (j as f64 + 0.5) * a);
            let in_slot = slot.is_some_and(|(hx, hy)| x.abs() <= hx && y.abs() <= hy);
            if x * x + y * y <= r * r && !in_slot {
                count += 1;
            }
        }
    }
    count
}

/// Derive the deck's numbers from a validated point.
pub fn plan(point: &Point) -> Result<Plan> {
    let cfg = &point.config;
    let d = point.derived();
    let g = &cfg.system.grains;
    let c = &cfg.system.container;
    let run = &cfg.run;
    if run.n_grains == 0 {
        bail!("run.n_grains is 0: nothing to simulate");
    }
    // PITFALLS item 3: a cone cap below the grain radius gives NaN or lost grains
    if c.orientation != Orientation::Flat && c.cap_radius < 0.5 * g.diameter {
        bail!(
            "system.container.cap_radius {:e} m is below the grain radius {:e} m (PITFALLS item 3)",
            c.cap_radius,
            0.5 * g.diameter
        );
    }
    let dt = d.timestep;
    // the one schedule computation (config check and the native engine use it too)
    let sched = crate::config::Schedule::of(run, dt)
        .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
    let settle_steps = sched.settle_steps;
    let output_every = sched.sample_every;
    let dump_every = sched.dump_every;
    let restart_every = sched.restart_every;
    let total_steps = sched.total_steps();
    let thermo_every = (total_steps / 200).max(1);
    let nu = g.poisson_ratio;
    let damping_coeff = match g.damping {
        Damping::Tsuji => restitution::tsuji_input(g.restitution),
        Damping::Restitution => restitution::liggghts_input(g.restitution),
        Damping::Viscoelastic => match g.viscoelastic_eta {
            Some(eta) => eta,
            None => {
                bail!("system.grains.viscoelastic_eta is required with damping = \"viscoelastic\"")
            }
        },
    };
    let amp = d.amplitude;
    let lab = cfg.drive.frame == Frame::Lab;
    let swing = if lab { amp } else { 0.0 };
    let z_bottom = -(10.0 * g.diameter + 2.0 * swing);
    let blade = if cfg.system.blade.enabled {
        Some(blade_geom(point)?)
    } else {
        None
    };
    // insertion: simple cubic lattice of spacing 1.05 d above the floor, off the axis
    let lattice = 1.05 * g.diameter;
    let ins_radius = c.radius - 0.6 * g.diameter;
    let slot = blade.as_ref().map(|_| {
        let b = &cfg.system.blade;
        (
            0.5 * b.length + 0.6 * g.diameter,
            0.5 * b.thickness + 0.6 * g.diameter,
        )
    });
    let z0 = d.floor_top + g.diameter;
    let k0 = (z0 / lattice).ceil();
    let per_layer = sites_per_layer(lattice, ins_radius, slot);
    if per_layer == 0 {
        bail!(
            "the container radius {:e} m holds no grain of diameter {:e} m",
            c.radius,
            g.diameter
        );
    }
    // 15 % more sites than grains, plus one layer: create_atoms picks a random subset
    let layers = ((1.15 * run.n_grains as f64) / per_layer as f64).ceil() + 1.0;
    let ins_z = [(k0 - 0.5) * lattice, (k0 + layers - 0.5) * lattice];
    if ins_z[1] + 0.5 * g.diameter > c.height {
        bail!(
            "{} grains need lattice layers up to z = {:e} m at insertion, above the lid at {:e} m: raise system.container.height",
            run.n_grains,
            ins_z[1],
            c.height
        );
    }
    let half = c.radius + 2.0 * g.diameter;
    Ok(Plan {
        dt,
        settle_steps,
        total_steps,
        output_every,
        dump_every,
        restart_every,
        thermo_every,
        amplitude: amp,
        omega: d.omega_drive,
        settle_time: settle_steps as f64 * dt,
        frame: cfg.drive.frame,
        damping_coeff,
        wall_modulus: g.young_modulus / (1.0 + nu),
        kt: 2.0 * g.young_modulus / ((2.0 - nu) * (1.0 + nu)),
        seed: (point.seed % 900_000_000) as u32 + 1,
        blade,
        box_lo: [-half, -half, z_bottom - g.diameter],
        box_hi: [half, half, c.height + swing + 2.0 * g.diameter],
        z_bottom,
        ins_radius,
        ins_z,
        lattice,
        ring: cfg.analysis.omega_ring,
    })
}

fn blade_geom(point: &Point) -> Result<BladeGeom> {
    let b = &point.config.system.blade;
    let d = point.derived();
    let a = 0.5 * b.thickness;
    let spacing = a; // overlapping spheres: a fused plate of thickness 2a
    let row = |span: f64| -> Vec<f64> {
        let inner = (span - b.thickness).max(0.0);
        let n = (inner / spacing).ceil() as usize + 1;
        if n == 1 {
            vec![0.0]
        } else {
            (0..n)
                .map(|i| -0.5 * inner + inner * i as f64 / (n - 1) as f64)
                .collect()
        }
    };
    let z_bottom = d.floor_top + b.clearance;
    let zc = z_bottom + 0.5 * b.height;
    let mut centres = vec![];
    for &z in &row(b.height) {
        for &x in &row(b.length) {
            centres.push((x, zc + z));
        }
    }
    let inertia = match d.blade_inertia {
        Some(i) if i > 0.0 => i,
        _ => bail!(
            "system.blade: the blade needs a positive moment of inertia (give inertia or density)"
        ),
    };
    let vs = 4.0 / 3.0 * std::f64::consts::PI * a.powi(3);
    let lever: f64 = centres.iter().map(|(x, _)| x * x + 0.4 * a * a).sum();
    Ok(BladeGeom {
        sphere_diameter: b.thickness,
        centres,
        density: inertia / (vs * lever),
        z_bottom,
        z_top: z_bottom + b.height,
    })
}

/// The grain-grain contact model (pair_coeff arguments after `* *`).
fn contact(point: &Point, p: &Plan, modulus: f64, friction: f64) -> String {
    let g = &point.config.system.grains;
    let damping = match g.damping {
        Damping::Viscoelastic => "viscoelastic",
        Damping::Tsuji | Damping::Restitution => "tsuji",
    };
    format!(
        "hertz/material {} {} {} tangential mindlin {} 1e0 {} damping {damping}",
        num(modulus),
        num(p.damping_coeff),
        num(g.poisson_ratio),
        num(p.kt),
        num(friction)
    )
}

fn header(out: &mut String, point: &Point, what: &str) {
    let _ = writeln!(out, "# shaker {} -- {what}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(
        out,
        "# point {} (Gamma = {}), seed {}, config hash {}",
        point.id,
        num(point.gamma),
        point.seed,
        point.config_hash()
    );
    let _ = writeln!(out, "# Generated from typed configuration values only; regenerate with `shaker deck` instead of editing.");
}

fn settings(out: &mut String, seg: u32) {
    let _ = writeln!(
        out,
        "variable    seg string {seg}    # output segment: 0 = fresh start, k = k-th resume"
    );
    out.push_str(
        "units       si\n\
         atom_style  sphere\n\
         atom_modify map array    # per-atom values in variables/thermo need the map (PITFALLS)\n\
         boundary    f f f\n\
         newton      off\n\
         comm_modify vel yes\n\
         processors  * * 1        # split x, y only: the box is tall, the grains sit at the bottom (PITFALLS)\n",
    );
}

/// The fresh-start deck: `in.shaker` and `in.model`.
pub fn render(point: &Point, opts: &Options) -> Result<Deck> {
    let p = plan(point)?;
    let cfg = &point.config;
    let g = &cfg.system.grains;
    let mut s = String::new();
    header(&mut s, point, "LAMMPS fresh start (segment 0)");
    settings(&mut s, 0);
    let initial = opts
        .initial_state
        .as_ref()
        .map(|path| {
            std::fs::read_to_string(path).map_err(|e| {
                anyhow::anyhow!("{}: cannot read the initial state: {e}", path.display())
            })
        })
        .transpose()?;
    if let Some(path) = &opts.initial_state {
        let _ = writeln!(
            s,
            "# grains: the given initial state ({}), copied verbatim as {INITIAL_DATA}",
            path.display()
        );
        let _ = writeln!(
            s,
            "read_data   {INITIAL_DATA}    # box, 2 atom types, type 1 grains with velocities"
        );
    } else {
        let _ = writeln!(
        s,
        "region      box block {} {} {} {} {} {} units box    # regions in box units, not lattice units (PITFALLS)",
        num(p.box_lo[0]),
        num(p.box_hi[0]),
        num(p.box_lo[1]),
        num(p.box_hi[1]),
        num(p.box_lo[2]),
        num(p.box_hi[2])
    );
        s.push_str("create_box  2 box    # type 1 grains, type 2 blade spheres\n");
    }
    if let Some(b) = &p.blade {
        let _ = writeln!(s, "# blade: {} fused spheres in the x-z plane, symmetric about the axis (centre of mass on it)", b.centres.len());
        for (x, z) in &b.centres {
            let _ = writeln!(
                s,
                "create_atoms 2 single {} 0e0 {} units box",
                num(*x),
                num(*z)
            );
        }
        let _ = writeln!(s, "set         type 2 diameter {}", num(b.sphere_diameter));
        let _ = writeln!(
            s,
            "set         type 2 density {}    # gives the configured moment of inertia about z",
            num(b.density)
        );
    }
    if initial.is_none() {
        let _ = writeln!(s, "# grains: a random subset of the sites of a simple cubic lattice (spacing 1.05 d) above the floor,");
        let _ = writeln!(
            s,
            "# no overlap; sites at (i + 1/2) a in x and y, so none is on the axis"
        );
        let _ = writeln!(s, "lattice     sc {} origin 0.5 0.5 0.0", num(p.lattice));
        let ins0 = if p.blade.is_some() { "ins0" } else { "ins" };
        let _ = writeln!(
            s,
            "region      {ins0} cylinder z 0e0 0e0 {} {} {} units box",
            num(p.ins_radius),
            num(p.ins_z[0]),
            num(p.ins_z[1])
        );
        if let Some(b) = &p.blade {
            let bl = &cfg.system.blade;
            let m = 0.6 * g.diameter;
            let _ = writeln!(
            s,
            "region      slot block {} {} {} {} {} {} side out units box    # keep the blade free",
            num(-0.5 * bl.length - m),
            num(0.5 * bl.length + m),
            num(-0.5 * bl.thickness - m),
            num(0.5 * bl.thickness + m),
            num(b.z_bottom - m),
            num(b.z_top + m)
        );
            s.push_str("region      ins intersect 2 ins0 slot\n");
        }
        let _ = writeln!(
            s,
            "create_atoms 1 region ins subset {} {}",
            cfg.run.n_grains, p.seed
        );
        let _ = writeln!(s, "set         type 1 diameter {}", num(g.diameter));
        let _ = writeln!(s, "set         type 1 density {}", num(g.density));
        // small random velocities (rms 5 cm/s) break the lattice's symmetry; `loop geom` makes them
        // independent of the MPI split, `mom yes rot yes` removes total momentum and angular momentum
        let v_rms: f64 = 0.05;
        let temp = crate::config::grain_mass(g) * v_rms * v_rms / (3.0 * BOLTZ_SI);
        if cfg.run.n_grains >= 3 {
            let _ = writeln!(s, "group       grains type 1");
            let _ = writeln!(
            s,
            "velocity    grains create {} {} dist uniform loop geom mom yes rot yes    # rms speed {} m/s",
            num(temp),
            p.seed,
            num(v_rms)
        );
        }
    }
    let _ = writeln!(s, "include     {MODEL}");
    runs(&mut s, &p, 0);
    let mut files = vec![(MAIN.into(), s), (MODEL.into(), model(point, &p, opts))];
    if let Some(text) = initial {
        files.push((INITIAL_DATA.into(), text));
    }
    Ok(Deck { files })
}

/// The resume deck (`in.resume`): continue from `restart.<step>` as output segment `seg`.
pub fn render_resume(point: &Point, restart_step: u64, seg: u32) -> Result<String> {
    let p = plan(point)?;
    if restart_step >= p.total_steps {
        bail!(
            "the restart at step {restart_step} is at or past the end of the run ({} steps)",
            p.total_steps
        );
    }
    let mut s = String::new();
    header(
        &mut s,
        point,
        &format!("LAMMPS resume from step {restart_step} (segment {seg})"),
    );
    settings(&mut s, seg);
    let _ = writeln!(s, "read_restart restart.{restart_step}    # write_restart keeps the contact history (write_data drops it)");
    let _ = writeln!(s, "include     {MODEL}");
    runs(&mut s, &p, restart_step);
    Ok(s)
}

/// The settling and shaking runs from `from_step` on (`run N upto`).
fn runs(s: &mut String, p: &Plan, from_step: u64) {
    if from_step < p.settle_steps {
        let _ = writeln!(
            s,
            "run         {} upto    # settling under plain gravity",
            p.settle_steps
        );
        if p.frame == Frame::Container {
            let _ = writeln!(
                s,
                "# container frame: the lab wall starts at speed +A w at t_s, so the grains get -A w here\n\
                 velocity    grains set NULL NULL {} sum yes units box",
                num(-p.amplitude * p.omega)
            );
        }
    } else if from_step == p.settle_steps && p.frame == Frame::Container {
        // a restart written exactly at t_s was written before the kick of the velocity
        let _ = writeln!(
            s,
            "velocity    grains set NULL NULL {} sum yes units box",
            num(-p.amplitude * p.omega)
        );
    }
    if from_step < p.settle_steps {
        // PITFALLS (found here): `FixWallGran::init()` applies Tsuji's polynomial alpha(e) to
        // the wall's damping coefficient on EVERY init, i.e. at the setup of every `run`
        // without `pre no`: the second run's walls damp with alpha(alpha(e_in)) (the pair
        // style converts once, in `coeff`). On workflows/ci.toml that left the bed 40 % colder
        // (KE 3.6e-4 vs 5.9e-4 J, bed height 6.0 vs 7.0 mm). So the shaking continues the
        // settling run with `pre no` (no init; the kick changes velocities only).
        let _ = writeln!(
            s,
            "run         {} upto pre no    # shaking (continues the settling run: no setup)",
            p.total_steps
        );
    } else {
        let _ = writeln!(s, "run         {} upto    # shaking", p.total_steps);
    }
}

/// The lines of the series `omega_ring` when the plan has a ring (the output column to add,
/// ` v_OmR`, or ""): Omega over the grains with r_min <= r <= r_max at each instant,
/// `series::omega_ring` (grains nearer the axis than AXIS_R2_MIN count 0 and are counted, an
/// empty ring gives 0).
pub(crate) fn ring_series(s: &mut String, p: &Plan) -> &'static str {
    let Some([lo, hi]) = p.ring else {
        return "";
    };
    s.push_str(
        "# Omega_ring = Omega over the grains with r_min <= r <= r_max (series::omega_ring)\n",
    );
    let _ = writeln!(
        s,
        "variable    inring atom (v_r2>={})*(v_r2<={})",
        num(lo * lo),
        num(hi * hi)
    );
    s.push_str("variable    omring atom v_omi*v_inring\n");
    s.push_str("compute     OmR grains reduce sum v_omring v_inring\n");
    s.push_str("variable    OmR equal c_OmR[1]/(c_OmR[2]+(c_OmR[2]<=0))\n");
    " v_OmR"
}

/// On-the-fly kinetic energy and bed height of the grains (needs `v_t`, `v_zw`), the same
/// estimators as `engine::native::{kinetic_energy, bed_height}`, shared with the LIGGGHTS deck:
/// - `v_KE` [J]: container frame, `sum (1/2) m |v - v_w e_z|^2` (`v_w` = A w cos(w (t - t_s))
///   in the lab frame, 0 in the container frame) plus `compute erotate/sphere`
///   (`sum (1/2)(2/5) m r^2 |w|^2`);
/// - `v_hbed` [m]: mean grain z minus z_w (lab frame) minus the floor top `floor_top`.
pub(crate) fn bulk_series(s: &mut String, point: &Point, p: &Plan) {
    let lab = p.frame == Frame::Lab;
    let ts = num(p.settle_time);
    let w = num(p.omega);
    s.push_str(
        "# kinetic energy of the grains in the container frame [J]: translational + rotational\n",
    );
    if lab {
        let _ = writeln!(
            s,
            "variable    vw equal \"(v_t > {ts}) * {} * cos({w} * (v_t - {ts}))\"    # wall velocity",
            num(p.amplitude * p.omega)
        );
        s.push_str("variable    ket atom 0.5*mass*(vx*vx+vy*vy+(vz-v_vw)*(vz-v_vw))\n");
    } else {
        s.push_str("variable    ket atom 0.5*mass*(vx*vx+vy*vy+vz*vz)\n");
    }
    s.push_str("compute     KEt grains reduce sum v_ket\ncompute     KEr grains erotate/sphere\n");
    s.push_str("variable    KE equal c_KEt+c_KEr\n");
    let top = num(point.derived().floor_top);
    let _ = writeln!(
        s,
        "# bed height [m]: mean grain z above the floor top ({top} m), container frame"
    );
    s.push_str("compute     zbed grains reduce ave z\n");
    let _ = writeln!(
        s,
        "variable    hbed equal c_zbed-{top}{}",
        if lab { "-v_zw" } else { "" }
    );
}

/// `in.model`: contacts, walls, drive, blade, outputs.
fn model(point: &Point, p: &Plan, opts: &Options) -> String {
    let cfg = &point.config;
    let g = &cfg.system.grains;
    let c = &cfg.system.container;
    let mut s = String::new();
    header(
        &mut s,
        point,
        "physics and outputs (included by in.shaker and in.resume)",
    );
    s.push_str("group       grains type 1\ngroup       blade type 2\n");
    let _ = writeln!(s, "# Hertz normal force, Mindlin tangential with history and Coulomb limit (pair granular: torque");
    let _ = writeln!(
        s,
        "# lever arm R - delta/2, angular momentum conserved; physics.md section 5)"
    );
    let _ = writeln!(s, "# PITFALLS item 4: damping tsuji does not return its input restitution with Hertz contacts;");
    match g.damping {
        Damping::Tsuji => {
            let _ = writeln!(s, "# the input {} is the one whose head-on contact restitutes e = {} (deck::restitution).", num(p.damping_coeff), num(g.restitution));
        }
        Damping::Restitution => {
            let _ = writeln!(s, "# the input {} gives alpha = -sqrt(5) ln e / sqrt(ln^2 e + pi^2), LIGGGHTS's law for e = {}.", num(p.damping_coeff), num(g.restitution));
        }
        Damping::Viscoelastic => {
            let _ = writeln!(
                s,
                "# (not used here: viscoelastic damping eta_n = eta_n0 a m*, eta_n0 = {})",
                num(p.damping_coeff)
            );
        }
    }
    let _ = writeln!(s, "# PITFALLS item 4b: the tangential stiffness 8 G* = 2 E / ((2 - nu)(1 + nu)) is given explicitly.");
    s.push_str("pair_style  granular\n");
    let _ = writeln!(
        s,
        "pair_coeff  * * {}",
        contact(point, p, g.young_modulus, g.friction)
    );
    s.push_str("neigh_modify exclude type 2 2    # the blade's own spheres do not interact\n");
    let _ = writeln!(s, "neighbor    {} bin", num(0.1 * g.diameter));
    s.push_str("neigh_modify delay 0 every 1 check yes\n");
    let _ = writeln!(s, "timestep    {}", num(p.dt));
    // drive
    let ts = num(p.settle_time);
    let (a, w) = (num(p.amplitude), num(p.omega));
    let _ = writeln!(
        s,
        "# drive after t_s = {ts} s (physics.md section 1): A = {a} m, w = {w} rad/s"
    );
    let _ = writeln!(s, "# PITFALLS item 5: not fix wall/gran wiggle (it moves as A (1 - cos w t)); z_w = A sin(w (t - t_s))");
    // simulated time from the step: `time` restarts at 0 after read_restart in this version
    let _ = writeln!(
        s,
        "variable    t equal \"step * {}\"    # simulated time (read_restart resets `time`)",
        num(p.dt)
    );
    let _ = writeln!(
        s,
        "variable    zw equal \"(v_t > {ts}) * {a} * sin({w} * (v_t - {ts}))\""
    );
    let lab = p.frame == Frame::Lab;
    if lab {
        s.push_str("# lab frame: walls move with z_w(t) under constant gravity\n");
        let _ = writeln!(
            s,
            "fix         grav grains gravity {} vector 0 0 -1",
            num(G)
        );
    } else {
        s.push_str("# container frame: static walls, gravity g_eff(t) = -g + A w^2 sin(w (t - t_s)) along z,\n");
        s.push_str("# given as a magnitude along -z that changes sign (PITFALLS: exact for a free grain)\n");
        let _ = writeln!(
            s,
            "variable    geff equal \"{} - (v_t > {ts}) * {} * sin({w} * (v_t - {ts}))\"",
            num(G),
            num(p.amplitude * p.omega * p.omega)
        );
        s.push_str("fix         grav grains gravity v_geff vector 0 0 -1\n");
    }
    s.push_str("fix         integ grains nve/sphere\n");
    // walls
    let mv = if lab { " move NULL NULL v_zw" } else { "" };
    let _ = writeln!(
        s,
        "# PITFALLS item 2: one primitive region per wall fix{}",
        if lab {
            ", each moved in the lab frame (moving unions/intersects get zero wall velocity)"
        } else {
            ""
        }
    );
    let _ = writeln!(s, "region      side cylinder z 0e0 0e0 {} {} {} side in open 1{mv} units box    # side wall and lid", num(c.radius), num(p.z_bottom), num(c.height));
    let h = c.cone_apex_height;
    match c.orientation {
        Orientation::Up => {
            let r0 = c.cap_radius + c.radius * (h - p.z_bottom) / h;
            let _ = writeln!(s, "# raised cone z(r) = h - (h/R)(r - r_cap), cap radius {} m >= grain radius (PITFALLS item 3)", num(c.cap_radius));
            let _ = writeln!(
                s,
                "region      floor cone z 0e0 0e0 {} {} {} {} side out{mv} units box",
                num(r0),
                num(c.cap_radius),
                num(p.z_bottom),
                num(h)
            );
        }
        Orientation::Down => {
            let r1 = c.cap_radius + c.radius * c.height / h;
            let _ = writeln!(s, "# funnel z(r) = (h/R)(r - r_cap), cap radius {} m >= grain radius (PITFALLS item 3)", num(c.cap_radius));
            let _ = writeln!(
                s,
                "region      floor cone z 0e0 0e0 {} {} 0e0 {} side in open 2{mv} units box",
                num(c.cap_radius),
                num(r1),
                num(c.height)
            );
        }
        Orientation::Flat => {
            let _ = writeln!(
                s,
                "region      floor plane 0e0 0e0 0e0 0e0 0e0 1e0 side in{mv} units box"
            );
        }
    }
    let wall_e = if opts.patched_walls {
        s.push_str("# PITFALLS item 1: this lmp is patched (0003-fix-wall-gran-material-mixing): its walls use\n");
        s.push_str("# E* = E / (2 (1 - nu^2)), the grain-grain value, so E is passed unchanged\n");
        g.young_modulus
    } else {
        let _ = writeln!(s, "# PITFALLS item 1: fix wall/gran hertz/material uses E* = E / (2 (1 - nu)); passing E / (1 + nu) = {}", num(p.wall_modulus));
        s.push_str("# gives the wall E* = E / (2 (1 - nu^2)), the grain-grain value (a wall of the grains' material)\n");
        p.wall_modulus
    };
    let wmodel = contact(point, p, wall_e, g.wall_friction.unwrap_or(g.friction));
    let _ = writeln!(
        s,
        "fix         wside grains wall/gran/region granular {wmodel} region side"
    );
    let _ = writeln!(
        s,
        "fix         wfloor grains wall/gran/region granular {wmodel} region floor"
    );
    // blade
    let blade_col = if let Some(b) = &p.blade {
        let _ = writeln!(
            s,
            "# blade: one rigid body, no translation, rotation about z only; lower edge {} m",
            num(b.z_bottom)
        );
        s.push_str("# (PITFALLS item 6: no blade-wall contact exists; the clearance keeps it off the floor)\n");
        s.push_str(
            "fix         rblade blade rigid single force * off off off torque * off off on\n",
        );
        s.push_str("compute     bom blade property/atom omegaz\ncompute     bomega blade reduce ave c_bom\n");
        " c_bomega"
    } else {
        ""
    };
    // on-the-fly series, same estimators and axis rule as crate::series
    let axis = num(AXIS_R2_MIN);
    s.push_str("# Omega = (1/N) sum (x v_y - y v_x) / r^2, grains with r^2 < AXIS_R2_MIN count 0 (series::omega_paper)\n");
    s.push_str("variable    r2 atom x*x+y*y\n");
    let _ = writeln!(
        s,
        "variable    omi atom (x*vy-y*vx)*(v_r2>={axis})/(v_r2+(v_r2<{axis}))"
    );
    s.push_str("compute     Om grains reduce ave v_omi\n");
    s.push_str("# Omega_I = sum L_z / sum r^2 (series::omega_inertia)\n");
    s.push_str("variable    lzi atom x*vy-y*vx\ncompute     OmI grains reduce sum v_lzi v_r2\n");
    s.push_str("variable    OmI equal c_OmI[1]/(c_OmI[2]+(c_OmI[2]<=0))\n");
    let ring_col = ring_series(&mut s, p);
    bulk_series(&mut s, point, p);
    s.push_str("thermo_style custom step time atoms c_Om v_OmI ke\n");
    s.push_str("thermo_modify lost error norm no flush yes\n");
    let _ = writeln!(s, "thermo      {}", p.thermo_every);
    let _ = writeln!(
        s,
        "fix         series all ave/time {0} 1 {0} c_Om v_OmI{blade_col} v_zw v_KE v_hbed{ring_col} file series.${{seg}}.dat format \" %.17g\"",
        p.output_every
    );
    if let Some(n) = p.dump_every {
        s.push_str("# binary dump: full double precision\n");
        let _ = writeln!(
            s,
            "dump        dbin grains custom {n} dump.${{seg}}.bin id type x y z vx vy vz"
        );
        if p.blade.is_some() {
            s.push_str("# the blade's spheres: positions, velocities and angular velocities\n");
            let _ = writeln!(s, "dump        dblade blade custom {n} blade.${{seg}}.bin id x y z vx vy vz omegax omegay omegaz");
        }
        if opts.text_dump {
            s.push_str("# text dump: %.10g, not the default 6 digits (PITFALLS)\n");
            let _ = writeln!(
                s,
                "dump        dtxt grains custom {n} dump.${{seg}}.txt id type x y z vx vy vz"
            );
            s.push_str("dump_modify dtxt format float %.10g\n");
            s.push_str("# spins and radii, full precision (checks of the kinetic energy series)\n");
            let _ = writeln!(
                s,
                "dump        dspin grains custom {n} spin.${{seg}}.txt id radius omegax omegay omegaz"
            );
            s.push_str("dump_modify dspin format float %.17g\n");
        }
    }
    if let Some(n) = p.restart_every {
        let _ = writeln!(
            s,
            "restart     {n} restart.*    # exact continuation (contact history kept)"
        );
    }
    s
}

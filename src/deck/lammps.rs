//! LAMMPS decks (Debian 20220106 = 29 Sep 2021 code) for the shaken cylinder: [`plan`] derives
//! every number from the point, and the renderers fill the sections of the templates in
//! `lammps_inputs/lammps/` (`in.shaker`, `in.resume`, `runs.lmp`, `in.model`, `walls.lmp`,
//! `blade.lmp`) and `lammps_inputs/{header,series}.lmp` with them ([`super::template`]).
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
use super::template::{
    self,
    Value::{self, Int, Label, Num, Word},
};
use super::Deck;
use crate::config::{Damping, Frame, Orientation, Point};
use crate::series::AXIS_R2_MIN;
use anyhow::{bail, Result};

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
    /// (type-1 grains, 2 atom types, the box of [`plan`]; `deck::data::write_lammps_data`).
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
    let damping_coeff = damping_input(g)?;
    let amp = d.amplitude;
    let lab = cfg.drive.frame == Frame::Lab;
    let swing = if lab { amp } else { 0.0 };
    let z_bottom = -(10.0 * g.diameter + 2.0 * swing);
    let blade = if cfg.system.blade.enabled {
        Some(blade_geom(point)?)
    } else {
        None
    };
    let (lattice, ins_radius, ins_z) = crate::config::insertion_lattice(point)
        .map_err(|(_, why)| anyhow::anyhow!("point {}: {why}", point.id))?;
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

/// The damping input of `pair_coeff` for the configured law: Tsuji's input whose head-on Hertz
/// contact restitutes e (PITFALLS item 4), LIGGGHTS's input for e, or the viscoelastic eta_n0.
fn damping_input(g: &crate::config::Grains) -> Result<f64> {
    Ok(match g.damping {
        Damping::Tsuji => restitution::tsuji_input(g.restitution),
        Damping::Restitution => restitution::liggghts_input(g.restitution),
        Damping::Viscoelastic => match g.viscoelastic_eta {
            Some(eta) => eta,
            None => {
                bail!("system.grains.viscoelastic_eta is required with damping = \"viscoelastic\"")
            }
        },
    })
}

fn blade_geom(point: &Point) -> Result<BladeGeom> {
    let b = &point.config.system.blade;
    let d = point.derived();
    let a = 0.5 * b.thickness;
    let z_bottom = d.floor_top + b.clearance;
    let zc = z_bottom + 0.5 * b.height;
    let inertia = match d.blade_inertia {
        Some(i) if i > 0.0 => i,
        _ => bail!(
            "system.blade: the blade needs a positive moment of inertia (give inertia or density)"
        ),
    };
    // overlapping spheres a radius apart: a fused plate of thickness 2a (the native engine's
    // blade of spheres is the same body)
    let plate = crate::dem::blade::SphereRow::fused(b.length, b.thickness, b.height, inertia);
    let centres: Vec<(f64, f64)> = plate.centres().iter().map(|&(x, z)| (x, zc + z)).collect();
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

/// The values of the contact model, shared by `pair_coeff` and the wall fixes
/// (lammps_inputs/lammps/in.model section pair, walls.lmp section fixes): Hertz with modulus
/// `modulus` and the damping input, Mindlin with 8 G* = `p.kt` and friction `friction`.
fn contact(point: &Point, p: &Plan, modulus: f64, friction: f64) -> Vec<(&'static str, Value)> {
    let g = &point.config.system.grains;
    let damping = match g.damping {
        Damping::Viscoelastic => "viscoelastic",
        Damping::Tsuji | Damping::Restitution => "tsuji",
    };
    vec![
        ("E", Num(modulus)),
        ("coeff", Num(p.damping_coeff)),
        ("nu", Num(g.poisson_ratio)),
        ("kt", Num(p.kt)),
        ("mu", Num(friction)),
        ("damping", Word(damping)),
    ]
}

/// Section settings of in.shaker: units, atom style, the output segment `seg`.
fn settings(seg: u32) -> Result<String> {
    template::get("lammps/in.shaker").fill("settings", &[("seg", Int(seg.into()))])
}

/// The fresh-start deck: `in.shaker` and `in.model` (lammps_inputs/lammps/in.shaker).
pub fn render(point: &Point, opts: &Options) -> Result<Deck> {
    let p = plan(point)?;
    let t = template::get("lammps/in.shaker");
    let initial = initial_data(point, &p, opts)?;
    let mut s = super::header(point, "LAMMPS fresh start (segment 0)")?;
    s += &settings(0)?;
    match &initial {
        Some((label, _)) => s += &t.fill("initial_state", &[("path", Label(label.clone()))])?,
        None => {
            let (lo, hi) = (p.box_lo, p.box_hi);
            s += &t.fill(
                "box",
                &[
                    ("xlo", Num(lo[0])),
                    ("xhi", Num(hi[0])),
                    ("ylo", Num(lo[1])),
                    ("yhi", Num(hi[1])),
                    ("zlo", Num(lo[2])),
                    ("zhi", Num(hi[2])),
                ],
            )?
        }
    }
    if let Some(b) = &p.blade {
        s += &blade_atoms(b)?;
    }
    if initial.is_none() {
        s += &insertion(point, &p)?;
    }
    s += &t.text("include")?;
    s += &runs(&p, 0)?;
    let mut files = vec![(MAIN.into(), s), (MODEL.into(), model(point, &p, opts)?)];
    if let Some((_, text)) = initial {
        files.push((INITIAL_DATA.into(), text));
    }
    Ok(Deck { files })
}

/// The deck's initial state, (its label in the deck, the data file's text): the tool's own
/// file of [`Options::initial_state`] verbatim, or the point's `run.initial_bed` parsed and
/// written anew ([`crate::deck::data::lammps_data`], in the box of the plan), so no text of a
/// user's file reaches the deck; `None`: the deck inserts its grains.
fn initial_data(point: &Point, p: &Plan, opts: &Options) -> Result<Option<(String, String)>> {
    if let Some(path) = &opts.initial_state {
        let text = std::fs::read_to_string(path).map_err(|e| {
            anyhow::anyhow!("{}: cannot read the initial state: {e}", path.display())
        })?;
        return Ok(Some((path.display().to_string(), text)));
    }
    let Some(path) = &point.initial_bed else {
        return Ok(None);
    };
    let st = crate::deck::data::read_lammps_data(path)?;
    let g = &point.config.system.grains;
    let text = crate::deck::data::lammps_data(&st, g.density, p.box_lo, p.box_hi);
    Ok(Some((
        "run.initial_bed, its numbers written anew".into(),
        text,
    )))
}

/// The blade's spheres (lammps_inputs/lammps/blade.lmp sections atoms, sphere, material).
fn blade_atoms(b: &BladeGeom) -> Result<String> {
    let t = template::get("lammps/blade.lmp");
    let mut s = t.fill("atoms", &[("n", Int(b.centres.len() as u64))])?;
    for &(x, z) in &b.centres {
        s += &t.fill("sphere", &[("x", Num(x)), ("z", Num(z))])?;
    }
    s += &t.fill(
        "material",
        &[("d", Num(b.sphere_diameter)), ("rho", Num(b.density))],
    )?;
    Ok(s)
}

/// The lattice insertion of the grains (in.shaker sections lattice, slot, insert,
/// velocities): a random subset of the lattice sites, rms speed 5 cm/s at temperature
/// T = m v_rms^2 / (3 k_B).
fn insertion(point: &Point, p: &Plan) -> Result<String> {
    let cfg = &point.config;
    let g = &cfg.system.grains;
    let t = template::get("lammps/in.shaker");
    let region = if p.blade.is_some() { "ins0" } else { "ins" };
    let mut s = t.fill(
        "lattice",
        &[
            ("a", Num(p.lattice)),
            ("region", Word(region)),
            ("r", Num(p.ins_radius)),
            ("z0", Num(p.ins_z[0])),
            ("z1", Num(p.ins_z[1])),
        ],
    )?;
    if let Some(b) = &p.blade {
        let bl = &cfg.system.blade;
        let m = 0.6 * g.diameter;
        s += &t.fill(
            "slot",
            &[
                ("xlo", Num(-0.5 * bl.length - m)),
                ("xhi", Num(0.5 * bl.length + m)),
                ("ylo", Num(-0.5 * bl.thickness - m)),
                ("yhi", Num(0.5 * bl.thickness + m)),
                ("zlo", Num(b.z_bottom - m)),
                ("zhi", Num(b.z_top + m)),
            ],
        )?;
    }
    let seed = Int(p.seed.into());
    s += &t.fill(
        "insert",
        &[
            ("n", Int(cfg.run.n_grains)),
            ("seed", seed.clone()),
            ("d", Num(g.diameter)),
            ("rho", Num(g.density)),
        ],
    )?;
    if cfg.run.n_grains >= 3 {
        let v_rms: f64 = 0.05;
        let temp = crate::config::grain_mass(g) * v_rms * v_rms / (3.0 * BOLTZ_SI);
        s += &t.fill(
            "velocities",
            &[("temp", Num(temp)), ("seed", seed), ("v_rms", Num(v_rms))],
        )?;
    }
    Ok(s)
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
    let title = format!("LAMMPS resume from step {restart_step} (segment {seg})");
    let mut s = super::header(point, &title)?;
    s += &settings(seg)?;
    s += &template::get("lammps/in.resume").fill("read_restart", &[("step", Int(restart_step))])?;
    s += &template::get("lammps/in.shaker").text("include")?;
    s += &runs(&p, restart_step)?;
    Ok(s)
}

/// The settling and shaking runs from `from_step` on (lammps_inputs/lammps/runs.lmp).
fn runs(p: &Plan, from_step: u64) -> Result<String> {
    let t = template::get("lammps/runs.lmp");
    let kick = [("v", Num(-p.amplitude * p.omega))];
    let total = [("total_steps", Int(p.total_steps))];
    let container = p.frame == Frame::Container;
    let mut s = String::new();
    if from_step < p.settle_steps {
        s += &t.fill("settle", &[("settle_steps", Int(p.settle_steps))])?;
        if container {
            s += &t.fill("kick", &kick)?;
        }
        s += &t.fill("shake_continued", &total)?;
    } else {
        if from_step == p.settle_steps && container {
            s += &t.fill("kick_at_restart", &kick)?;
        }
        s += &t.fill("shake", &total)?;
    }
    Ok(s)
}

/// `in.model` (lammps_inputs/lammps/in.model): contacts, drive, walls, blade, outputs.
fn model(point: &Point, p: &Plan, opts: &Options) -> Result<String> {
    let g = &point.config.system.grains;
    let t = template::get("lammps/in.model");
    let mut s = super::header(
        point,
        "physics and outputs (included by in.shaker and in.resume)",
    )?;
    s += &t.text("groups")?;
    let (coeff, e) = (Num(p.damping_coeff), Num(g.restitution));
    s += &match g.damping {
        Damping::Tsuji => t.fill("damping_tsuji", &[("coeff", coeff), ("e", e)]),
        Damping::Restitution => t.fill("damping_restitution", &[("coeff", coeff), ("e", e)]),
        Damping::Viscoelastic => t.fill("damping_viscoelastic", &[("coeff", coeff)]),
    }?;
    let (ts, w) = (Num(p.settle_time), Num(p.omega));
    let mut pair = contact(point, p, g.young_modulus, g.friction);
    pair.extend([
        ("skin", Num(0.1 * g.diameter)),
        ("dt", Num(p.dt)),
        ("ts", ts),
        ("a", Num(p.amplitude)),
        ("w", w),
    ]);
    s += &t.fill("pair", &pair)?;
    s += &super::gravity(t, p)?;

    s += &t.text("integrate")?;
    s += &walls(point, p, opts)?;
    if let Some(b) = &p.blade {
        s += &template::get("lammps/blade.lmp").fill("rigid", &[("z", Num(b.z_bottom))])?;
    }
    s += &t.fill("omega", &[("axis", Num(AXIS_R2_MIN))])?;
    s += &super::shared_series(point, p)?;
    let blade_column = if p.blade.is_some() { " c_bomega" } else { "" };
    let ring_column = if p.ring.is_some() { " v_OmR" } else { "" };
    s += &t.fill(
        "outputs",
        &[
            ("thermo_every", Int(p.thermo_every)),
            ("every", Int(p.output_every)),
            ("blade_column", Word(blade_column)),
            ("ring_column", Word(ring_column)),
        ],
    )?;
    if let Some(n) = p.dump_every {
        let every = [("every", Int(n))];
        s += &t.fill("dump", &every)?;
        if p.blade.is_some() {
            s += &t.fill("dump_blade", &every)?;
        }
        if opts.text_dump {
            s += &t.fill("dump_text", &every)?;
        }
    }
    if let Some(n) = p.restart_every {
        s += &t.fill("restart", &[("every", Int(n))])?;
    }
    Ok(s)
}

/// The walls (lammps_inputs/lammps/walls.lmp): one region per wall fix, moved with z_w in the
/// lab frame; the wall modulus of a stock or patched `lmp` (PITFALLS item 1).
fn walls(point: &Point, p: &Plan, opts: &Options) -> Result<String> {
    let g = &point.config.system.grains;
    let c = &point.config.system.container;
    let t = template::get("lammps/walls.lmp");
    let lab = p.frame == Frame::Lab;
    let mv = Word(if lab { " move NULL NULL v_zw" } else { "" });
    let mut s = t.text(if lab { "note_lab" } else { "note_container" })?;
    s += &t.fill(
        "side",
        &[
            ("r", Num(c.radius)),
            ("z0", Num(p.z_bottom)),
            ("height", Num(c.height)),
            ("move", mv.clone()),
        ],
    )?;
    let h = c.cone_apex_height;
    let cap = Num(c.cap_radius);
    s += &match c.orientation {
        Orientation::Up => t.fill(
            "floor_up",
            &[
                ("r0", Num(c.cap_radius + c.radius * (h - p.z_bottom) / h)),
                ("cap", cap),
                ("z0", Num(p.z_bottom)),
                ("h", Num(h)),
                ("move", mv),
            ],
        ),
        Orientation::Down => t.fill(
            "floor_down",
            &[
                ("cap", cap),
                ("r1", Num(c.cap_radius + c.radius * c.height / h)),
                ("height", Num(c.height)),
                ("move", mv),
            ],
        ),
        Orientation::Flat => t.fill("floor_flat", &[("move", mv)]),
    }?;
    let wall_e = if opts.patched_walls {
        s += &t.text("modulus_patched")?;
        g.young_modulus
    } else {
        s += &t.fill("modulus_stock", &[("E", Num(p.wall_modulus))])?;
        p.wall_modulus
    };
    let mu_w = g.wall_friction.unwrap_or(g.friction);
    s += &t.fill("fixes", &contact(point, p, wall_e, mu_w))?;
    Ok(s)
}

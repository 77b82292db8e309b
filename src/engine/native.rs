//! The native engine: translates a configuration point into `dem` parameters, inserts the
//! grains, settles them under gravity for `run.settle_time`, shakes for `run.run_time` and
//! samples on the fly, every `run.output_interval` ([`Sampler`]):
//! /series/omega (paper's Omega), /series/omega_i (sum L_z / sum r^2), /series/blade (blade
//! angular velocity, with a blade) and /series/z_wall (container displacement
//! A sin(w (t - t_s)), both frames), /series/ke (grains' kinetic energy in the container frame,
//! [`State::kinetic_energy`] relative to the wall velocity, J) and /series/bed_height ([`bed_height`], m).
//!
//! Long runs (a day of wall time) keep constant memory and lose at most one checkpoint
//! interval in a crash: the series are appended to chunked, resizable datasets of
//! `.series.h5.partial` (`store::SeriesAppender`) at every checkpoint and every
//! [`FLUSH_SAMPLES`] samples, and the file is renamed to `series.h5` only when the run ends.
//!
//! Optional outputs: LAMMPS-format text dumps (`dump.native.txt`, every `run.dump_interval`
//! after settling) and checkpoints (`checkpoint.dem`, every `run.restart_interval`: the state,
//! the number of samples already in the series file and the dump length) from which
//! `RunOptions::resume` continues bit for bit (series and dump are cut back to the checkpoint).
//!
//! Conventions (documented choices):
//! - tsuji damping is given the alpha whose measured restitution is `grains.restitution`
//!   (PITFALLS item 4); `restitution` damping uses LIGGGHTS's beta(e); `viscoelastic` uses
//!   `grains.viscoelastic_eta`;
//! - walls and blade: rigid, of the grains' material: a contact with a sphere of infinite
//!   radius and mass, E* = E/(2(1 - nu^2)) and the pair's 8G* = 2E/((2-nu)(1+nu)), torque
//!   lever R - delta/2 (LIGGGHTS; LAMMPS walls use R);
//! - shaking starts at t_s = settle_time with phase 0: g_eff = -g + A w^2 sin(w (t - t_s))
//!   (container frame; the grains get the velocity -A w at t_s, [`container_kick`], as in the
//!   decks) or z_w = A sin(w (t - t_s)) (lab frame; blade axle moves with the walls);
//! - Verlet skin 0.1 d; guard rails: overlap > 10 % of d, NaN, a grain centre more than d
//!   outside the container.

use super::{progress, Engine, RunOptions, RunOutput, SERIES_FILE};
use crate::config::{
    Damping as CfgDamping, Frame as CfgFrame, LoadedWorkflow, Orientation, Point, G,
};
use crate::dem::contact::damping::Damping;
use crate::dem::{
    self, BladeBody, BladeParams, ConeHistory, ContactLaw, Container, Drive, Floor, Frame, Guards,
    Params, Simulation, State, WallCurvature,
};
use crate::store::{Provenance, SeriesAppender, SeriesMeta, SeriesSpec};
use anyhow::{bail, Context};
use std::io::{IsTerminal, Write};
use std::path::Path;

/// Checkpoint file name inside a point directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.dem";
/// Dump file name inside a point directory.
pub const DUMP_FILE: &str = "dump.native.txt";

/// The native DEM engine.
#[derive(Debug, Clone, Default)]
pub struct Native {
    /// Diagnostics of the walls and the blade (`shaker report --validate --native-wall-lever
    /// C`, `--native-lammps-wall-curvature`, `--native-box-blade`,
    /// `--native-per-part-cone-history`). Not part of any configuration; such a run's
    /// checkpoints carry their own tag.
    pub diagnostics: Diagnostics,
    /// Continue the checkpoint of an earlier, shorter run of the same point that was this many
    /// seconds long (`run.run_time`), extending it to the point's run time: `shaker report
    /// --validate --resume` with a longer `--run-time`, decided by [`Native::resumable`]. The
    /// dynamics does not depend on the run length, so the result is the longer run's, bit for
    /// bit.
    pub extends_run_time: Option<f64>,
}

/// Diagnostic changes of the native walls and blade, to take a modelled difference from another
/// engine out of a comparison, or to run the model of an earlier DEM version beside the
/// current one (`shaker report --validate`); the default changes nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Diagnostics {
    /// The torque lever of wall contacts R - C delta with this C instead of
    /// [`Params::wall_lever_overlap`]'s 0.5 (C = 0: stock LAMMPS's R).
    pub lever_overlap: Option<f64>,
    /// LAMMPS's curved R* at the side wall and the cone floor instead of the flat R
    /// ([`dem::WallCurvature::Lammps`]).
    pub lammps_curvature: bool,
    /// The blade as a flat box with the wall contact law ([`dem::BladeBody::Box`], the model
    /// up to DEM 0.2.1) instead of the decks' plate of fused spheres.
    pub box_blade: bool,
    /// A fresh contact history on each of the cone floor's parts, cap, ridge and slope
    /// ([`dem::ConeHistory::PerPart`], the model up to DEM 0.2.1) instead of one over the floor.
    pub per_part_cone_history: bool,
}

impl Diagnostics {
    /// `params` with these changes.
    pub fn apply(&self, params: &mut Params) {
        if let Some(c) = self.lever_overlap {
            params.wall_lever_overlap = c;
        }
        if self.lammps_curvature {
            params.wall_curvature = WallCurvature::Lammps;
        }
        if self.per_part_cone_history {
            params.cone_history = ConeHistory::PerPart;
        }
        if let (true, Some(b)) = (self.box_blade, params.blade.as_mut()) {
            b.body = BladeBody::Box;
        }
    }

    /// What the checkpoint tag of a run with them appends ("" for none).
    pub fn tag_suffix(&self) -> String {
        let mut tag = String::new();
        if let Some(c) = self.lever_overlap {
            tag.push_str(&format!("+wall_lever_overlap={c}"));
        }
        if self.lammps_curvature {
            tag.push_str("+wall_curvature=lammps");
        }
        if self.box_blade {
            tag.push_str("+blade=box");
        }
        if self.per_part_cone_history {
            tag.push_str("+cone_history=per_part");
        }
        tag
    }

    /// The changes in words, one line each, for a run's list of changes.
    pub fn describe(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(c) = self.lever_overlap {
            v.push(format!(
                "DIAGNOSTIC: wall torque lever R - {c} delta instead of R - delta/2"
            ));
        }
        if self.lammps_curvature {
            v.push("DIAGNOSTIC: LAMMPS's curved wall R* (side 2 R_c r/(2 R_c - r), cone 2 rho r/(2 rho - r)) instead of the flat R* = r".into());
        }
        if self.per_part_cone_history {
            v.push("DIAGNOSTIC: a fresh contact history on each of the cone floor's parts, cap, ridge and slope (the model up to DEM 0.2.1), instead of one over the floor as LAMMPS's cone region".into());
        }
        if self.box_blade {
            v.push("DIAGNOSTIC: the blade as a flat box with the wall contact law (the model up to DEM 0.2.1) instead of the decks' plate of fused spheres".into());
        }
        v
    }
}

/// `dem` parameters of a point.
pub fn dem_params(point: &Point) -> anyhow::Result<Params> {
    let cfg = &point.config;
    let g = &cfg.system.grains;
    let c = &cfg.system.container;
    let d = point.derived();
    let damping = match g.damping {
        CfgDamping::Tsuji => Damping::tsuji_for_restitution(g.restitution),
        CfgDamping::Restitution => Damping::restitution(g.restitution),
        CfgDamping::Viscoelastic => Damping::Viscoelastic {
            eta0: g.viscoelastic_eta.context(
                "system.grains.viscoelastic_eta is required with damping = \"viscoelastic\"",
            )?,
        },
    };
    let floor = match c.orientation {
        Orientation::Up => Floor::Up {
            h: c.cone_apex_height,
            cap: c.cap_radius,
        },
        Orientation::Down => Floor::Down {
            h: c.cone_apex_height,
            cap: c.cap_radius,
        },
        Orientation::Flat => Floor::Flat,
    };
    let blade = if cfg.system.blade.enabled {
        let b = &cfg.system.blade;
        let inertia = d.blade_inertia.context("blade enabled without inertia")?;
        Some(BladeParams {
            length: b.length,
            thickness: b.thickness,
            height: b.height,
            bottom: d.floor_top + b.clearance,
            inertia,
            // the decks' body (`deck::lammps::blade_geom` places the same spheres), so that the
            // engines simulate one blade (results/plati2020/validate_blade_spheres_64s)
            body: BladeBody::Spheres(dem::blade::SphereRow::fused(
                b.length,
                b.thickness,
                b.height,
                inertia,
            )),
        })
    } else {
        None
    };
    Ok(Params {
        dt: d.timestep,
        pair: ContactLaw::pair(g.young_modulus, g.poisson_ratio, g.friction, damping),
        // The container is steel like the grains: a wall contact is a contact with a sphere of
        // the same material and infinite radius and mass, E* = E / (2 (1 - nu^2)) and the pair's
        // Mindlin 8 G*, as LAMMPS's pair style mixes them (and its patched walls, PITFALLS 1, 4b).
        wall: ContactLaw::pair(
            g.young_modulus,
            g.poisson_ratio,
            g.wall_friction.unwrap_or(g.friction),
            damping,
        ),
        wall_lever_overlap: 0.5,
        wall_curvature: WallCurvature::Flat,
        // one history over the floor, as LAMMPS's cone region (tests/dem_lammps.rs)
        cone_history: ConeHistory::Continuous,
        container: Container {
            radius: c.radius,
            height: c.height,
            floor,
            side_and_lid: true,
            has_floor: true,
        },
        drive: Drive {
            gravity: G,
            amplitude: d.amplitude,
            omega: d.omega_drive,
            start: cfg.run.settle_time,
            frame: match cfg.drive.frame {
                CfgFrame::Container => Frame::Container,
                CfgFrame::Lab => Frame::Lab,
            },
        },
        blade,
        skin: 0.1 * g.diameter,
        threads: cfg.run.mpi_ranks.max(1) as usize,
        reorder: true,
        guards: Guards {
            max_overlap_fraction: 0.1,
            escape_margin: g.diameter,
        },
    })
}

/// Largest initial velocity component of inserted grains [m/s] (as the reference decks).
pub const INSERT_SPEED: f64 = 0.05;

/// Largest overlap, as a fraction of the grain radius, that a grain of a given bed may have
/// with a wall, the blade or another grain: a settled bed's contacts overlap by ~1e-3 R at
/// the default modulus; more is a bed of another container or not a bed.
pub const BED_MAX_OVERLAP: f64 = 0.05;

/// The grains a point starts from: its `run.initial_bed` ([`bed_state`]) when it names one,
/// else its insertion: a seeded random subset of lattice sites with small random velocities,
/// net momentum and angular momentum removed (as the LAMMPS decks'
/// `velocity ... mom yes rot yes`).
pub fn initial_state(point: &Point, params: &Params) -> anyhow::Result<State> {
    if let Some(path) = &point.initial_bed {
        return bed_state(point, params, path);
    }
    inserted_state(point, params)
}

/// The point's own insertion (what [`initial_state`] gives without `run.initial_bed`).
pub fn inserted_state(point: &Point, params: &Params) -> anyhow::Result<State> {
    let g = &point.config.system.grains;
    let mut state = State::lattice_in_container(
        &params.container,
        params.blade.as_ref(),
        point.config.run.n_grains as usize,
        g.diameter / 2.0,
        g.density,
        INSERT_SPEED,
        point.seed,
    )
    .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
    state.zero_momentum();
    Ok(state)
}

/// Relative tolerance of a bed's grain diameter and density against `[system.grains]`.
const BED_TOLERANCE: f64 = 1e-9;

/// The bed of `run.initial_bed` as read from `path` (positions, velocities, angular
/// velocities; the type-1 atoms sorted by id), refused unless its grains are this
/// configuration's (`run.n_grains` of them, diameter and density those of `[system.grains]`
/// to 1e-9, finite numbers) and fit this container: every centre inside the cylinder, no
/// overlap with a wall face, the blade (at rest, theta = 0) or another grain above
/// [`BED_MAX_OVERLAP`] of the smaller radius. (Its blake3 is checked with the workflow,
/// `config::validate`.)
pub fn bed_state(point: &Point, params: &Params, path: &Path) -> anyhow::Result<State> {
    let st = crate::deck::data::read_lammps_data(path)?;
    let n = point.config.run.n_grains;
    if st.len() as u64 != n {
        bail!(
            "point {}: run.initial_bed {}: {} grains (type-1 atoms), run.n_grains is {n}",
            point.id,
            path.display(),
            st.len()
        );
    }
    let refuse = |i: usize, what: String| {
        let x = st.x[i];
        anyhow::anyhow!(
            "point {}: run.initial_bed {}: grain (atom id) {} at ({:.4e}, {:.4e}, {:.4e}) m {what}: not a bed of this container (`shaker bed` settles one)",
            point.id,
            path.display(),
            st.id[i],
            x[0],
            x[1],
            x[2]
        )
    };
    let faces = dem::walls::faces(&params.container);
    let c = &params.container;
    let g = &point.config.system.grains;
    let off = |a: f64, b: f64| {
        let d = (a - b).abs();
        d.is_nan() || d > BED_TOLERANCE * b.abs()
    };
    for i in 0..st.len() {
        let (x, r) = (st.x[i], st.radius[i]);
        let density = st.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * r * r * r);
        if off(2.0 * r, g.diameter) {
            let d = 2.0 * r;
            return Err(refuse(
                i,
                format!(
                    "has diameter {d:e} m, system.grains.diameter is {:e} m",
                    g.diameter
                ),
            ));
        }
        if off(density, g.density) {
            return Err(refuse(
                i,
                format!(
                    "has density {density:e} kg/m^3, system.grains.density is {:e}",
                    g.density
                ),
            ));
        }
        if !x
            .iter()
            .chain(&st.v[i])
            .chain(&st.omega[i])
            .all(|c| c.is_finite())
        {
            return Err(refuse(
                i,
                "has a position or velocity that is not a finite number".into(),
            ));
        }
        let limit = BED_MAX_OVERLAP * r;
        if x[0].hypot(x[1]) >= c.radius || x[2] >= c.height {
            return Err(refuse(
                i,
                format!(
                    "lies outside the container (radius {} m, lid {} m)",
                    c.radius, c.height
                ),
            ));
        }
        for f in &faces {
            if let Some((_, d)) = f.hit(x, r) {
                if d > limit {
                    return Err(refuse(i, format!("overlaps a wall by {d:.3e} m")));
                }
            }
        }
        if let Some(b) = &params.blade {
            let d = dem::blade::overlap(b, 0.0, 0.0, x, r);
            if d > limit {
                return Err(refuse(i, format!("overlaps the blade by {d:.3e} m")));
            }
        }
    }
    // pairs: a cell list of side 2 R_max, each grain against the cells around it
    let side = 2.0 * st.max_radius();
    let cell = |x: [f64; 3]| x.map(|c| (c / side).floor() as i64);
    let mut cells: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
    for i in 0..st.len() {
        cells.entry(cell(st.x[i])).or_default().push(i);
    }
    for i in 0..st.len() {
        let k = cell(st.x[i]);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = cells.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) else {
                        continue;
                    };
                    for &j in list.iter().filter(|&&j| j > i) {
                        let d = (0..3)
                            .map(|a| (st.x[i][a] - st.x[j][a]).powi(2))
                            .sum::<f64>()
                            .sqrt();
                        let overlap = st.radius[i] + st.radius[j] - d;
                        if overlap > BED_MAX_OVERLAP * st.radius[i].min(st.radius[j]) {
                            return Err(refuse(
                                i,
                                format!("overlaps grain {} by {overlap:.3e} m", st.id[j]),
                            ));
                        }
                    }
                }
            }
        }
    }
    Ok(st)
}

/// The settled bed of a point (`shaker bed`): its own insertion ([`inserted_state`], whatever
/// `run.initial_bed` says), `run.settle_time` under plain gravity with its contact law and
/// time step, the container at rest (shaking starts at t_s). Contact histories are not kept:
/// a data file has none, and a run from the bed starts its contacts afresh, as LAMMPS's
/// `read_data` does. With the blade, the blade turns while the grains settle on it (it is free
/// about the axis) and a bed file has no blade angle: the grains are turned back by the
/// blade's angle theta ([`State::rotate_about_axis`] by -theta, exact, the walls being
/// symmetric about the axis), so that the bed fits the blade at rest at theta = 0, where every
/// run from a bed starts it ([`bed_state`] checks that); the blade's last angular velocity is
/// dropped with it. Returns the bed and theta (0 without the blade).
pub fn settled_bed(point: &Point, progress: bool) -> anyhow::Result<(State, f64)> {
    let params = dem_params(point)?;
    let sched = Schedule::of(point, params.dt)?;
    let state = inserted_state(point, &params)?;
    let mut sim = Simulation::new(params, state, 0.0)
        .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
    let bar = (progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(sched.settle_steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "settling {prefix} [{bar:30}] {pos}/{len} steps",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_prefix(point.id.clone());
        b
    });
    while sim.step < sched.settle_steps {
        let n = (sched.settle_steps - sim.step).min(PROGRESS_EVERY);
        sim.run(n)
            .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
        if let Some(b) = &bar {
            b.set_position(sim.step);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let theta = sim.blade.map_or(0.0, |b| b.theta);
    let mut state = sim.state;
    if theta != 0.0 {
        state.rotate_about_axis(-theta);
    }
    Ok((state, theta))
}

/// Step counts of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    pub settle_steps: u64,
    pub sample_every: u64,
    pub n_samples: u64,
    pub dump_every: Option<u64>,
    pub checkpoint_every: Option<u64>,
}

impl Schedule {
    /// The step counts of [`crate::config::Schedule`] (the one schedule computation, shared
    /// with `config check` and the decks).
    pub fn of(point: &Point, dt: f64) -> anyhow::Result<Self> {
        let s = crate::config::Schedule::of(&point.config.run, dt)
            .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
        Ok(Self {
            settle_steps: s.settle_steps,
            sample_every: s.sample_every,
            n_samples: s.n_samples,
            dump_every: s.dump_every,
            checkpoint_every: s.restart_every,
        })
    }
    /// Step of sample j.
    pub fn sample_step(&self, j: u64) -> u64 {
        self.settle_steps + j * self.sample_every
    }
    pub fn last_step(&self) -> u64 {
        self.sample_step(self.n_samples - 1)
    }

    /// The first step after `step` at which the run loop has something to do (the start of
    /// shaking, a sample, a dump, a checkpoint, a multiple of `report_every` for the
    /// progress bar, the last step), so the simulation can advance to it in one call.
    pub fn next_event(&self, step: u64, report_every: Option<u64>) -> u64 {
        let last = self.last_step();
        // next multiple of e counted from `from` that lies after step
        let after = |from: u64, e: u64| -> u64 {
            if step < from {
                from
            } else {
                from + ((step - from) / e + 1) * e
            }
        };
        let mut next = last.max(step + 1);
        if step < self.settle_steps {
            next = next.min(self.settle_steps);
        }
        for e in [Some(self.sample_every), self.dump_every]
            .into_iter()
            .flatten()
        {
            next = next.min(after(self.settle_steps, e.max(1)));
        }
        for e in [self.checkpoint_every, report_every].into_iter().flatten() {
            next = next.min(after(0, e.max(1)));
        }
        next.max(step + 1)
    }
}

/// Bed height [m]: mean grain centre height above the floor top in the container frame,
/// `(1/N) sum_i (z_i - z_w) - z_floor` (`z_w` the wall displacement, 0 in the container frame;
/// `z_floor` the floor's highest point, config `floor_top`).
pub fn bed_height(s: &State, wall_z: f64, floor_top: f64) -> f64 {
    let n = s.len().max(1) as f64;
    s.x.iter().map(|x| x[2]).sum::<f64>() / n - wall_z - floor_top
}

/// Steps between two updates of the progress bar.
const PROGRESS_EVERY: u64 = 1000;

/// Most samples kept in memory between two writes to the series file (each checkpoint also
/// writes the samples of its interval first).
pub const FLUSH_SAMPLES: usize = 4096;

/// The on-the-fly series of the native engine, as named columns (the order of
/// [`Sampler::specs`]): `omega` (the paper's Omega, `series::omega_paper`), `omega_i`
/// (sum L_z / sum r^2, `series::omega_inertia`), `blade` (blade angular velocity, only with a
/// blade) and `z_wall` (container displacement A sin(w (t - t_s))), `ke`, `bed_height`, and
/// with `[analysis] omega_ring` set, last, `omega_ring` (`series::omega_ring`: Omega over the
/// grains in the ring at each sample). A new series is one name in [`Sampler::new`] and one
/// value in [`Sampler::take`].
#[derive(Debug, Clone, PartialEq)]
pub struct Sampler {
    /// (name, units) per column.
    pub names: Vec<(&'static str, &'static str)>,
    /// Samples not yet written to the series file, one column per name.
    pub columns: Vec<Vec<f64>>,
    /// Largest number of samples held in `columns` at once (memory bound of a run).
    pub max_buffered: usize,
    /// `[r_min, r_max]` of `omega_ring`, when it is sampled.
    pub ring: Option<[f64; 2]>,
    xy: [Vec<f64>; 4],
}

impl Sampler {
    pub fn new(has_blade: bool, ring: Option<[f64; 2]>) -> Self {
        let mut names = vec![("omega", "rad/s"), ("omega_i", "rad/s")];
        if has_blade {
            names.push(("blade", "rad/s"));
        }
        names.push(("z_wall", "m"));
        names.push(("ke", "J"));
        names.push(("bed_height", "m"));
        if ring.is_some() {
            names.push(("omega_ring", "rad/s"));
        }
        Self {
            columns: vec![Vec::new(); names.len()],
            names,
            max_buffered: 0,
            ring,
            xy: Default::default(),
        }
    }

    /// Series specifications of the columns for a point (dt = output_interval, t0 = settle_time).
    pub fn specs(&self, point: &Point) -> Vec<SeriesSpec> {
        let r = &point.config.run;
        self.names
            .iter()
            .map(|(name, units)| SeriesSpec {
                name: (*name).into(),
                meta: SeriesMeta {
                    dt: r.output_interval,
                    t0: r.settle_time,
                    units: (*units).into(),
                    source: "native".into(),
                    n_grains: r.n_grains,
                },
            })
            .collect()
    }

    /// Samples buffered.
    pub fn buffered(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// Append one sample of every series for the state of `sim`.
    fn take(&mut self, sim: &Simulation, floor_top: f64) {
        let s = &sim.state;
        let [x, y, vx, vy] = &mut self.xy;
        for b in [&mut *x, &mut *y, &mut *vx, &mut *vy] {
            b.clear();
        }
        for i in 0..s.len() {
            x.push(s.x[i][0]);
            y.push(s.x[i][1]);
            vx.push(s.v[i][0]);
            vy.push(s.v[i][1]);
        }
        let mut row = vec![
            crate::series::omega_paper(x, y, vx, vy),
            crate::series::omega_inertia(x, y, vx, vy),
        ];
        if let Some(b) = sim.blade {
            row.push(b.omega);
        }
        row.push(sim.params.drive.container_z(sim.time()));
        let d = &sim.params.drive;
        row.push(s.kinetic_energy(d.wall_vz(sim.time())));
        row.push(bed_height(s, d.wall_z(sim.time()), floor_top));
        if let Some(ring) = self.ring {
            row.push(crate::series::omega_ring(x, y, vx, vy, ring));
        }
        debug_assert_eq!(row.len(), self.columns.len());
        for (c, v) in self.columns.iter_mut().zip(row) {
            c.push(v);
        }
        self.max_buffered = self.max_buffered.max(self.buffered());
    }

    /// Write the buffered samples to `out` and empty the buffer.
    fn flush_to(&mut self, out: &mut SeriesAppender) -> anyhow::Result<()> {
        out.append(&self.columns)?;
        self.columns.iter_mut().for_each(Vec::clear);
        Ok(())
    }
}

fn dump_bounds(p: &Params, zw: f64) -> [[f64; 2]; 3] {
    let r = p.container.radius;
    [
        [-r, r],
        [-r, r],
        [-r.min(0.05) + zw, p.container.height + zw],
    ]
}

/// Settings of a run that are not part of its configuration: limits and diagnostics.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunLimits {
    /// Stop (as a crash would, leaving the checkpoint and the partial series file) right after
    /// writing this many checkpoints.
    pub stop_after_checkpoints: Option<u64>,
    /// Diagnostic changes of the walls and the blade ([`Native::diagnostics`]).
    pub diagnostics: Diagnostics,
    /// The tag the checkpoint to resume from must carry when it is not this run's own: that of
    /// a shorter run of the same point being extended ([`Native::extends_run_time`]). The
    /// checkpoints this run writes carry its own tag.
    pub resume_tag: Option<String>,
}

/// What [`run_point`] did.
pub struct RunReport {
    /// The finished series file; `None` when the run stopped early ([`RunLimits`]).
    pub series_file: Option<std::path::PathBuf>,
    pub sim: Simulation,
    /// Samples per series in the file.
    pub samples: usize,
    /// Largest number of samples held in memory at once.
    pub max_buffered: usize,
}

/// Run a point in `dir` (created if needed), writing `series.h5` incrementally (see the module
/// documentation); `prov` stamps the file.
pub fn run_point(
    point: &Point,
    dir: &Path,
    opts: &RunOptions,
    tag: &str,
    prov: &Provenance,
) -> anyhow::Result<RunReport> {
    run_point_limited(point, dir, opts, tag, prov, RunLimits::default())
}

/// [`run_point`] with [`RunLimits`].
///
/// Checkpoints hold the dynamic state, the number of samples already in the series file and
/// the dump length; each checkpoint first writes the interval's samples, so a crash loses at
/// most one checkpoint interval, and a resume cuts the series and the dump back to the
/// checkpoint and continues bit for bit. At most [`FLUSH_SAMPLES`] samples (or one checkpoint
/// interval, if shorter) are held in memory.
pub fn run_point_limited(
    point: &Point,
    dir: &Path,
    opts: &RunOptions,
    tag: &str,
    prov: &Provenance,
    limits: RunLimits,
) -> anyhow::Result<RunReport> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut params = dem_params(point)?;
    limits.diagnostics.apply(&mut params);
    let sched = Schedule::of(point, params.dt)?;
    let state = initial_state(point, &params)?;
    let floor_top = point.derived().floor_top;
    let mut sim = Simulation::new(params, state, 0.0)
        .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
    let ck_path = dir.join(CHECKPOINT_FILE);
    let dump_path = dir.join(DUMP_FILE);
    let target = dir.join(SERIES_FILE);
    let mut sampler = Sampler::new(sim.blade.is_some(), point.config.analysis.omega_ring);
    let specs = sampler.specs(point);
    let mut dump_len = 0u64;
    // the snapshot of the checkpoint's own step is already in the (cut back) dump file
    let mut skip_dump_at = None;
    let mut out = if opts.resume && ck_path.exists() {
        let from_tag = limits.resume_tag.as_deref().unwrap_or(tag);
        let extra =
            dem::checkpoint::load(&ck_path, &mut sim, from_tag).map_err(anyhow::Error::msg)?;
        let [persisted, dl] = <[Vec<f64>; 2]>::try_from(extra).map_err(|_| {
            anyhow::anyhow!(
                "{}: unexpected sections (a checkpoint of another shaker version?)",
                ck_path.display()
            )
        })?;
        let persisted = persisted.first().copied().unwrap_or(0.0) as usize;
        dump_len = dl.first().copied().unwrap_or(0.0) as u64;
        skip_dump_at = Some(sim.step);
        SeriesAppender::resume(&target, &specs, persisted, prov)?
    } else {
        SeriesAppender::create(&target, &specs, prov)?
    };
    let mut dump = match sched.dump_every {
        Some(_) => {
            let f = std::fs::OpenOptions::new()
                .create(true)
                .append(false)
                .write(true)
                .truncate(false)
                .open(&dump_path)
                .with_context(|| format!("opening {}", dump_path.display()))?;
            f.set_len(dump_len)
                .with_context(|| format!("truncating {}", dump_path.display()))?;
            let mut w = std::io::BufWriter::new(f);
            std::io::Seek::seek(&mut w, std::io::SeekFrom::Start(dump_len))?;
            Some(w)
        }
        None => None,
    };
    let last = sched.last_step();
    let bar = (opts.progress && std::io::stderr().is_terminal()).then(|| {
        let b = indicatif::ProgressBar::new(last);
        b.set_style(
            indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {msg}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_prefix(point.id.clone());
        b
    });
    let mut tracker = progress::Tracker::new(
        dir,
        sim.step,
        last,
        sim.params.dt,
        bar.clone().or_else(|| opts.bar.clone()),
    );
    if skip_dump_at.is_some() {
        tracker.resumed_from(sim.step);
    }
    let on_step = |step: u64, every: Option<u64>| {
        every.is_some_and(|e| {
            step >= sched.settle_steps && (step - sched.settle_steps).is_multiple_of(e)
        })
    };
    let mut checkpoints = 0u64;
    // sample (and dump) the state the loop is at before it advances
    loop {
        let step = sim.step;
        // a checkpoint written at t_s holds the kicked state
        if step == sched.settle_steps && skip_dump_at != Some(step) {
            container_kick(&mut sim);
        }
        if on_step(step, Some(sched.sample_every))
            && (out.len() + sampler.buffered()) as u64
                == (step - sched.settle_steps) / sched.sample_every
        {
            sampler.take(&sim, floor_top);
            if sampler.buffered() >= FLUSH_SAMPLES {
                sampler.flush_to(&mut out)?;
            }
        }
        if let (Some(w), true) = (
            dump.as_mut(),
            on_step(step, sched.dump_every) && skip_dump_at != Some(step),
        ) {
            let zw = sim.params.drive.wall_z(sim.time());
            dem::dump::write_snapshot(w, step, &sim.state, dump_bounds(&sim.params, zw))
                .with_context(|| format!("writing {}", dump_path.display()))?;
        }
        if step >= last {
            break;
        }
        if let Some(e) = sched.checkpoint_every {
            if step > 0 && step % e == 0 && skip_dump_at != Some(step) {
                if let Some(w) = dump.as_mut() {
                    w.flush()?;
                    dump_len = w.get_ref().metadata()?.len();
                }
                sampler.flush_to(&mut out)?;
                let extra: [&[f64]; 2] = [&[out.len() as f64], &[dump_len as f64]];
                dem::checkpoint::save(&ck_path, &sim, tag, &extra)
                    .with_context(|| format!("writing {}", ck_path.display()))?;
                tracker.checkpoint(step);
                checkpoints += 1;
                if limits.stop_after_checkpoints == Some(checkpoints) {
                    if let Some(b) = bar {
                        b.finish_and_clear();
                    }
                    return Ok(RunReport {
                        series_file: None,
                        samples: out.len(),
                        max_buffered: sampler.max_buffered,
                        sim,
                    });
                }
            }
        }
        // straight to the next step with something to do (one call keeps the step loop's
        // threads busy)
        let to = sched.next_event(step, Some(PROGRESS_EVERY));
        sim.run(to - step)
            .map_err(|e| anyhow::anyhow!("point {}: {e}", point.id))?;
        if sim.step % PROGRESS_EVERY == 0 {
            tracker.update(sim.step);
            if let Some(b) = &bar {
                b.set_position(sim.step);
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    tracker.finish();
    if let Some(mut w) = dump {
        w.flush()?;
    }
    sampler.flush_to(&mut out)?;
    let samples = out.len();
    if samples as u64 != sched.n_samples {
        bail!(
            "point {}: {samples} samples written, the schedule has {}",
            point.id,
            sched.n_samples
        );
    }
    let path = out.finish(prov)?;
    Ok(RunReport {
        series_file: Some(path),
        samples,
        max_buffered: sampler.max_buffered,
        sim,
    })
}

/// The container-frame kick at the start of shaking t_s (physics.md section 1; the decks'
/// `velocity grains set NULL NULL -A w sum yes`): the lab wall starts at speed +A w, so every
/// grain's container-frame velocity changes by `dv_z = -A w` and `v_lab = v + A w cos(w (t -
/// t_s))` is continuous at t_s. The next step starts from the stored forces (as the deck's
/// shaking run, `pre no`). Nothing in the lab frame.
pub fn container_kick(sim: &mut Simulation) {
    let d = &sim.params.drive;
    if d.frame != Frame::Container {
        return;
    }
    let dv = -d.amplitude * d.omega;
    for v in &mut sim.state.v {
        v[2] += dv;
    }
}

/// Checkpoint tag of a point: a hash of what the run depends on (the DEM's numerics version,
/// system, drive, run settings, seed, and the sampled ring of `[analysis] omega_ring`), so a
/// checkpoint of another run, or of another version of the numerics, is refused (a resumed run
/// never mixes two models), while a change of the analysis or the fit keeps it.
pub fn checkpoint_tag(point: &Point) -> String {
    let c = &point.config;
    let run_inputs = (
        dem::VERSION,
        &c.system,
        &c.drive,
        &c.run,
        point.seed,
        c.analysis.omega_ring,
    );
    let json = serde_json::to_string(&run_inputs).expect("configuration serialises");
    blake3::hash(json.as_bytes()).to_hex().to_string()
}

/// The engine's version as provenance records it.
pub fn engine_version() -> String {
    format!("shaker-dem {}", dem::VERSION)
}

/// Provenance of a native run of `point` of `workflow`.
pub fn provenance(workflow: &LoadedWorkflow, point: &Point, version: &str) -> Provenance {
    Provenance::now()
        .with_engine("native", version)
        .with_seed(point.seed)
        .with_hashes(&workflow.hash(), &point.config_hash())
}

impl Native {
    /// Checkpoint tag of `point` run by this engine: [`checkpoint_tag`], marked with the
    /// diagnostic changes of the walls and the blade when there are any.
    pub fn tag(&self, point: &Point) -> String {
        let mut tag = checkpoint_tag(point);
        tag.push_str(&self.diagnostics.tag_suffix());
        tag
    }

    /// The run length [s] of an earlier, shorter run of `point` finished in `dir`, when `point`
    /// differs from it only by a longer `run.run_time`: `shaker make` then extends that run from
    /// its checkpoint ([`Native::extends_run_time`]), bit for bit the run the longer `run_time`
    /// makes from the start, instead of refusing the checkpoint. The candidate length is the
    /// finished series' sample count times the sampling interval (to 12 significant digits, as
    /// a run length is written), which [`Native::resumable`] must confirm (the checkpoint's
    /// tag hashes the run length with all else the run depends on; the series' engine version
    /// must be this one). `None` for the checkpoint of this very run (an interrupted run
    /// resumes), of another run, or without a finished series.
    pub fn earlier_run(&self, point: &Point, dir: &Path) -> Option<f64> {
        let samples = {
            let file = hdf5::File::open(dir.join(SERIES_FILE)).ok()?;
            let series = file.group("series").ok()?;
            let first = series.member_names().ok()?.into_iter().next()?;
            series.dataset(&first).ok()?.size()
        };
        let t = run_length(point, samples as u64)?;
        self.resumable(point, dir, Some(t)).ok()?.1
    }

    /// Whether a run of `point` in `dir` may continue from the checkpoint there (bit for bit):
    /// `Ok((step, None))` when the checkpoint was written for this run (its tag), `Ok((step,
    /// Some(t)))` when it was written for the same point run `earlier = t` seconds, shorter than
    /// this run (an extension: set [`Native::extends_run_time`] to `t`), or for the same point
    /// run for another length `t`, interrupted at a checkpoint within this run's length (`t`
    /// from the run's progress record, [`interrupted_run_time`]: another target continues that
    /// run rather than starting over), in all cases only if the series beside it was written by
    /// this engine version (its provenance); `Err(why not)` otherwise, in words.
    pub fn resumable(
        &self,
        point: &Point,
        dir: &Path,
        earlier: Option<f64>,
    ) -> Result<(u64, Option<f64>), String> {
        let ck = dir.join(CHECKPOINT_FILE);
        if !ck.is_file() {
            return Err(format!("{} has no checkpoint", dir.display()));
        }
        let (tag, step) = dem::checkpoint::header(&ck)?;
        let shorter = earlier.filter(|&t| t < point.config.run.run_time);
        let interrupted = interrupted_run_time(point, dir);
        let extends = if tag == self.tag(point) {
            None
        } else if shorter.is_some_and(|t| tag == self.tag(&with_run_time(point, t))) {
            shorter
        } else if let Some(t) = interrupted.filter(|&t| tag == self.tag(&with_run_time(point, t))) {
            let last = Schedule::of(point, point.derived().timestep)
                .map_err(|e| e.to_string())?
                .last_step();
            if step > last {
                return Err(format!(
                    "{} of a {t} s run is at step {step}, beyond this run's last step {last}",
                    ck.display()
                ));
            }
            Some(t)
        } else {
            return Err(format!(
                "{} was written for another run (configuration, or a run length other than {})",
                ck.display(),
                earlier.map_or("this one".to_string(), |t| format!("{t} s or this one"))
            ));
        };
        let series = dir.join(SERIES_FILE);
        let partial = crate::store::partial_path(&series);
        let file = [partial, series]
            .into_iter()
            .find(|f| f.is_file())
            .ok_or_else(|| format!("{} has no series beside its checkpoint", dir.display()))?;
        let prov = hdf5::File::open(&file)
            .and_then(|f| Provenance::read(&f))
            .map_err(|e| format!("{}: {e}", file.display()))?;
        let version = engine_version();
        if prov.engine_version != version {
            return Err(format!(
                "{} was written by {}, this is {version}",
                file.display(),
                prov.engine_version
            ));
        }
        Ok((step, extends))
    }
}

/// The run length [s] of the interrupted run whose progress record (`progress.json`, written
/// at each checkpoint, removed when the run finishes) is in `dir`, when it is not `point`'s:
/// (last_step - settle_steps) / sample_every + 1 samples of `point`'s schedule
/// ([`run_length`]; a candidate only: [`Native::resumable`] accepts it when the checkpoint's
/// tag is that of `point` run this long).
fn interrupted_run_time(point: &Point, dir: &Path) -> Option<f64> {
    let rec = super::progress::read(dir)?;
    let sched = point.schedule().ok()?;
    let shaken = rec.last_step.checked_sub(sched.settle_steps)?;
    let t = run_length(point, shaken / sched.sample_every + 1)?;
    (t != point.config.run.run_time).then_some(t)
}

/// The run length [s] of `samples` samples of `point`'s schedule: samples x the sampling
/// interval, to 12 significant digits (as a run length is written), the candidate length of a
/// run found in a directory ([`Native::earlier_run`], [`interrupted_run_time`]).
fn run_length(point: &Point, samples: u64) -> Option<f64> {
    let sched = point.schedule().ok()?;
    let t = samples as f64 * sched.sample_every as f64 * sched.dt;
    format!("{t:.11e}").parse().ok()
}

/// `point` with another `run.run_time` [s].
fn with_run_time(point: &Point, t: f64) -> Point {
    let mut q = point.clone();
    q.config.run.run_time = t;
    q
}

impl Engine for Native {
    fn name(&self) -> &'static str {
        "native"
    }
    fn version(&self) -> anyhow::Result<String> {
        Ok(engine_version())
    }
    fn run(
        &self,
        workflow: &LoadedWorkflow,
        point: &Point,
        dir: &Path,
        opts: &RunOptions,
    ) -> anyhow::Result<RunOutput> {
        let version = self.version()?;
        let prov = provenance(workflow, point, &version);
        let tag = self.tag(point);
        let limits = RunLimits {
            diagnostics: self.diagnostics,
            resume_tag: self
                .extends_run_time
                .map(|t| self.tag(&with_run_time(point, t))),
            ..RunLimits::default()
        };
        let r = run_point_limited(point, dir, opts, &tag, &prov, limits)?;
        let timing = dir.join("native_timing.txt");
        std::fs::write(&timing, r.sim.counters.report())
            .with_context(|| format!("writing {}", timing.display()))?;
        Ok(RunOutput {
            series_file: r.series_file.context("the run stopped before its end")?,
            engine: "native".into(),
            engine_version: version,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{Diagnostics, Schedule};
    use crate::dem::WallCurvature;

    /// Each wall diagnostic changes its parameter, and only it, and marks the checkpoint tag
    /// (so a run with it never continues a checkpoint without it, nor the reverse).
    #[test]
    fn wall_diagnostics_change_their_parameter_and_the_tag() {
        let w = crate::config::parse(
            std::path::Path::new("ci.toml"),
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"))
                .unwrap(),
        )
        .unwrap();
        let base = super::dem_params(&w.points().unwrap()[0]).unwrap();
        assert_eq!(base.wall_curvature, WallCurvature::Flat);
        let none = Diagnostics::default();
        let mut p = base.clone();
        none.apply(&mut p);
        assert_eq!(p, base);
        assert!(none.tag_suffix().is_empty() && none.describe().is_empty());
        let curved = Diagnostics {
            lammps_curvature: true,
            ..none
        };
        let lever = Diagnostics {
            lever_overlap: Some(0.0),
            ..none
        };
        let (mut pc, mut pl) = (base.clone(), base.clone());
        curved.apply(&mut pc);
        lever.apply(&mut pl);
        assert_eq!(pc.wall_curvature, WallCurvature::Lammps);
        assert_eq!(pc.wall_lever_overlap, base.wall_lever_overlap);
        assert_eq!(pl.wall_lever_overlap, 0.0);
        assert_eq!(pl.wall_curvature, WallCurvature::Flat);
        let both = Diagnostics {
            lever_overlap: Some(0.0),
            lammps_curvature: true,
            ..none
        };
        // the blade diagnostic changes only the blade's body (ci.toml has no blade: give it one)
        let boxed = Diagnostics {
            box_blade: true,
            ..none
        };
        let row = crate::dem::blade::SphereRow::fused(0.06, 0.008, 0.015, 3.7e-7);
        assert!(row.nx == 14 && row.nz == 3, "{row:?}");
        let mut with_blade = base.clone();
        with_blade.blade = Some(crate::dem::BladeParams {
            length: 0.06,
            thickness: 0.008,
            height: 0.015,
            bottom: 0.01,
            inertia: 3.7e-7,
            body: crate::dem::BladeBody::Spheres(row),
        });
        let mut pb = with_blade.clone();
        boxed.apply(&mut pb);
        assert_eq!(pb.blade.unwrap().body, crate::dem::BladeBody::Box);
        pb.blade.as_mut().unwrap().body = crate::dem::BladeBody::Spheres(row);
        assert_eq!(pb, with_blade);
        assert_eq!(base.cone_history, crate::dem::ConeHistory::Continuous);
        let history = Diagnostics {
            per_part_cone_history: true,
            ..none
        };
        let mut ph = base.clone();
        history.apply(&mut ph);
        assert_eq!(ph.cone_history, crate::dem::ConeHistory::PerPart);
        ph.cone_history = crate::dem::ConeHistory::Continuous;
        assert_eq!(ph, base);
        let tags = [&curved, &lever, &both, &boxed, &history].map(|d| d.tag_suffix());
        assert!(tags.iter().all(|t| !t.is_empty()));
        for i in 0..5 {
            for j in 0..i {
                assert_ne!(tags[i], tags[j]);
            }
        }
        assert_eq!(both.describe().len(), 2);
        assert_eq!(boxed.describe().len(), 1);
    }

    /// Jumping from event to event visits exactly the steps at which the run loop acts
    /// (brute force over every step), for schedules with and without dumps, checkpoints and
    /// a progress bar.
    #[test]
    fn next_event_visits_every_event_step() {
        for (settle, every, dump, ck, bar) in [
            (0, 1, None, None, None),
            (37, 10, Some(25), Some(100), Some(64)),
            (500, 7, None, Some(33), None),
            (3, 1000, Some(1), None, Some(1000)),
        ] {
            let s = Schedule {
                settle_steps: settle,
                sample_every: every,
                n_samples: 40,
                dump_every: dump,
                checkpoint_every: ck,
            };
            let on = |st: u64, e: Option<u64>| {
                e.is_some_and(|e| st >= settle && (st - settle).is_multiple_of(e))
            };
            let acts = |st: u64| {
                st == settle
                    || on(st, Some(every))
                    || on(st, dump)
                    || ck.is_some_and(|e| st.is_multiple_of(e))
                    || bar.is_some_and(|e| st.is_multiple_of(e))
                    || st == s.last_step()
            };
            let brute: Vec<u64> = (1..=s.last_step()).filter(|&st| acts(st)).collect();
            let mut jumps = Vec::new();
            let mut st = 0;
            while st < s.last_step() {
                st = s.next_event(st, bar);
                jumps.push(st);
            }
            assert_eq!(jumps, brute, "{settle} {every} {dump:?} {ck:?} {bar:?}");
        }
    }
}

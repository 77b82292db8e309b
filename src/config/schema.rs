//! The workflow file schema (TOML). SI units throughout: metres, kilograms, seconds, pascals,
//! hertz. Every table refuses unknown keys (`deny_unknown_fields`); every field has a default
//! taken from the reference system of `shared/spec/physics.md` section 1, so a workflow file
//! only states what differs from it.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The whole workflow file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Workflow {
    pub workflow: WorkflowMeta,
    pub system: System,
    pub drive: Drive,
    pub run: Run,
    pub engines: Engines,
    pub analysis: Analysis,
    pub fit: Fit,
    /// Extra sweep axes: dotted field paths mapped to lists of values, e.g.
    /// `"run.n_grains" = [500, 2600]`. Combined with the `drive.gamma` list (see `sweep_mode`).
    pub sweep: Sweep,
    /// Cluster scheduler settings for `shaker make --scheduler slurm`.
    pub scheduler: Scheduler,
    /// `[[data]]`: external (experimental) series, analysed and fitted like sweep points.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub data: Vec<DataSet>,
}

/// One `[[data]]` entry: an external series (e.g. a blade encoder of the experiment) analysed
/// and fitted like a sweep point, under its own id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataSet {
    /// Id, like a point's (letters, digits, `-`, `_`, `.`).
    pub name: String,
    /// File, relative to the workflow file: HDF5 (`.h5`/`.hdf5`, /series/<series> with attr
    /// dt) or a text/CSV table (see [`crate::series::table`]).
    pub path: String,
    /// Which series it is: `omega`, `omega_i`, `blade` or `omega_ring`.
    pub series: String,
    /// Reduced acceleration of the measurement.
    pub gamma: f64,
    /// Columns of a text table: `["t", "angle"]` (an angle in rad, differentiated),
    /// `["t", "omega"]`, or `["angle"]` / `["omega"]` with `dt`. Absent: the table's header.
    #[serde(default)]
    pub columns: Option<Vec<String>>,
    /// Sampling step [s] of a table without a time column.
    #[serde(default)]
    pub dt: Option<f64>,
}

/// `[workflow]`: naming and where outputs go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorkflowMeta {
    /// Name of the study (letters, digits, `-`, `_`).
    pub name: String,
    /// Workspace directory for all outputs, relative to the workflow file's directory.
    pub workspace: String,
}

impl Default for WorkflowMeta {
    fn default() -> Self {
        Self {
            name: "shaker".into(),
            workspace: "runs/shaker".into(),
        }
    }
}

/// `[system]`: grains, container and the optional blade.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct System {
    pub grains: Grains,
    pub container: Container,
    pub blade: Blade,
}

/// Damping law of the normal contact force.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Damping {
    /// LAMMPS `damping tsuji`: eta_n = alpha(e) sqrt(m* k_n), Tsuji's polynomial alpha(e).
    /// Engines are given the input restitution that reproduces `restitution` (PITFALLS item 4).
    Tsuji,
    /// LAMMPS `damping viscoelastic`: eta_n = eta_n0 a m*, a the contact radius.
    Viscoelastic,
    /// LIGGGHTS's restitution form: beta = ln e / sqrt(ln^2 e + pi^2),
    /// gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* sqrt(R* delta).
    Restitution,
}

/// `[system.grains]`: monodisperse spheres and their contact law (Hertz-Mindlin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Grains {
    /// Sphere diameter d [m].
    pub diameter: f64,
    /// Material density rho [kg/m^3].
    pub density: f64,
    /// Young modulus E [Pa] used in contacts (steel is 2e11; softened values lengthen the contact
    /// time as E^(-2/5)).
    pub young_modulus: f64,
    /// Poisson ratio nu [-], 0 <= nu < 0.5.
    pub poisson_ratio: f64,
    /// Normal coefficient of restitution e [-] (the physical one, measured in a head-on impact),
    /// 0 < e <= 1. Used by `tsuji` and `restitution` damping.
    pub restitution: f64,
    /// Normal damping law.
    pub damping: Damping,
    /// eta_n0 [1/(m s)] for `damping = "viscoelastic"` (required there, refused elsewhere).
    pub viscoelastic_eta: Option<f64>,
    /// Coulomb friction coefficient between grains mu [-].
    pub friction: f64,
    /// Coulomb friction coefficient between grains and walls [-] (defaults to `friction`).
    pub wall_friction: Option<f64>,
}

impl Default for Grains {
    fn default() -> Self {
        Self {
            diameter: 4e-3,
            density: 7850.0,
            young_modulus: 2e9,
            poisson_ratio: 0.3,
            restitution: 0.9,
            damping: Damping::Tsuji,
            viscoelastic_eta: None,
            friction: 0.3,
            wall_friction: None,
        }
    }
}

/// Shape of the conical floor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Orientation {
    /// Raised centre: the flat cap of radius `cap_radius` at z = `cone_apex_height`, the cone
    /// falling with slope h/R towards the side wall: z(r) = h - (h/R)(r - r_cap).
    Up,
    /// Funnel: the cap at z = 0, z(r) = (h/R)(r - r_cap).
    Down,
    /// Plane floor at z = 0.
    Flat,
}

/// `[system.container]`: a vertical cylinder (axis = z through x = y = 0) with a conical floor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Container {
    /// Inner radius R of the cylinder [m].
    pub radius: f64,
    /// Height of the lid above z = 0 [m].
    pub height: f64,
    /// Cone height h [m]: the apex height above the rim (up) or depth below it (down).
    pub cone_apex_height: f64,
    /// Radius of the flat cap that truncates the cone at its apex [m]; must be at least the grain
    /// radius (PITFALLS item 3: smaller caps give NaN or lost grains in LAMMPS).
    pub cap_radius: f64,
    /// Floor shape.
    pub orientation: Orientation,
}

impl Default for Container {
    fn default() -> Self {
        Self {
            radius: 0.045,
            height: 0.2,
            cone_apex_height: 0.006,
            cap_radius: 0.003,
            orientation: Orientation::Up,
        }
    }
}

/// `[system.blade]`: a rigid vertical plate on the axis that rotates only about z (the tracer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Blade {
    /// Whether the blade is present.
    pub enabled: bool,
    /// Radial span, tip to tip, through the axis [m].
    pub length: f64,
    /// Thickness [m].
    pub thickness: f64,
    /// Vertical extent [m].
    pub height: f64,
    /// Moment of inertia about z [kg m^2]; give this or `density`, not both.
    pub inertia: Option<f64>,
    /// Density of the blade material [kg/m^3]; the inertia then follows from the plate's shape.
    pub density: Option<f64>,
    /// Gap between the blade's lower edge and the highest point of the floor at rest [m]. It must
    /// exceed one grain diameter (in the lab frame, one diameter plus the shaking amplitude):
    /// there is no blade-floor contact (PITFALLS item 6).
    pub clearance: f64,
}

impl Default for Blade {
    fn default() -> Self {
        Self {
            enabled: false,
            length: 0.06,
            thickness: 0.008,
            height: 0.015,
            inertia: None,
            density: None,
            clearance: 0.008,
        }
    }
}

/// Frame in which the drive is applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// Static walls, gravity g_eff(t) = -g + A w^2 sin(w t) (physics.md section 1).
    Container,
    /// Walls moving as z_w(t) = A sin(w t) under constant gravity.
    Lab,
}

/// A single value or a list of values (a sweep axis).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany {
    One(f64),
    Many(Vec<f64>),
}

impl OneOrMany {
    pub fn values(&self) -> Vec<f64> {
        match self {
            OneOrMany::One(v) => vec![*v],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// `[drive]`: sinusoidal vertical shaking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Drive {
    /// Shaking frequency f [Hz].
    pub frequency: f64,
    /// Reduced acceleration Gamma = A (2 pi f)^2 / g [-]: one value or a list (one point each).
    pub gamma: OneOrMany,
    /// Frame of the drive.
    pub frame: Frame,
}

impl Default for Drive {
    fn default() -> Self {
        Self {
            frequency: 200.0,
            gamma: OneOrMany::One(39.8),
            frame: Frame::Container,
        }
    }
}

/// Simulation engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EngineKind {
    Native,
    Lammps,
    Liggghts,
}

impl EngineKind {
    pub fn name(self) -> &'static str {
        match self {
            EngineKind::Native => "native",
            EngineKind::Lammps => "lammps",
            EngineKind::Liggghts => "liggghts",
        }
    }
}

/// `[run]`: what to simulate and how long.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Run {
    pub engine: EngineKind,
    /// Number of grains N.
    pub n_grains: u64,
    /// Time step [s]; absent = the largest step not above the contact time / 50 that divides
    /// `output_interval` ([`super::schedule::default_timestep`]).
    pub timestep: Option<f64>,
    /// Settling time under plain gravity before shaking starts [s].
    pub settle_time: f64,
    /// Shaken time recorded [s].
    pub run_time: f64,
    /// Sampling interval of the on-the-fly series (Omega, Omega_I, blade omega) [s].
    pub output_interval: f64,
    /// Interval of full per-grain dumps [s]; absent = no dumps.
    pub dump_interval: Option<f64>,
    /// Interval of restart/checkpoint files [s]; absent = none.
    pub restart_interval: Option<f64>,
    /// Workflow seed; each sweep point derives its own seed from this and its id.
    pub seed: u64,
    /// MPI ranks per point (LAMMPS, LIGGGHTS) or threads (native).
    pub mpi_ranks: u32,
    /// Start every point from this bed instead of inserting its own grains; absent = each
    /// point inserts from its own seed. Settling (`settle_time`) and shaking follow as usual.
    /// Left out of the serialised configuration when absent, so the hashes of workflows
    /// without it are those they had before it existed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_bed: Option<InitialBed>,
}

/// `[run] initial_bed = { path = "...", blake3 = "..." }`: a settled bed that every point
/// starts from (`shaker bed` writes one and prints this line), so that runs differing by a
/// setting (time step, modulus, Gamma) do not also differ by their beds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialBed {
    /// LAMMPS `atom_style sphere` data file (the type-1 atoms are the grains; LAMMPS's
    /// `write_data` or `shaker bed`), relative to the workflow file.
    pub path: String,
    /// blake3 (hex) of the file's bytes: the workflow names the bed's content, so the seed and
    /// the workflow file still determine every result, and an edited bed is refused.
    pub blake3: String,
}

impl Default for Run {
    fn default() -> Self {
        Self {
            engine: EngineKind::Native,
            n_grains: 2600,
            timestep: None,
            settle_time: 0.3,
            run_time: 10.0,
            output_interval: 1e-4,
            dump_interval: None,
            restart_interval: None,
            seed: 1,
            mpi_ranks: 1,
            initial_bed: None,
        }
    }
}

/// `[engines]`: where the external binaries are (looked up on PATH when a bare name).
/// The environment variables `SHAKER_LMP`, `SHAKER_LIGGGHTS` and `SHAKER_MPIRUN` override these.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Engines {
    pub lammps: String,
    pub liggghts: String,
    pub mpirun: String,
}

impl Default for Engines {
    fn default() -> Self {
        Self {
            lammps: "lmp".into(),
            liggghts: "liggghts".into(),
            mpirun: "mpirun".into(),
        }
    }
}

/// Spectral window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Window {
    Hann,
    Boxcar,
}

/// `[analysis]`: which series and how their spectra and MSDs are estimated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Analysis {
    /// Series to analyse: `omega` (paper's Omega), `omega_i` (sum L_z / sum r^2), `blade`
    /// (analysed at the points that have a blade).
    pub series: Vec<String>,
    /// Welch segment length [samples].
    pub nperseg: u64,
    /// Welch overlap fraction, 0 <= overlap < 1.
    pub overlap: f64,
    pub window: Window,
    /// Number of logarithmic frequency bins of the output spectrum.
    pub log_bins: u32,
    /// Windows tau_f [s] of the forward moving average Omega_s.
    pub tau_f: Vec<f64>,
    /// `[r_min, r_max]` [m]: the ring of grains whose distance from the axis lies in it, for
    /// the series `omega_ring` ([`crate::series::omega_ring`]: the paper's Omega over the
    /// grains currently in the ring). Absent = no such series (and no change to any hash).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub omega_ring: Option<[f64; 2]>,
}

impl Default for Analysis {
    fn default() -> Self {
        Self {
            series: vec!["omega".into()],
            nperseg: 1 << 16,
            overlap: 0.5,
            window: Window::Hann,
            log_bins: 60,
            tau_f: vec![0.1, 1.0],
            omega_ring: None,
        }
    }
}

/// Objective of the spectral fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Debiased Whittle likelihood of the periodogram (its expectation for the record).
    Whittle,
    /// Whittle likelihood against the infinite-record spectrum (biased for slow modes).
    WhittlePlain,
    /// Least squares of log S on log-binned spectra (the paper's practice).
    LogLsq,
    /// Exact Gaussian likelihood of the series (Kalman filter).
    Exact,
}

/// `[fit]`: Langevin models fitted to each analysed series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fit {
    /// Model names: `ou`, `two-ou`, `tracer3`, `itinerant`, `baldovin`. Each is fitted to the
    /// series it describes: the tracer models (`tracer3`, `itinerant`, `baldovin`) to the
    /// blade's `blade`, the collective ones (`ou`, `two-ou`) to `omega` and `omega_i`.
    pub models: Vec<String>,
    /// Per series, the models to fit instead (e.g. `blade = ["ou", "tracer3"]`).
    pub per_series: BTreeMap<String, Vec<String>>,
    /// Lower edge of the fitted band [Hz].
    pub fmin: f64,
    /// Upper edge of the fitted band [Hz]; absent = Nyquist.
    pub fmax: Option<f64>,
    /// Bands excluded from the fit, as [lo, hi] pairs [Hz] (e.g. the driving peak).
    pub exclude: Vec<[f64; 2]>,
    pub objective: Objective,
    /// Hold `q` (or the model's variance parameter) at the measured variance, as the paper does.
    pub fix_variance: bool,
}

impl Default for Fit {
    fn default() -> Self {
        Self {
            models: vec!["two-ou".into()],
            per_series: BTreeMap::new(),
            fmin: 0.0,
            fmax: None,
            exclude: vec![],
            objective: Objective::Whittle,
            fix_variance: false,
        }
    }
}

/// How sweep axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SweepMode {
    /// Every combination of the axes.
    Product,
    /// The i-th values of every axis together (all lists of one length).
    Zip,
}

/// `[sweep]`: extra axes beyond `drive.gamma`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sweep {
    pub mode: SweepMode,
    /// Dotted path -> values, e.g. `axes = { "run.n_grains" = [500, 2600], "run.seed" = [1, 2] }`.
    pub axes: std::collections::BTreeMap<String, Vec<toml::Value>>,
}

impl Default for Sweep {
    fn default() -> Self {
        Self {
            mode: SweepMode::Product,
            axes: Default::default(),
        }
    }
}

/// `[scheduler]`: batch jobs for a cluster (`shaker make --scheduler slurm`). Values are checked
/// before they reach a job script: names of letters, digits, `-`, `_`, `.`; a time limit as
/// `MM`, `HH:MM:SS` or `D-HH:MM:SS`; a memory size as digits with an optional `K`, `M`, `G`, `T`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scheduler {
    /// Slurm partition (`--partition`); absent = the cluster's default.
    pub partition: Option<String>,
    /// Slurm account (`--account`); absent = the user's default.
    pub account: Option<String>,
    /// Wall-time limit of one point's job (`--time`).
    pub time_limit: String,
    /// Memory of one job (`--mem`, e.g. `4G`); absent = the partition's default.
    pub memory: Option<String>,
    /// MPI launcher inside a job: `srun` or `mpirun`.
    pub launcher: String,
}

impl Default for Scheduler {
    fn default() -> Self {
        Self {
            partition: None,
            account: None,
            time_limit: "24:00:00".into(),
            memory: None,
            launcher: "srun".into(),
        }
    }
}

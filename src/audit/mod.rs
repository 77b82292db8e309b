//! Engine audit: short standard decks run through an engine, each measured value compared with
//! one computed independently here ([`expect`]).
//!
//! Checks (physics.md section 5, PITFALLS.md items 1, 2, 4, 4b and its angular momentum table):
//! - `angmom/<style>`: relative change |L_after - L_before| / |L_before| of the total angular
//!   momentum L = sum m r x v + (2/5) m R^2 omega across one oblique frictional sphere-sphere
//!   contact, for each pair style; expected 0 (round-off). A torque applied at R instead of
//!   R - delta/2 changes L by -delta n x F_t per unit time of contact.
//! - `wall/static-overlap`: overlap of a sphere resting on a `hertz/material` plane wall under
//!   gravity against the Hertz value with E* = E / (2 (1 - nu^2)).
//! - `restitution/<model>`: head-on restitution against the value of the damping model's own
//!   contact ODE (the input e is shown; Tsuji's polynomial does not return it exactly).
//! - `wall/torque-lever-arm`: spin of a sphere after an oblique impact on a plane wall in full
//!   sliding against omega = (mu / I) int (R - delta/2) |F_n| dt from the contact ODE.
//! - `wall/moving-region`: a sphere at rest dropped on a plane region that moves sideways at V
//!   must reach rolling at 2 V / 7; a wall whose velocity is not seen leaves it at rest.

pub mod checks;
pub mod deck;
pub mod expect;
pub mod lammps;
pub mod liggghts;
pub mod native;
pub mod thermo;

use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One audit check.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Check {
    pub name: String,
    pub measured: f64,
    pub expected: f64,
    /// Pass when |measured - expected| <= tolerance.
    pub tolerance: f64,
    pub unit: String,
    pub pass: bool,
    /// What a failure means for the physics.
    pub meaning: String,
    /// Inputs and side values (input restitution, stock formula, ...).
    pub detail: String,
}

impl Check {
    pub fn new(
        name: impl Into<String>,
        measured: f64,
        expected: f64,
        tolerance: f64,
        unit: &str,
    ) -> Self {
        let pass = (measured - expected).abs() <= tolerance;
        Self {
            name: name.into(),
            measured,
            expected,
            tolerance,
            unit: unit.into(),
            pass,
            meaning: String::new(),
            detail: String::new(),
        }
    }
    pub fn meaning(mut self, m: impl Into<String>) -> Self {
        self.meaning = m.into();
        self
    }
    pub fn detail(mut self, d: impl Into<String>) -> Self {
        self.detail = d.into();
        self
    }
}

/// The engine an audit runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A LAMMPS binary (stock `lmp`, the patched build, or any path).
    Lammps(PathBuf),
    /// A LIGGGHTS binary.
    Liggghts(PathBuf),
    /// The native DEM (`crate::dem`), in-process.
    Native,
}

impl Target {
    /// From the `--engine` value: `lammps` (`$SHAKER_LMP` or `lmp`), `patched` (the registered
    /// patched build), `liggghts` (`$SHAKER_LIGGGHTS` or `liggghts`), or a path to a binary
    /// (LIGGGHTS when its file name contains `liggghts`, else LAMMPS).
    pub fn parse(s: &str) -> Result<Self> {
        let env = |k: &str, d: &str| {
            std::env::var(k)
                .ok()
                .filter(|v| !v.is_empty())
                .unwrap_or_else(|| d.to_string())
        };
        Ok(match s {
            "lammps" => Target::Lammps(crate::engine::patched::resolve_lammps_binary(&env(
                "SHAKER_LMP",
                "lmp",
            ))?),
            "patched" => Target::Lammps(crate::engine::patched::resolve_lammps_binary("patched")?),
            "liggghts" => Target::Liggghts(PathBuf::from(env("SHAKER_LIGGGHTS", "liggghts"))),
            "native" => Target::Native,
            p => {
                let path = PathBuf::from(p);
                if !path.is_file() {
                    bail!(
                        "--engine {p}: not lammps, liggghts, native, patched, nor an existing file"
                    );
                }
                let name = path
                    .file_name()
                    .map(|n| n.to_string_lossy().to_lowercase())
                    .unwrap_or_default();
                if name.contains("liggghts") {
                    Target::Liggghts(path)
                } else {
                    Target::Lammps(path)
                }
            }
        })
    }

    pub fn label(&self) -> String {
        match self {
            Target::Lammps(p) if crate::engine::patched::is_patched(p) => {
                format!("LAMMPS {} (patched build)", p.display())
            }
            Target::Lammps(p) => format!("LAMMPS {}", p.display()),
            Target::Liggghts(p) => format!("LIGGGHTS {}", p.display()),
            Target::Native => "native DEM (crate::dem)".into(),
        }
    }
}

/// Standard material and contact values of the audit decks (steel-like grains, d = 4 mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus [Pa].
    pub young: f64,
    pub poisson: f64,
    /// Density [kg/m^3].
    pub density: f64,
    /// Diameter [m].
    pub diameter: f64,
    /// Input restitution.
    pub restitution: f64,
    pub friction: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            young: 2.0e9,
            poisson: 0.3,
            density: 7800.0,
            diameter: 0.004,
            restitution: 0.9,
            friction: 0.5,
        }
    }
}

impl Material {
    pub fn radius(&self) -> f64 {
        self.diameter / 2.0
    }
    pub fn mass(&self) -> f64 {
        expect::sphere_mass(self.diameter, self.density)
    }
    /// E* of two bodies of this material.
    pub fn e_star(&self) -> f64 {
        expect::effective_modulus(self.young, self.poisson)
    }
}

/// Initial state of the oblique two-sphere collision: far from the origin (large orbital part
/// of L), impact parameter below d, spins on both.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Oblique {
    pub x: [[f64; 3]; 2],
    pub v: [[f64; 3]; 2],
    pub omega: [[f64; 3]; 2],
    pub dt: f64,
    pub steps: u64,
}

impl Default for Oblique {
    fn default() -> Self {
        Self {
            x: [[0.012, 0.018, 0.025], [0.0154, 0.0201, 0.0265]],
            v: [[0.6, 0.0, 0.0], [-0.6, 0.0, 0.0]],
            omega: [[25.0, -15.0, 40.0], [-20.0, 35.0, -45.0]],
            dt: 1.0e-7,
            steps: 12_000,
        }
    }
}

/// Relative change of total angular momentum (first vs last row), with the minimum centre
/// distance over the rows (to prove a contact happened).
pub fn angmom_change(l_first: [f64; 3], l_last: [f64; 3]) -> f64 {
    let d: f64 = (0..3).map(|k| (l_last[k] - l_first[k]).powi(2)).sum();
    let n: f64 = l_first.iter().map(|a| a * a).sum();
    (d / n).sqrt()
}

/// Tolerance of the angular momentum checks (round-off is ~1e-14; the lever-arm error is
/// 1e-4 .. 1e-2 for these decks).
pub const ANGMOM_TOL: f64 = 1.0e-9;

pub(crate) const MEANING_ANGMOM: &str = "tangential torque not applied at the contact point: each contact creates or destroys angular momentum (-delta n x F_t), biasing grain spins and the collective rotation Omega";
pub(crate) const MEANING_WALL_MODULUS: &str = "the wall's Hertz stiffness differs from the grain-grain value for the same material: wrong wall overlap, contact time and restitution at the floor and side wall";
pub(crate) const MEANING_WALL_LEVER: &str = "the wall friction torque is applied at R instead of the contact point R - delta/2: grains spin up too fast on the floor and side wall, biasing Omega";
pub(crate) const MEANING_RESTITUTION: &str = "the damping model does not give its documented restitution: energy input from the vibrated floor and the granular temperature are off";
pub(crate) const MEANING_MOVING_WALL: &str = "the wall velocity of a moving region is not seen by friction/damping: the shaken floor does not drive grains tangentially (PITFALLS 2)";

/// A scratch directory for the decks of one audit (removed on drop unless kept).
pub struct Workdir {
    pub path: PathBuf,
    keep: bool,
}

impl Workdir {
    pub fn new(keep: Option<&Path>) -> Result<Self> {
        match keep {
            Some(p) => {
                std::fs::create_dir_all(p).with_context(|| p.display().to_string())?;
                Ok(Self {
                    path: p.to_path_buf(),
                    keep: true,
                })
            }
            None => {
                use std::sync::atomic::{AtomicU64, Ordering};
                static N: AtomicU64 = AtomicU64::new(0);
                let p = std::env::temp_dir().join(format!(
                    "shaker-audit-{}-{}",
                    std::process::id(),
                    N.fetch_add(1, Ordering::Relaxed)
                ));
                std::fs::create_dir_all(&p).with_context(|| p.display().to_string())?;
                Ok(Self {
                    path: p,
                    keep: false,
                })
            }
        }
    }
}

impl Drop for Workdir {
    fn drop(&mut self) {
        if !self.keep {
            let _ = std::fs::remove_dir_all(&self.path);
        }
    }
}

/// Run every check of the audit on `target`, decks written under `dir`.
pub fn run(target: &Target, dir: &Path) -> Result<Vec<Check>> {
    let m = Material::default();
    match target {
        Target::Lammps(bin) => lammps::audit(bin, dir, &m),
        Target::Liggghts(bin) => liggghts::audit(bin, dir, &m),
        Target::Native => native::audit(&m),
    }
}

/// The checks as a text table; failures are followed by what they mean.
pub fn table(checks: &[Check]) -> String {
    let w = checks
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(5)
        .max(5);
    let mut s = format!(
        "{:<w$}  {:>13}  {:>13}  {:>9}  {:<5}  {}\n",
        "check", "measured", "expected", "tol", "unit", "result"
    );
    for c in checks {
        s += &format!(
            "{:<w$}  {:>13.6e}  {:>13.6e}  {:>9.2e}  {:<5}  {}\n",
            c.name,
            c.measured,
            c.expected,
            c.tolerance,
            c.unit,
            if c.pass { "pass" } else { "FAIL" }
        );
    }
    for c in checks {
        if !c.detail.is_empty() {
            s += &format!("  {}: {}\n", c.name, c.detail);
        }
    }
    let fails: Vec<&Check> = checks.iter().filter(|c| !c.pass).collect();
    if fails.is_empty() {
        s += "all checks pass\n";
    } else {
        s += &format!("{} of {} checks FAIL:\n", fails.len(), checks.len());
        for c in fails {
            s += &format!("  {}: {}\n", c.name, c.meaning);
        }
    }
    s
}

//! Input decks for the external engines, rendered from a validated sweep point only: every
//! number in a deck is a typed value of the configuration (or derived from it) printed in
//! shortest round-trip form (`{:e}`), every word an enum's name; no text from the workflow
//! file reaches a deck (LAMMPS has a `shell` command). A deck is a pure function of the point
//! (its configuration and seed), so it is deterministic.
//!
//! The decks' text lives in `lammps_inputs/` as LAMMPS / LIGGGHTS files cut into sections with
//! typed placeholders (`template`); `lammps` renders LAMMPS decks, `liggghts` LIGGGHTS decks
//! (with `stl` meshes); [`for_point`] picks the one of a point's engine. tests/deck_golden.rs
//! pins the rendered decks of the CI and paper workflows.

pub mod data;
pub mod lammps;
pub mod liggghts;
pub mod restitution;
pub mod stl;
pub mod template;

use crate::config::{EngineKind, Engines, Frame, Point, G};
use anyhow::Context;
use std::path::Path;
use template::Value::{Int, Label, Num, Word};

/// Version of the deck generator: part of the deck stage's inputs, bumped when a rendered deck
/// changes (the decks' golden files in tests/golden change with it).
pub const VERSION: &str = "1";

/// Deck options that are not physics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckOptions {
    /// Text dumps (%.10g) beside the binary ones.
    pub text_dump: bool,
    /// LIGGGHTS: segments per circle of the STL walls.
    pub segments: u32,
    /// LAMMPS: the deck is for the patched build (no wall-modulus workaround); implied by
    /// `[engines] lammps = "patched"`.
    pub patched: bool,
}

impl Default for DeckOptions {
    fn default() -> Self {
        Self {
            text_dump: false,
            segments: stl::DEFAULT_SEGMENTS,
            patched: false,
        }
    }
}

/// The deck of a point for its engine (`None` for the native engine, which needs none).
pub fn for_point(
    point: &Point,
    engines: &Engines,
    opts: &DeckOptions,
) -> anyhow::Result<Option<Deck>> {
    Ok(match point.config.run.engine {
        EngineKind::Native => None,
        EngineKind::Liggghts => Some(liggghts::render(
            point,
            &liggghts::Options {
                text_dump: opts.text_dump,
                segments: opts.segments,
                initial_state: None,
            },
        )?),
        EngineKind::Lammps => Some(lammps::render(
            point,
            &lammps::Options {
                text_dump: opts.text_dump,
                patched_walls: opts.patched || engines.lammps == "patched",
                initial_state: None,
            },
        )?),
    })
}

/// A rendered deck: file names (relative to the run directory) and their contents. The first
/// file is the one to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Deck {
    pub files: Vec<(String, String)>,
}

impl Deck {
    /// The main input file's name.
    pub fn main(&self) -> &str {
        self.files.first().map(|f| f.0.as_str()).unwrap_or("")
    }

    /// Write every file into `dir` (created if needed), each to a temporary name then renamed.
    pub fn write_to(&self, dir: &Path) -> anyhow::Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (name, text) in &self.files {
            let target = dir.join(name);
            let tmp = dir.join(format!(".{name}.tmp"));
            std::fs::write(&tmp, text)
                .with_context(|| format!("cannot write {}", tmp.display()))?;
            std::fs::rename(&tmp, &target).with_context(|| {
                format!("cannot rename {} to {}", tmp.display(), target.display())
            })?;
        }
        Ok(())
    }
}

/// A number in a deck: shortest representation that parses back to the same f64.
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

/// The first lines of every deck file (lammps_inputs/header.lmp): tool version, `title`, and
/// the point's provenance (id, Gamma, seed, config hash).
pub(crate) fn header(point: &Point, title: &str) -> anyhow::Result<String> {
    template::get("header.lmp").fill(
        "header",
        &[
            ("version", Word(env!("CARGO_PKG_VERSION"))),
            ("title", Label(title.into())),
            ("point", Label(point.id.clone())),
            ("gamma", Num(point.gamma)),
            ("seed", Int(point.seed)),
            ("hash", Label(point.config_hash())),
        ],
    )
}

/// The series both engines compute with the same commands (lammps_inputs/series.lmp): Omega
/// over the ring `[analysis] omega_ring` when it is set, the kinetic energy (the lab frame
/// subtracts the wall velocity A w cos(w (t - t_s))) and the bed height.
pub(crate) fn shared_series(point: &Point, p: &lammps::Plan) -> anyhow::Result<String> {
    let t = template::get("series.lmp");
    let mut s = String::new();
    if let Some([lo, hi]) = p.ring {
        s += &t.fill(
            "ring",
            &[("r2_min", Num(lo * lo)), ("r2_max", Num(hi * hi))],
        )?;
    }
    let lab = p.frame == Frame::Lab;
    if lab {
        s += &t.fill(
            "kinetic_lab",
            &[
                ("ts", Num(p.settle_time)),
                ("aw", Num(p.amplitude * p.omega)),
                ("w", Num(p.omega)),
            ],
        )?;
    } else {
        s += &t.text("kinetic_container")?;
    }
    s += &t.fill(
        "bed",
        &[
            ("top", Num(point.derived().floor_top)),
            ("minus_zw", Word(if lab { "-v_zw" } else { "" })),
        ],
    )?;
    Ok(s)
}

/// Section `gravity_lab` or `gravity_container` of an engine's template `t`: constant g in the
/// lab frame (the walls move); in the container frame g_eff(t) = -g + A w^2 sin(w (t - t_s)),
/// given as the magnitude g - A w^2 sin(w (t - t_s)) along -z (physics.md section 1).
pub(crate) fn gravity(t: &template::Template, p: &lammps::Plan) -> anyhow::Result<String> {
    match p.frame {
        Frame::Lab => t.fill("gravity_lab", &[("g", Num(G))]),
        Frame::Container => t.fill(
            "gravity_container",
            &[
                ("g", Num(G)),
                ("ts", Num(p.settle_time)),
                ("aw2", Num(p.amplitude * p.omega * p.omega)),
                ("w", Num(p.omega)),
            ],
        ),
    }
}

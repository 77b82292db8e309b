//! Input decks for the external engines, rendered from a validated sweep point only: every
//! number in a deck is a typed value of the configuration (or derived from it) printed in
//! shortest round-trip form (`{:e}`), every word an enum's name; no text from the workflow
//! file reaches a deck (LAMMPS has a `shell` command). A deck is a pure function of the point
//! (its configuration and seed), so it is deterministic.
//!
//! `lammps` renders LAMMPS decks; LIGGGHTS decks will sit beside it.

pub mod lammps;
pub mod liggghts;
pub mod restitution;
pub mod stl;

use anyhow::Context;
use std::path::Path;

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

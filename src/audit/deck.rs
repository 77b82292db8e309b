//! Writing a generated deck and running it through a LAMMPS-family binary.

use super::thermo::{last_block, Thermo};
use anyhow::{bail, Context, Result};
use std::path::Path;
use std::process::Stdio;

/// A deck under construction: one command per line. Numbers are written with `{:e}` (shortest
/// round-trip form), so the engine reads exactly the typed value.
#[derive(Debug, Default, Clone)]
pub struct Deck(pub String);

impl Deck {
    pub fn line(&mut self, s: impl AsRef<str>) -> &mut Self {
        self.0.push_str(s.as_ref());
        self.0.push('\n');
        self
    }
}

/// A number as a deck token (round-trip exact).
pub fn num(x: f64) -> String {
    format!("{x:e}")
}

/// Write `deck` as `<dir>/in.<name>`, run `bin -in in.<name> -log log.<name>` in `dir` with
/// stdout to `screen.<name>` (never `-screen none`: LIGGGHTS can crash on it), and return the
/// last thermo block of the log. A failed run reports the engine's ERROR line and the deck.
pub fn run_deck(bin: &Path, dir: &Path, name: &str, deck: &Deck) -> Result<Thermo> {
    let input = dir.join(format!("in.{name}"));
    let log = dir.join(format!("log.{name}"));
    let screen = dir.join(format!("screen.{name}"));
    std::fs::write(&input, &deck.0).with_context(|| input.display().to_string())?;
    let out = std::fs::File::create(&screen).with_context(|| screen.display().to_string())?;
    let err = out.try_clone().context("dup of the screen file")?;
    let status = crate::spawn::command(bin)
        .arg("-in")
        .arg(format!("in.{name}"))
        .arg("-log")
        .arg(format!("log.{name}"))
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .status()
        .with_context(|| format!("cannot run {}", bin.display()))?;
    let text = std::fs::read_to_string(&screen).unwrap_or_default();
    let error = text
        .lines()
        .find(|l| l.contains("ERROR"))
        .map(str::to_string);
    if !status.success() || error.is_some() {
        bail!(
            "{} failed on {} ({status}): {}",
            bin.display(),
            input.display(),
            error.unwrap_or_else(|| text.lines().rev().take(5).collect::<Vec<_>>().join(" | "))
        );
    }
    last_block(&log)
}

//! Thermo blocks of a LAMMPS / LIGGGHTS log: the header line starting with `Step`, the numeric
//! rows under it, up to `Loop time`.

use anyhow::{bail, Context, Result};
use std::path::Path;

/// One thermo block.
#[derive(Debug, Clone, PartialEq)]
pub struct Thermo {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Thermo {
    /// Index of a column by its header name (e.g. `v_lx`, `c_L[1]`); LIGGGHTS prints the
    /// name without its `v_` / `c_` / `f_` prefix, which matches too.
    pub fn col(&self, name: &str) -> Result<usize> {
        let bare = ["v_", "c_", "f_"]
            .iter()
            .find_map(|p| name.strip_prefix(p))
            .unwrap_or(name);
        self.columns
            .iter()
            .position(|c| c == name)
            .or_else(|| self.columns.iter().position(|c| c == bare))
            .with_context(|| format!("no thermo column `{name}` in {:?}", self.columns))
    }
    /// All values of a column.
    pub fn series(&self, name: &str) -> Result<Vec<f64>> {
        let i = self.col(name)?;
        Ok(self.rows.iter().map(|r| r[i]).collect())
    }
    /// Mean of a column over the rows from fraction `from` (0..1) of the block to its end.
    pub fn tail_mean(&self, name: &str, from: f64) -> Result<f64> {
        let s = self.series(name)?;
        let start = ((s.len() as f64) * from).floor() as usize;
        let t = &s[start.min(s.len().saturating_sub(1))..];
        Ok(t.iter().sum::<f64>() / t.len() as f64)
    }
}

/// Every thermo block of a log text, in order.
pub fn parse_blocks(text: &str) -> Vec<Thermo> {
    let mut blocks: Vec<Thermo> = Vec::new();
    let mut open = false;
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        if w.first() == Some(&"Step") {
            blocks.push(Thermo {
                columns: w.iter().map(|s| s.to_string()).collect(),
                rows: Vec::new(),
            });
            open = true;
            continue;
        }
        if w.first() == Some(&"Loop") {
            open = false;
            continue;
        }
        if !open {
            continue;
        }
        let Some(b) = blocks.last_mut() else { continue };
        if w.len() != b.columns.len() {
            continue;
        }
        let row: Result<Vec<f64>, _> = w.iter().map(|s| s.parse::<f64>()).collect();
        if let Ok(r) = row {
            b.rows.push(r);
        }
    }
    blocks
}

/// The last thermo block of the log file `path` (error naming the file when there is none).
pub fn last_block(path: &Path) -> Result<Thermo> {
    let text = std::fs::read_to_string(path).with_context(|| path.display().to_string())?;
    match parse_blocks(&text)
        .into_iter()
        .rev()
        .find(|b| !b.rows.is_empty())
    {
        Some(b) => Ok(b),
        None => bail!("{}: no thermo rows", path.display()),
    }
}

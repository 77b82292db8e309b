//! `log.lammps` (and `log.liggghts`): thermo sections, the time step, the version banner and
//! `ERROR:` lines.
//!
//! A thermo section starts at a header line whose first word is `Step` and runs over the lines
//! that hold one number per column; `WARNING:` lines inside it are skipped; it ends at
//! `Loop time of` or at any other line.

use super::text::{parse_f64, Lines};
use super::{DumpError, Partial};

/// One thermo section (one `run`).
#[derive(Debug, Clone, PartialEq)]
pub struct ThermoSection {
    /// Column names as printed (`Step`, `Time`, `c_Om`...).
    pub columns: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
    /// Whether the section ended with `Loop time of` (the run completed).
    pub complete: bool,
}

impl ThermoSection {
    /// The values of one column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }
}

/// What a log says.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LogInfo {
    /// The banner, e.g. `LAMMPS (29 Sep 2021 - Update 2)`.
    pub version: Option<String>,
    /// The last `timestep` command's value [time units of the run].
    pub timestep: Option<f64>,
    pub sections: Vec<ThermoSection>,
    /// `ERROR:` lines (1-based line number, text).
    pub errors: Vec<(usize, String)>,
    /// `WARNING:` lines (1-based line number, text).
    pub warnings: Vec<(usize, String)>,
    /// The `Last command:` line that LAMMPS prints after an error.
    pub last_command: Option<String>,
    /// An unterminated last line (a log still being written or cut).
    pub truncated_at: Option<DumpError>,
}

fn words(s: &str) -> Vec<&str> {
    s.split_whitespace().collect()
}

/// Parse a log held in memory. Never fails: an unterminated last line is reported in
/// `truncated_at` and skipped.
pub fn read_log(bytes: &[u8]) -> LogInfo {
    let mut info = LogInfo::default();
    let mut lines = Lines::new(bytes);
    let mut current: Option<ThermoSection> = None;
    let mut lineno = 0;
    loop {
        let (raw, _) = match lines.next_line() {
            Ok(l) => l,
            Err(off) => {
                if off < bytes.len() {
                    let mut p = Partial::default();
                    p.fail(
                        off,
                        "unterminated last line (the log is cut or still being written)",
                    );
                    info.truncated_at = p.error.map(|mut e| {
                        e.snapshot = info.sections.len();
                        e
                    });
                }
                break;
            }
        };
        lineno += 1;
        let line = String::from_utf8_lossy(raw);
        let t = line.trim();
        if let Some(sec) = &mut current {
            let w = words(t);
            if w.len() == sec.columns.len() {
                let vals: Option<Vec<f64>> = w.iter().map(|x| parse_f64(x.as_bytes())).collect();
                if let Some(v) = vals {
                    sec.rows.push(v);
                    continue;
                }
            }
            if t.starts_with("WARNING") {
                info.warnings.push((lineno, t.to_string()));
                continue;
            }
            let mut sec = current.take().unwrap_or_else(|| unreachable!());
            sec.complete = t.starts_with("Loop time of");
            info.sections.push(sec);
        }
        if t.starts_with("ERROR") {
            info.errors.push((lineno, t.to_string()));
        } else if t.starts_with("WARNING") {
            info.warnings.push((lineno, t.to_string()));
        } else if let Some(c) = t.strip_prefix("Last command:") {
            info.last_command = Some(c.trim().to_string());
        } else if info.version.is_none()
            && (t.starts_with("LAMMPS (") || t.starts_with("LIGGGHTS ("))
        {
            info.version = Some(t.to_string());
        } else if let ["timestep", v, ..] = words(t).as_slice() {
            if let Some(v) = parse_f64(v.as_bytes()) {
                info.timestep = Some(v);
            }
        } else if words(t).first() == Some(&"Step") {
            current = Some(ThermoSection {
                columns: words(t).into_iter().map(String::from).collect(),
                rows: vec![],
                complete: false,
            });
        }
    }
    if let Some(sec) = current.take() {
        info.sections.push(sec);
    }
    info
}

//! `fix ave/time` output files in scalar mode:
//!
//! ```text
//! # Time-averaged data for fix omf
//! # TimeStep c_Om v_OmI v_Omb v_zw
//! 100 1.2e-3 ...
//! ```
//!
//! The last comment line before the first row names the columns (the first is `TimeStep`).

use super::text::{parse_f64, Lines};
use super::Partial;

/// The rows of a fix ave/time file; `error` says where reading stopped on a damaged file
/// (every complete row before it is kept; its `snapshot` field is the row index).
#[derive(Debug, Clone, Default)]
pub struct AveTime {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    pub error: Option<super::DumpError>,
}

impl AveTime {
    /// The values of one column.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }
}

/// Parse a fix ave/time file held in memory.
pub fn read_ave_time(bytes: &[u8]) -> AveTime {
    let mut out = AveTime::default();
    let mut lines = Lines::new(bytes);
    let fail = |out: &mut AveTime, off: usize, msg: String| {
        let mut p = Partial::default();
        p.fail(off, msg);
        out.error = p.error.map(|mut e| {
            e.snapshot = out.rows.len();
            e.last_timestep = out.rows.last().and_then(|r| r.first()).map(|&s| s as u64);
            e
        });
    };
    loop {
        let (raw, off) = match lines.next_line() {
            Ok(l) => l,
            Err(off) => {
                if off < bytes.len() {
                    fail(
                        &mut out,
                        off,
                        "unterminated last line (the file is cut)".into(),
                    );
                }
                break;
            }
        };
        let line = String::from_utf8_lossy(raw);
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(c) = t.strip_prefix('#') {
            if out.rows.is_empty() {
                out.columns = c.split_whitespace().map(String::from).collect();
            }
            continue;
        }
        let vals: Option<Vec<f64>> = t
            .split_whitespace()
            .map(|x| parse_f64(x.as_bytes()))
            .collect();
        match vals {
            Some(v) if !out.columns.is_empty() && v.len() == out.columns.len() => out.rows.push(v),
            Some(v) if out.columns.is_empty() => {
                fail(
                    &mut out,
                    off,
                    format!("a row of {} values before the column header", v.len()),
                );
                break;
            }
            Some(v) => {
                let msg = format!(
                    "row has {} values, the header names {}",
                    v.len(),
                    out.columns.len()
                );
                fail(&mut out, off, msg);
                break;
            }
            None => {
                fail(
                    &mut out,
                    off,
                    format!(
                        "not a row of numbers: {:?}",
                        t.chars().take(40).collect::<String>()
                    ),
                );
                break;
            }
        }
    }
    out
}

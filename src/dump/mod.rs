//! Readers for what LAMMPS and LIGGGHTS write: per-atom dumps (text, gzip-compressed text and
//! binary), the thermo sections of `log.lammps` and `fix ave/time` files.
//!
//! Every reader works on bytes and never panics: on a truncated or corrupt file it keeps every
//! complete snapshot (or row) read before the damage and reports the byte offset and the
//! snapshot where reading stopped ([`DumpError`]). No physics here: `series` turns snapshots
//! into Omega(t).

mod avetime;
mod binary;
mod log;
mod stream;
mod text;

pub use avetime::{read_ave_time, AveTime};
pub use binary::read_binary;
pub use log::{read_log, LogInfo, ThermoSection};
pub use stream::{open, Snapshots};
pub use text::read_text;

use std::fmt;
use std::io::Read;
use std::path::{Path, PathBuf};

/// One snapshot of a per-atom dump: a header and a table of `natoms` rows by `columns.len()`.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// MD step of the snapshot.
    pub timestep: u64,
    /// Simulated time when the dump carries it (`dump_modify time yes`).
    pub time: Option<f64>,
    /// Box bounds [[xlo, xhi], [ylo, yhi], [zlo, zhi]] (bounding box for triclinic boxes).
    pub bounds: [[f64; 2]; 3],
    /// Column names (from the header, or given for old binary dumps).
    pub columns: Vec<String>,
    /// Row-major values: atom `i`, column `j` at `i * columns.len() + j`.
    pub data: Vec<f64>,
}

impl Snapshot {
    /// Number of atoms (rows).
    pub fn natoms(&self) -> usize {
        if self.columns.is_empty() {
            0
        } else {
            self.data.len() / self.columns.len()
        }
    }

    /// Sort the rows by the `id` column (dumps list atoms in any order unless
    /// `dump_modify sort id`); does nothing without an `id` column.
    pub fn sort_by_id(&mut self) {
        let (Some(j), nc) = (self.column_index("id"), self.columns.len()) else {
            return;
        };
        let mut rows: Vec<&[f64]> = self.data.chunks_exact(nc).collect();
        rows.sort_by(|a, b| a[j].total_cmp(&b[j]));
        self.data = rows.concat();
    }

    /// Index of a column by name.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The values of a column, one per atom, in file order.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.column_index(name)?;
        let nc = self.columns.len();
        Some(self.data.chunks_exact(nc).map(|row| row[j]).collect())
    }

    /// Unwrapped or plain Cartesian coordinate `axis` (0 = x) of every atom: the first of
    /// `x`, `xu`, or the scaled `xs`/`xsu` converted with the box bounds.
    pub fn coordinate(&self, axis: usize) -> Option<Vec<f64>> {
        let a = ["x", "y", "z"][axis.min(2)];
        for name in [a.to_string(), format!("{a}u")] {
            if let Some(v) = self.column(&name) {
                return Some(v);
            }
        }
        let [lo, hi] = self.bounds[axis.min(2)];
        for name in [format!("{a}s"), format!("{a}su")] {
            if let Some(v) = self.column(&name) {
                return Some(v.into_iter().map(|s| lo + s * (hi - lo)).collect());
            }
        }
        None
    }
}

/// Where and why reading a file stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpError {
    /// The file, when reading from one.
    pub file: Option<PathBuf>,
    /// Byte offset (in the decompressed stream for .gz files) where the damage was found.
    pub offset: u64,
    /// Zero-based index of the snapshot (or section/row) being read.
    pub snapshot: usize,
    /// Timestep of the last complete snapshot, when there is one.
    pub last_timestep: Option<u64>,
    pub message: String,
}

impl fmt::Display for DumpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(p) = &self.file {
            write!(f, "{}: ", p.display())?;
        }
        write!(
            f,
            "byte {}, snapshot {}: {}",
            self.offset, self.snapshot, self.message
        )?;
        match self.last_timestep {
            Some(t) => write!(
                f,
                " ({} complete snapshot(s) kept, the last at step {t})",
                self.snapshot
            ),
            None => write!(f, " (no complete snapshot before it)"),
        }
    }
}

impl std::error::Error for DumpError {}

/// The outcome of reading a dump: every complete snapshot, and the error that stopped reading
/// (none when the whole input was read).
#[derive(Debug, Clone, Default)]
pub struct Partial {
    pub snapshots: Vec<Snapshot>,
    pub error: Option<DumpError>,
}

impl Partial {
    /// The snapshots, or the error when there was one.
    pub fn into_result(self) -> Result<Vec<Snapshot>, DumpError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.snapshots),
        }
    }

    pub(crate) fn fail(&mut self, offset: usize, message: impl Into<String>) {
        self.error = Some(DumpError {
            file: None,
            offset: offset as u64,
            snapshot: self.snapshots.len(),
            last_timestep: self.snapshots.last().map(|s| s.timestep),
            message: message.into(),
        });
    }
}

/// Kind of a dump file, from its first bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Text,
    Gzip,
    Binary,
}

/// Guess the format from the first bytes: gzip magic, `ITEM:` text, or else binary.
pub fn detect(bytes: &[u8]) -> Format {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        Format::Gzip
    } else if bytes.trim_ascii_start().starts_with(b"ITEM:") {
        Format::Text
    } else {
        Format::Binary
    }
}

/// Read a dump of any format from bytes. `columns` names the columns of old-style binary dumps
/// (LIGGGHTS 3.8, LAMMPS before 2019) that carry none; it is ignored otherwise.
pub fn read_bytes(bytes: &[u8], columns: Option<&[String]>) -> Partial {
    match detect(bytes) {
        Format::Text => read_text(bytes),
        Format::Binary => read_binary(bytes, columns),
        Format::Gzip => {
            let mut out = Vec::new();
            let mut dec = flate2::read::MultiGzDecoder::new(bytes);
            let gz_err = dec.read_to_end(&mut out).err();
            let mut p = if detect(&out) == Format::Binary && !out.is_empty() {
                read_binary(&out, columns)
            } else {
                read_text(&out)
            };
            if let (None, Some(e)) = (&p.error, gz_err) {
                // the complete snapshots before the damaged gzip stream are kept
                let end = out.len();
                p.fail(end, format!("corrupt or truncated gzip stream: {e}"));
            }
            p
        }
    }
}

/// Read a dump file of any format; errors carry the file name. Reads through [`open`] (one
/// buffer of about a snapshot, no copy of the whole file). An unreadable file gives a `Partial`
/// with no snapshots and the I/O error.
pub fn read_file(path: &Path, columns: Option<&[String]>) -> Partial {
    let mut p = Partial::default();
    match open(path, columns.map(|c| c.to_vec())) {
        Ok(it) => {
            for r in it {
                match r {
                    Ok(s) => p.snapshots.push(s),
                    Err(e) => p.error = Some(e),
                }
            }
        }
        Err(e) => p.error = Some(e),
    }
    p
}

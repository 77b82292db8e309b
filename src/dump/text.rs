//! LAMMPS/LIGGGHTS text dumps (`dump custom`, `dump atom`): `ITEM:` headers, then one line
//! per atom. Optional `ITEM: UNITS` and `ITEM: TIME` sections are read; trailing spaces
//! (LIGGGHTS) are accepted. Every line must end with a newline, so a file cut inside a number
//! is detected rather than read as a shorter number.

use super::{Partial, Snapshot};

/// A line cursor over bytes that tracks offsets.
pub(crate) struct Lines<'a> {
    pub bytes: &'a [u8],
    pub pos: usize,
}

impl<'a> Lines<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    /// The next newline-terminated line (without the newline and a trailing `\r`), its start
    /// offset, or `Err(offset)` at the end of input / an unterminated last line.
    pub fn next_line(&mut self) -> Result<(&'a [u8], usize), usize> {
        let start = self.pos;
        if start >= self.bytes.len() {
            return Err(start);
        }
        match self.bytes[start..].iter().position(|&b| b == b'\n') {
            Some(n) => {
                self.pos = start + n + 1;
                let mut line = &self.bytes[start..start + n];
                if let [rest @ .., b'\r'] = line {
                    line = rest;
                }
                Ok((line, start))
            }
            None => Err(start),
        }
    }

    pub fn at_end(&self) -> bool {
        self.bytes[self.pos.min(self.bytes.len())..]
            .iter()
            .all(|b| b.is_ascii_whitespace())
    }
}

/// Parse one number token (ASCII) as f64; `nan`, `-nan`, `inf` as LAMMPS prints them.
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    let s = std::str::from_utf8(tok).ok()?;
    match s.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) if s.eq_ignore_ascii_case("-nan") => Some(f64::NAN),
        Err(_) => None,
    }
}

fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(&tok[..tok.len().min(40)]).into_owned();
    format!("{s:?}")
}

fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
}

fn item(line: &[u8]) -> Option<&[u8]> {
    line.trim_ascii()
        .strip_prefix(b"ITEM:")
        .map(|r| r.trim_ascii())
}

type Fail = (usize, String);

fn expect_line<'a>(lines: &mut Lines<'a>, what: &str) -> Result<(&'a [u8], usize), Fail> {
    lines
        .next_line()
        .map_err(|off| (off, format!("file ends before {what}")))
}

fn one_number<T: std::str::FromStr>(lines: &mut Lines, what: &str) -> Result<T, Fail> {
    let (line, off) = expect_line(lines, what)?;
    let t = line.trim_ascii();
    std::str::from_utf8(t)
        .ok()
        .and_then(|s| s.parse::<T>().ok())
        .ok_or_else(|| (off, format!("{what}: cannot read {}", show(t))))
}

/// Parse `nrows` rows of `ncols` numbers each into `out`.
fn rows(lines: &mut Lines, nrows: usize, ncols: usize, out: &mut Vec<f64>) -> Result<(), Fail> {
    for r in 0..nrows {
        let (line, off) = lines.next_line().map_err(|o| {
            (
                o,
                format!("file ends in the atom rows ({r} of {nrows} complete)"),
            )
        })?;
        let before = out.len();
        for tok in words(line) {
            if out.len() - before == ncols {
                return Err((off, format!("atom row {r} has more than {ncols} values")));
            }
            match parse_f64(tok) {
                Some(v) => out.push(v),
                None => return Err((off, format!("atom row {r}: not a number: {}", show(tok)))),
            }
        }
        if out.len() - before != ncols {
            return Err((
                off,
                format!(
                    "atom row {r} has {} values, the header names {ncols}",
                    out.len() - before
                ),
            ));
        }
    }
    Ok(())
}

/// One snapshot starting at the cursor (which is at an `ITEM:` line).
fn snapshot(lines: &mut Lines) -> Result<Snapshot, Fail> {
    let mut time = None;
    let mut timestep = None;
    let mut natoms: Option<usize> = None;
    let mut bounds = [[0.0; 2]; 3];
    loop {
        let (line, off) = expect_line(lines, "an ITEM line")?;
        if line.trim_ascii().is_empty() {
            continue;
        }
        let Some(it) = item(line) else {
            return Err((off, format!("expected an ITEM: line, found {}", show(line))));
        };
        if it.starts_with(b"TIMESTEP") {
            if timestep.is_some() {
                return Err((off, "ITEM: TIMESTEP repeated before ITEM: ATOMS".into()));
            }
            timestep = Some(one_number::<u64>(lines, "the timestep")?);
        } else if it.starts_with(b"TIME") {
            time = Some(one_number::<f64>(lines, "the time")?);
        } else if it.starts_with(b"UNITS") {
            expect_line(lines, "the unit style")?;
        } else if it.starts_with(b"NUMBER OF ATOMS") {
            natoms = Some(one_number::<usize>(lines, "the number of atoms")?);
        } else if it.starts_with(b"BOX BOUNDS") {
            for b in &mut bounds {
                let (l, o) = expect_line(lines, "the box bounds")?;
                let v: Vec<Option<f64>> = words(l).map(parse_f64).collect();
                match v.as_slice() {
                    [Some(lo), Some(hi)] | [Some(lo), Some(hi), Some(_)] => *b = [*lo, *hi],
                    _ => return Err((o, format!("box bounds line: {}", show(l)))),
                }
            }
        } else if let Some(cols) = it.strip_prefix(b"ATOMS") {
            let columns: Vec<String> = words(cols)
                .map(|w| String::from_utf8_lossy(w).into_owned())
                .collect();
            let (Some(timestep), Some(n)) = (timestep, natoms) else {
                return Err((
                    off,
                    "ITEM: ATOMS before ITEM: TIMESTEP and ITEM: NUMBER OF ATOMS".into(),
                ));
            };
            if columns.is_empty() && n > 0 {
                return Err((off, "ITEM: ATOMS names no columns".into()));
            }
            // cap the reservation by what the rest of the input can hold (2 bytes per value)
            let cap = n
                .saturating_mul(columns.len())
                .min((lines.bytes.len() - lines.pos) / 2);
            let mut data = Vec::with_capacity(cap);
            rows(lines, n, columns.len(), &mut data)?;
            return Ok(Snapshot {
                timestep,
                time,
                bounds,
                columns,
                data,
            });
        } else {
            return Err((off, format!("unknown section {}", show(line))));
        }
    }
}

/// Read every snapshot of a text dump held in memory.
pub fn read_text(bytes: &[u8]) -> Partial {
    let mut p = Partial::default();
    let mut lines = Lines::new(bytes);
    while !lines.at_end() {
        match snapshot(&mut lines) {
            Ok(s) => p.snapshots.push(s),
            Err((off, msg)) => {
                p.fail(off, msg);
                break;
            }
        }
    }
    p
}

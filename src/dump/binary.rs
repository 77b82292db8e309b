//! LAMMPS binary dumps (`dump custom` to a `*.bin` file), native byte order.
//!
//! Two headers exist. Since 2020 (LAMMPS 2022 writes it) every snapshot starts with
//! `i64 -len`, the magic string (`DUMPCUSTOM`), `i32 endian = 1`, `i32 revision`, then the
//! classic header, then `i32 len + unit style`, `u8 time flag (+ f64 time)`,
//! `i32 len + column names`. The older header (LIGGGHTS 3.8.0, LAMMPS before 2020) is the
//! classic part alone and names no columns:
//!
//! ```text
//! i64 step, i64 natoms, i32 triclinic, i32 boundary[6], f64 xlo xhi ylo yhi zlo zhi (+ xy xz yz),
//! i32 size_one, [new header: units, time, columns], i32 nchunk, nchunk x (i32 n, f64[n])
//! ```

use super::{Partial, Snapshot};

struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
}

type Fail = (usize, String);

impl<'a> Cursor<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], Fail> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.b.len());
        match end {
            Some(e) => {
                let s = &self.b[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err((
                self.pos,
                format!(
                    "file ends in {what} ({n} bytes needed, {} left)",
                    self.b.len() - self.pos
                ),
            )),
        }
    }
    fn i64(&mut self, what: &str) -> Result<i64, Fail> {
        let s = self.take(8, what)?;
        Ok(i64::from_ne_bytes(
            s.try_into().map_err(|_| (self.pos, what.to_string()))?,
        ))
    }
    fn i32(&mut self, what: &str) -> Result<i32, Fail> {
        let s = self.take(4, what)?;
        Ok(i32::from_ne_bytes(
            s.try_into().map_err(|_| (self.pos, what.to_string()))?,
        ))
    }
    fn f64(&mut self, what: &str) -> Result<f64, Fail> {
        let s = self.take(8, what)?;
        Ok(f64::from_ne_bytes(
            s.try_into().map_err(|_| (self.pos, what.to_string()))?,
        ))
    }
    /// An i32 length followed by that many bytes of text.
    fn string(&mut self, what: &str) -> Result<String, Fail> {
        let at = self.pos;
        let n = self.i32(what)?;
        if !(0..=1 << 20).contains(&n) {
            return Err((at, format!("{what}: implausible length {n}")));
        }
        Ok(String::from_utf8_lossy(self.take(n as usize, what)?).into_owned())
    }
    fn left(&self) -> usize {
        self.b.len() - self.pos
    }
}

fn snapshot(c: &mut Cursor, given: Option<&[String]>) -> Result<Snapshot, Fail> {
    let start = c.pos;
    let first = c.i64("the snapshot header")?;
    let (new_header, timestep) = if first < 0 {
        let len = first.unsigned_abs();
        if len > 64 {
            return Err((
                start,
                format!("magic string length {len} is implausible: not a LAMMPS binary dump"),
            ));
        }
        let magic = c.take(len as usize, "the magic string")?;
        if !magic.iter().all(|b| b.is_ascii_alphanumeric()) {
            return Err((
                start + 8,
                "the magic string is not text: not a LAMMPS binary dump".into(),
            ));
        }
        let at = c.pos;
        let endian = c.i32("the endian flag")?;
        if endian != 1 {
            return Err((
                at,
                format!("endian flag {endian:#x}: written on a machine of the other byte order"),
            ));
        }
        let _revision = c.i32("the format revision")?;
        let at = c.pos;
        let step = c.i64("the timestep")?;
        (
            true,
            u64::try_from(step).map_err(|_| (at, format!("negative timestep {step}")))?,
        )
    } else {
        (false, first as u64)
    };
    let at = c.pos;
    let natoms = c.i64("the number of atoms")?;
    let natoms =
        usize::try_from(natoms).map_err(|_| (at, format!("negative number of atoms {natoms}")))?;
    let at = c.pos;
    let triclinic = c.i32("the triclinic flag")?;
    if triclinic != 0 && triclinic != 1 {
        return Err((
            at,
            format!("triclinic flag {triclinic}: not a LAMMPS binary dump"),
        ));
    }
    for _ in 0..6 {
        c.i32("the boundary flags")?;
    }
    let mut bounds = [[0.0; 2]; 3];
    for b in &mut bounds {
        *b = [c.f64("the box bounds")?, c.f64("the box bounds")?];
    }
    if triclinic == 1 {
        for _ in 0..3 {
            c.f64("the tilt factors")?;
        }
    }
    let at = c.pos;
    let size_one = c.i32("the number of columns")?;
    if !(1..=4096).contains(&size_one) {
        return Err((at, format!("{size_one} columns per atom is implausible")));
    }
    let ncols = size_one as usize;
    let (mut time, mut columns) = (None, None);
    if new_header {
        c.string("the unit style")?;
        if c.take(1, "the time flag")?[0] != 0 {
            time = Some(c.f64("the time")?);
        }
        let at = c.pos;
        let names: Vec<String> = c
            .string("the column names")?
            .split_whitespace()
            .map(String::from)
            .collect();
        if !names.is_empty() {
            if names.len() != ncols {
                return Err((
                    at,
                    format!("{} column names for {ncols} columns", names.len()),
                ));
            }
            columns = Some(names);
        }
    }
    let columns = match (columns, given) {
        (Some(c), _) => c,
        (None, Some(g)) if g.len() == ncols => g.to_vec(),
        (None, Some(g)) => {
            return Err((
                start,
                format!(
                    "{} column names given for a dump with {ncols} columns",
                    g.len()
                ),
            ));
        }
        (None, None) => (1..=ncols).map(|i| format!("c{i}")).collect(),
    };
    let total = natoms
        .checked_mul(ncols)
        .filter(|t| t.checked_mul(8).is_some_and(|b| b <= c.left()));
    let Some(total) = total else {
        return Err((
            c.pos,
            format!("file ends before the {natoms} x {ncols} values of the snapshot"),
        ));
    };
    let at = c.pos;
    let nchunk = c.i32("the chunk count")?;
    if nchunk < 0 {
        return Err((at, format!("negative chunk count {nchunk}")));
    }
    let mut data = Vec::with_capacity(total);
    for k in 0..nchunk {
        let at = c.pos;
        let n = c.i32("a chunk length")?;
        let n = usize::try_from(n).map_err(|_| (at, format!("chunk {k}: negative length {n}")))?;
        if data.len() + n > total {
            return Err((
                at,
                format!("chunk {k}: {n} values overrun the {total} of the snapshot"),
            ));
        }
        let raw = c.take(n * 8, "the atom values")?;
        // a plain indexed loop into spare capacity: the compiler turns it into a copy
        let start = data.len();
        data.resize(start + n, 0.0);
        for (d, b) in data[start..].iter_mut().zip(raw.chunks_exact(8)) {
            let mut w = [0u8; 8];
            w.copy_from_slice(b);
            *d = f64::from_ne_bytes(w);
        }
    }
    if data.len() != total {
        return Err((
            c.pos,
            format!(
                "the chunks hold {} values, the header announces {total}",
                data.len()
            ),
        ));
    }
    Ok(Snapshot {
        timestep,
        time,
        bounds,
        columns,
        data,
    })
}

/// Read every snapshot of a binary dump held in memory. `columns` names the columns when the
/// header does not (old format); without it they are called `c1`, `c2`, ...
pub fn read_binary(bytes: &[u8], columns: Option<&[String]>) -> Partial {
    let mut p = Partial::default();
    let mut c = Cursor { b: bytes, pos: 0 };
    while c.left() > 0 {
        match snapshot(&mut c, columns) {
            Ok(s) => p.snapshots.push(s),
            Err((off, msg)) => {
                p.fail(off, msg);
                break;
            }
        }
    }
    p
}

/// Parse one snapshot at the start of `bytes`: the snapshot and the bytes it used, `Ok(None)`
/// on empty input, or the offset and reason of the failure.
pub(crate) fn parse_one(
    bytes: &[u8],
    columns: Option<&[String]>,
) -> Result<Option<(Snapshot, usize)>, (usize, String)> {
    if bytes.is_empty() {
        return Ok(None);
    }
    let mut c = Cursor { b: bytes, pos: 0 };
    let s = snapshot(&mut c, columns)?;
    Ok(Some((s, c.pos)))
}

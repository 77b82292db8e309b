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
/// Decimal tokens of at most 19 significant digits whose value is m 10^k with m < 2^53 and
/// |k| <= 22 take Clinger's exact fast path (one correctly rounded multiplication or division
/// of exact doubles, so the result is the same as `str::parse`); anything else goes to
/// `str::parse`.
#[inline]
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    fast_f64(tok).or_else(|| slow_f64(tok))
}

#[cold]
fn slow_f64(tok: &[u8]) -> Option<f64> {
    let s = std::str::from_utf8(tok).ok()?;
    match s.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) if s.eq_ignore_ascii_case("-nan") => Some(f64::NAN),
        Err(_) => None,
    }
}

const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Whether the 8 bytes of `v` (little-endian) are all ASCII digits.
#[inline]
fn is_8digits(v: u64) -> bool {
    let a = v.wrapping_add(0x4646_4646_4646_4646);
    let b = v.wrapping_sub(0x3030_3030_3030_3030);
    (a | b) & 0x8080_8080_8080_8080 == 0
}

/// The value of 8 ASCII digits (first digit in the lowest byte).
#[inline]
fn parse_8digits(mut v: u64) -> u64 {
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 0x000F_4240_0000_0064;
    const MUL2: u64 = 0x0000_2710_0000_0001;
    v = v.wrapping_sub(0x3030_3030_3030_3030);
    v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let v1 = (v & MASK).wrapping_mul(MUL1);
    let v2 = ((v >> 16) & MASK).wrapping_mul(MUL2);
    ((v1.wrapping_add(v2) >> 32) as u32) as u64
}

#[inline]
fn fast_f64(tok: &[u8]) -> Option<f64> {
    let mut i = 0;
    let n = tok.len();
    let neg = match tok.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut m: u64 = 0;
    let mut exp: i32 = 0;
    let int_start = i;
    while i < n {
        let d = tok[i].wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        m = m.wrapping_mul(10).wrapping_add(d as u64);
        i += 1;
    }
    let mut digits = i - int_start;
    if i < n && tok[i] == b'.' {
        i += 1;
        let frac_start = i;
        // eight digits at a time (SWAR, as in core's dec2flt)
        while i + 8 <= n {
            let mut w = [0u8; 8];
            w.copy_from_slice(&tok[i..i + 8]);
            let v = u64::from_le_bytes(w);
            if !is_8digits(v) {
                break;
            }
            m = m.wrapping_mul(100_000_000).wrapping_add(parse_8digits(v));
            i += 8;
        }
        while i < n {
            let d = tok[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            m = m.wrapping_mul(10).wrapping_add(d as u64);
            i += 1;
        }
        exp = -((i - frac_start) as i32);
        digits += i - frac_start;
    }
    // at most 19 digits: m < 10^19 did not overflow
    if digits == 0 || digits > 19 {
        return None;
    }
    if i < n && (tok[i] == b'e' || tok[i] == b'E') {
        i += 1;
        let eneg = match tok.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut e: i32 = 0;
        while i < n && tok[i].is_ascii_digit() && i - start < 6 {
            e = e * 10 + (tok[i] - b'0') as i32;
            i += 1;
        }
        if i == start {
            return None;
        }
        exp += if eneg { -e } else { e };
    }
    if i != n || m >= 1 << 53 {
        return None;
    }
    let v = m as f64;
    let v = if exp == 0 {
        v
    } else if (1..=22).contains(&exp) {
        v * POW10[exp as usize]
    } else if (-22..0).contains(&exp) {
        v / POW10[(-exp) as usize]
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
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

/// Parse `nrows` rows of `ncols` numbers each into `out`: one pass over the bytes, tokens
/// split at spaces and tabs, each row ended by a newline.
fn rows(lines: &mut Lines, nrows: usize, ncols: usize, out: &mut Vec<f64>) -> Result<(), Fail> {
    let b = lines.bytes;
    let mut i = lines.pos;
    for r in 0..nrows {
        let off = i;
        let mut k = 0;
        loop {
            while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\r') {
                i += 1;
            }
            if i >= b.len() {
                return Err((
                    off,
                    format!("file ends in the atom rows ({r} of {nrows} complete)"),
                ));
            }
            if b[i] == b'\n' {
                i += 1;
                break;
            }
            let start = i;
            while i < b.len() && !matches!(b[i], b' ' | b'\t' | b'\r' | b'\n') {
                i += 1;
            }
            if i >= b.len() {
                return Err((
                    off,
                    format!("file ends in the atom rows ({r} of {nrows} complete)"),
                ));
            }
            let tok = &b[start..i];
            if k == ncols {
                return Err((off, format!("atom row {r} has more than {ncols} values")));
            }
            match parse_f64(tok) {
                Some(v) => out.push(v),
                None => return Err((off, format!("atom row {r}: not a number: {}", show(tok)))),
            }
            k += 1;
        }
        if k != ncols {
            return Err((
                off,
                format!("atom row {r} has {k} values, the header names {ncols}"),
            ));
        }
    }
    lines.pos = i;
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

/// Parse one snapshot at the start of `bytes`: the snapshot and the bytes it used, `Ok(None)`
/// when only whitespace is left, or the offset and reason of the failure.
pub(crate) fn parse_one(bytes: &[u8]) -> Result<Option<(Snapshot, usize)>, (usize, String)> {
    let mut lines = Lines::new(bytes);
    if lines.at_end() {
        return Ok(None);
    }
    let s = snapshot(&mut lines)?;
    Ok(Some((s, lines.pos)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_path_equals_std_parse() {
        let toks = [
            "0",
            "-0",
            "1",
            "+2.5",
            "0.1",
            "-0.25",
            "1.5e-7",
            "3.141592654e+00",
            "6.02214076E23",
            "9.999999999e-300",
            "1e22",
            "1e23",
            "12345678901234567890",
            "0.000000000123456789",
            ".5",
            "5.",
            "-1.0000000000000002",
            "4.9e-324",
            "1.7976931348623157e308",
        ];
        for t in toks {
            let want: f64 = t.parse().unwrap();
            let got = parse_f64(t.as_bytes()).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "{t}");
        }
        for bad in [
            "", ".", "-", "e5", "1e", "1.2.3", "1e+", "0x10", "1,5", "--1",
        ] {
            assert_eq!(
                parse_f64(bad.as_bytes()).map(|v| v.to_bits()),
                bad.parse::<f64>().ok().map(|v| v.to_bits()),
                "{bad:?}"
            );
        }
        assert!(parse_f64(b"-nan").unwrap().is_nan() && parse_f64(b"inf").unwrap().is_infinite());
        // random decimal strings as %.10g writes them
        let mut x = 0.123456789f64;
        for _ in 0..20000 {
            x = (x * 7919.0 + 0.5).fract();
            for v in [x, -x * 1e-5, x * 1e7, x * 1e-200] {
                for t in [format!("{v:.9e}"), format!("{v}"), format!("{v:.4}")] {
                    let want: f64 = t.parse().unwrap();
                    assert_eq!(
                        parse_f64(t.as_bytes()).unwrap().to_bits(),
                        want.to_bits(),
                        "{t}"
                    );
                }
            }
        }
    }
}

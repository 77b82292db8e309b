//! LAMMPS text dumps (`dump custom ... id type radius x y z vx vy vz` with
//! `dump_modify format float %.10g sort id`), so the dump readers and tools made for LAMMPS
//! read native output unchanged. Positions are written in the lab frame when the walls move.

use super::state::State;
use std::io::Write;

/// Format like C's `%.10g`.
pub fn g10(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let exp = v.abs().log10().floor() as i32;
    if (-5..10).contains(&exp) {
        let decimals = (9 - exp).max(0) as usize;
        let s = format!("{v:.decimals$}");
        let s = if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        };
        // rounding may have carried into a new digit (e.g. 9.9999999999 -> 10.00000000)
        s
    } else {
        let s = format!("{v:.9e}");
        let (m, e) = s.split_once('e').expect("exponent");
        let m = if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.')
        } else {
            m
        };
        let e: i32 = e.parse().expect("exponent");
        format!("{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
    }
}

/// Write one snapshot (sorted by id) with box bounds `bounds` = [[lo, hi]; 3].
pub fn write_snapshot<W: Write>(
    out: &mut W,
    step: u64,
    s: &State,
    bounds: [[f64; 2]; 3],
) -> std::io::Result<()> {
    writeln!(
        out,
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}",
        s.len()
    )?;
    writeln!(out, "ITEM: BOX BOUNDS ff ff ff")?;
    for b in bounds {
        writeln!(out, "{} {}", g10(b[0]), g10(b[1]))?;
    }
    writeln!(out, "ITEM: ATOMS id type radius x y z vx vy vz")?;
    let mut order: Vec<usize> = (0..s.len()).collect();
    order.sort_unstable_by_key(|&i| s.id[i]);
    for i in order {
        let (x, v) = (s.x[i], s.v[i]);
        writeln!(
            out,
            "{} 1 {} {} {} {} {} {} {}",
            s.id[i],
            g10(s.radius[i]),
            g10(x[0]),
            g10(x[1]),
            g10(x[2]),
            g10(v[0]),
            g10(v[1]),
            g10(v[2])
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::g10;

    #[test]
    fn matches_c_percent_10g() {
        assert_eq!(g10(0.002), "0.002");
        assert_eq!(g10(-0.020083515102528877), "-0.0200835151");
        assert_eq!(g10(1.5e-7), "1.5e-07");
        assert_eq!(g10(123456.789), "123456.789");
        assert_eq!(g10(1e12), "1e+12");
        assert_eq!(g10(3.0), "3");
    }
}

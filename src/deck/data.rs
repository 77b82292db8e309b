//! LAMMPS `atom_style sphere` data files: the initial states the decks read (`read_data`, the
//! `initial_state` option of both engines' decks) and the beds of `shaker bench dem`. Numbers
//! are printed in shortest round-trip form, so a state written and read back, by shaker or by
//! LAMMPS, is the same bit for bit.

use crate::dem::State;
use anyhow::{bail, Context};
use std::fmt::Write as _;
use std::path::Path;

/// Write an `atom_style sphere` data file (type 1 grains, 2 atom types as the decks declare,
/// box `lo`..`hi`), atoms sorted by id, numbers in shortest round-trip form; to a temporary
/// name, then renamed (`store::write_atomic`). All grains must have the density `density`.
pub fn write_lammps_data(
    path: &Path,
    s: &State,
    density: f64,
    lo: [f64; 3],
    hi: [f64; 3],
) -> anyhow::Result<()> {
    let t = lammps_data(s, density, lo, hi);
    crate::store::write_atomic(path, t.as_bytes())
        .with_context(|| format!("writing {}", path.display()))
}

/// The text of [`write_lammps_data`]'s file.
pub fn lammps_data(s: &State, density: f64, lo: [f64; 3], hi: [f64; 3]) -> String {
    lammps_data_titled(s, density, lo, hi, "bench bed")
}

/// [`lammps_data`] with `title` in its first line (a comment to LAMMPS; the validation's
/// initial states keep the bench's title, which `--resume` compares byte for byte).
pub fn lammps_data_titled(
    s: &State,
    density: f64,
    lo: [f64; 3],
    hi: [f64; 3],
    title: &str,
) -> String {
    let mut order: Vec<usize> = (0..s.len()).collect();
    order.sort_unstable_by_key(|&i| s.id[i]);
    let mut t = String::with_capacity(s.len() * 200);
    let _ = writeln!(
        t,
        "LAMMPS data file written by shaker {} ({title})\n\n{} atoms\n2 atom types\n",
        env!("CARGO_PKG_VERSION"),
        s.len()
    );
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(t, "{:e} {:e} {ax}lo {ax}hi", lo[k], hi[k]);
    }
    t.push_str("\nAtoms # sphere\n\n");
    for &i in &order {
        let x = s.x[i];
        let _ = writeln!(
            t,
            "{} 1 {:e} {:e} {:e} {:e} {:e}",
            s.id[i],
            2.0 * s.radius[i],
            density,
            x[0],
            x[1],
            x[2]
        );
    }
    t.push_str("\nVelocities\n\n");
    for &i in &order {
        let (v, w) = (s.v[i], s.omega[i]);
        let _ = writeln!(
            t,
            "{} {:e} {:e} {:e} {:e} {:e} {:e}",
            s.id[i], v[0], v[1], v[2], w[0], w[1], w[2]
        );
    }
    t
}

/// Read the Atoms (id type diameter density x y z) and Velocities (id vx vy vz wx wy wz)
/// sections of a LAMMPS `atom_style sphere` data file, keeping type-1 atoms, sorted by id.
/// Errors name the file and line.
pub fn read_lammps_data(path: &Path) -> anyhow::Result<State> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut atoms = std::collections::BTreeMap::new();
    let mut vels = std::collections::BTreeMap::new();
    let mut section = "";
    for (ln, line) in text.lines().enumerate().skip(1) {
        let t = line.split('#').next().unwrap_or("").trim();
        if t.is_empty() {
            continue;
        }
        if t.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            section = if t.starts_with("Atoms") {
                "atoms"
            } else if t.starts_with("Velocities") {
                "vel"
            } else {
                "other"
            };
            continue;
        }
        if section != "atoms" && section != "vel" {
            continue;
        }
        let f: Vec<f64> = t
            .split_whitespace()
            .map(|s| s.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| anyhow::anyhow!("{}:{}: {e}", path.display(), ln + 1))?;
        match section {
            "atoms" if f.len() >= 7 && f[1] == 1.0 => {
                atoms.insert(f[0] as u64, [f[2], f[3], f[4], f[5], f[6]]);
            }
            "atoms" if f.len() >= 7 => {}
            "vel" if f.len() >= 7 => {
                vels.insert(f[0] as u64, [f[1], f[2], f[3], f[4], f[5], f[6]]);
            }
            _ => bail!(
                "{}:{}: too few columns for atom_style sphere",
                path.display(),
                ln + 1
            ),
        }
    }
    if atoms.is_empty() {
        bail!("{}: no type-1 atoms in an Atoms section", path.display());
    }
    let mut s = State::default();
    for (id, a) in &atoms {
        let v = vels.get(id).copied().unwrap_or([0.0; 6]);
        s.push(
            [a[2], a[3], a[4]],
            [v[0], v[1], v[2]],
            [v[3], v[4], v[5]],
            a[0] / 2.0,
            a[1],
        );
        let last = s.id.len() - 1;
        s.id[last] = *id;
    }
    Ok(s)
}

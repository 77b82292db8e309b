//! External series: a measured angular velocity from an HDF5 file in the project's layout
//! (`/series/<name>` with attr `dt`, h5py-written files included) or from a text/CSV table
//! (an encoder's angle, or an angular velocity), for `[[data]]` in a workflow and
//! `shaker series FILE.csv -o FILE.h5`.
//!
//! A table: one sample per line, fields separated by commas or white space, lines starting
//! with `#` and empty lines skipped. Columns are named by the caller or by a header line
//! (the first line that is not all numbers): `t` [s], and one of `angle` [rad] (unwrapped and
//! differentiated by central differences, [`super::blade_omega_from_angle`]) or `omega`
//! [rad/s]. Without a `t` column the step `dt` must be given; with one it must be uniform
//! (to 1e-6 of the step) and agree with a given `dt`. Errors name the file, line and column.

use super::blade_omega_from_angle;
use crate::store::{Series, SeriesMeta};
use anyhow::{bail, Context, Result};
use std::path::Path;

/// Relative tolerance on the uniformity of a time column.
const STEP_TOL: f64 = 1e-6;

/// Whether `path` names an HDF5 file (by its extension).
pub fn is_hdf5(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("h5" | "hdf5" | "he5")
    )
}

/// The series `name` of an external file: HDF5 `/series/<name>` as stored, or a table read
/// with [`read_table`] (its angular velocity, whatever `name` is).
pub fn read_external(
    path: &Path,
    name: &str,
    columns: Option<&[String]>,
    dt: Option<f64>,
) -> Result<Series> {
    if is_hdf5(path) {
        let s = crate::store::read_series(path, name)
            .with_context(|| format!("{}: reading /series/{name}", path.display()))?;
        return Ok(s);
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let (values, meta) = read_table(path, &text, columns, dt)?;
    Ok(Series {
        name: name.to_string(),
        values,
        meta,
    })
}

/// Which quantity a value column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Quantity {
    Angle,
    Omega,
}

/// Parse a table (`text`, from `path`, for messages) into the angular velocity and its meta.
pub fn read_table(
    path: &Path,
    text: &str,
    columns: Option<&[String]>,
    dt: Option<f64>,
) -> Result<(Vec<f64>, SeriesMeta)> {
    let file = path.display();
    let split = |line: &str| -> Vec<(usize, String)> {
        // (1-based column of the field's first character, field)
        let mut out = vec![];
        let sep = |c: char| {
            if line.contains(',') {
                c == ','
            } else {
                c.is_whitespace()
            }
        };
        let mut start = 0;
        for (i, c) in line
            .char_indices()
            .chain(std::iter::once((line.len(), ',')))
        {
            if i == line.len() || sep(c) {
                let f = &line[start..i];
                let lead = f.len() - f.trim_start().len();
                if !f.trim().is_empty() || line.contains(',') {
                    out.push((start + lead + 1, f.trim().to_string()));
                }
                start = i + c.len_utf8();
            }
        }
        out
    };
    let mut names: Option<Vec<String>> = columns.map(|c| c.to_vec());
    let mut cols: Vec<Vec<f64>> = vec![];
    let mut first_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = raw.trim_end();
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let fields = split(line);
        let numbers: Vec<Option<f64>> = fields.iter().map(|(_, f)| f.parse().ok()).collect();
        if names.is_none() {
            if numbers.iter().any(Option::is_none) {
                names = Some(fields.iter().map(|(_, f)| f.to_lowercase()).collect());
                continue;
            }
            bail!("{file}:{line_no}:1: no column names: give a header line (e.g. `t,angle`) or columns = [\"t\", \"angle\"]");
        }
        let n = names.as_ref().expect("set").len();
        if cols.is_empty() {
            cols = vec![vec![]; n];
            first_line = line_no;
        }
        if fields.len() != n {
            bail!(
                "{file}:{line_no}:1: {} fields, the columns are {} ({})",
                fields.len(),
                n,
                names.as_ref().expect("set").join(", ")
            );
        }
        for (j, ((col, f), v)) in fields.iter().zip(numbers).enumerate() {
            match v.filter(|v| v.is_finite()) {
                Some(v) => cols[j].push(v),
                None => bail!(
                    "{file}:{line_no}:{col}: column `{}`: `{f}` is not a finite number",
                    names.as_ref().expect("set")[j]
                ),
            }
        }
    }
    let names = names.unwrap_or_default();
    let find = |want: &[&str]| names.iter().position(|n| want.contains(&n.as_str()));
    let it = find(&["t", "time"]);
    let (iv, q) = match (find(&["angle", "theta"]), find(&["omega"])) {
        (Some(i), None) => (i, Quantity::Angle),
        (None, Some(i)) => (i, Quantity::Omega),
        _ => bail!(
            "{file}: the columns ({}) need exactly one of `angle` [rad] or `omega` [rad/s] (and `t` [s] or a given dt)",
            names.join(", ")
        ),
    };
    if let Some(bad) = names
        .iter()
        .find(|n| !["t", "time", "angle", "theta", "omega"].contains(&n.as_str()))
    {
        bail!("{file}: unknown column `{bad}` (known: t, angle, omega)");
    }
    let v = cols.get(iv).cloned().unwrap_or_default();
    if v.len() < 2 {
        bail!("{file}: at least two samples are needed, found {}", v.len());
    }
    let (step, t0) = match it {
        Some(it) => {
            let t = &cols[it];
            let n = t.len();
            let step = (t[n - 1] - t[0]) / (n - 1) as f64;
            if step.is_nan() || step <= 0.0 {
                bail!("{file}:{first_line}: column `t` does not increase");
            }
            for (k, w) in t.windows(2).enumerate() {
                if ((w[1] - w[0]) - step).abs() > STEP_TOL * step {
                    bail!(
                        "{file}: column `t` is not evenly spaced: {} follows {} (mean step {step:e} s) at the sample {} from line {first_line}",
                        w[1],
                        w[0],
                        k + 1
                    );
                }
            }
            if let Some(dt) = dt {
                if (dt - step).abs() > STEP_TOL * step {
                    bail!("{file}: dt = {dt} s disagrees with the time column's step {step:e} s");
                }
            }
            (step, t[0])
        }
        None => match dt {
            Some(dt) if dt.is_finite() && dt > 0.0 => (dt, 0.0),
            Some(dt) => bail!("{file}: dt = {dt} must be a positive number of seconds"),
            None => bail!("{file}: no `t` column: give the sampling step dt"),
        },
    };
    let (values, how) = match q {
        Quantity::Angle => (
            blade_omega_from_angle(&v, step),
            "angle differentiated by central differences",
        ),
        Quantity::Omega => (v, "angular velocity"),
    };
    Ok((
        values,
        SeriesMeta {
            dt: step,
            t0,
            units: "rad/s".into(),
            source: format!("{file} ({how})"),
            n_grains: 0,
        },
    ))
}

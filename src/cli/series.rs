//! `shaker series DUMP... -o FILE.h5 [--axis X,Y] [--dt S] [--ring RMIN:RMAX]`: Omega(t) and
//! Omega_I(t) (physics.md section 2, `crate::series`), and with `--ring` Omega over the grains
//! in the ring (`series::omega_ring`), from LAMMPS, LIGGGHTS or native dumps (text, .gz or
//! binary) with positions and velocities, read one snapshot at a time.
//!
//! `shaker series FILE.csv -o FILE.h5 [--columns t,angle] [--dt S] [--name NAME]`: a measured
//! series from a text/CSV table (`crate::series::table`: an encoder's angle, differentiated,
//! or an angular velocity) into /series/NAME, the reader `[[data]]` uses. The sampling step is the snapshot spacing in steps times the
//! time step: given with `--dt`, else from the dumps' `TIME` fields, else from the log
//! (`--log`, or `log.lammps` / `log.liggghts` beside the first dump).

use crate::dump::{self, Snapshot};
use crate::store::{write_series, AtomicFile, Provenance, SeriesMeta};
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Dump files, in time order (segments of a resumed run may overlap: repeated steps are
    /// taken from the first file that has them).
    #[arg(required = true)]
    pub dumps: Vec<PathBuf>,
    /// Output HDF5 file.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    /// Position of the rotation axis in the x-y plane, `X,Y` [m].
    #[arg(long, value_parser = parse_axis, default_value = "0,0")]
    pub axis: (f64, f64),
    /// MD time step [s] (otherwise read from the dumps' TIME fields or the log); for a table
    /// without a `t` column, its sampling step.
    #[arg(long)]
    pub dt: Option<f64>,
    /// LAMMPS log to read the time step from.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Column names of binary dumps without them in the header (LIGGGHTS), comma-separated,
    /// e.g. `id,type,x,y,z,vx,vy,vz`; of a table (`.csv`, `.tsv`): `t,angle`, `t,omega`,
    /// `angle` or `omega` (absent: its header line).
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
    /// Also /series/omega_ring: Omega over the grains whose distance from the axis lies in
    /// [RMIN, RMAX] [m] at each snapshot (mean over the grains in the ring then).
    #[arg(long, value_parser = parse_ring, value_name = "RMIN:RMAX")]
    pub ring: Option<[f64; 2]>,
    /// Name of the series written from a table (`omega`, `blade`...).
    #[arg(long, default_value = "omega")]
    pub name: String,
}

/// Whether a file is a table of a measured series rather than a dump (by its extension).
fn is_table(path: &Path) -> bool {
    matches!(
        path.extension().and_then(|e| e.to_str()),
        Some("csv" | "tsv")
    )
}

/// A table into /series/NAME.
fn run_table(a: &Args) -> anyhow::Result<()> {
    if a.dumps.len() != 1 || a.ring.is_some() {
        bail!("a table is converted on its own: one FILE.csv, no --ring");
    }
    let s = crate::series::table::read_external(&a.dumps[0], &a.name, a.columns.as_deref(), a.dt)?;
    let out = AtomicFile::create(&a.output, &Provenance::now().with_engine("table", ""))?;
    write_series(out.file(), &a.name, &s.values, &s.meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    let path = out.commit()?;
    println!(
        "{}: /series/{}, {} samples, dt = {:e} s ({})",
        path.display(),
        a.name,
        s.values.len(),
        s.meta.dt,
        s.meta.source
    );
    Ok(())
}

/// `RMIN:RMAX` with 0 <= RMIN < RMAX, finite.
fn parse_ring(s: &str) -> Result<[f64; 2], String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("expected RMIN:RMAX [m], got {s:?}"))?;
    let p = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}"));
    let (lo, hi) = (p(a)?, p(b)?);
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi) {
        return Err(format!("the ring needs 0 <= RMIN < RMAX, got {lo}:{hi}"));
    }
    Ok([lo, hi])
}

fn parse_axis(s: &str) -> Result<(f64, f64), String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y, got {s:?}"))?;
    let p = |v: &str| v.trim().parse::<f64>().map_err(|e| format!("{v:?}: {e}"));
    Ok((p(x)?, p(y)?))
}

/// Omega, Omega_I and (with a ring) Omega_ring of one snapshot about the axis (x0, y0).
pub fn snapshot_omegas(
    s: &Snapshot,
    axis: (f64, f64),
    ring: Option<[f64; 2]>,
) -> anyhow::Result<(f64, f64, Option<f64>)> {
    let need = |v: Option<Vec<f64>>, what: &str| {
        v.with_context(|| {
            format!(
                "step {}: no {what} column (columns: {})",
                s.timestep,
                s.columns.join(" ")
            )
        })
    };
    let x: Vec<f64> = need(s.coordinate(0), "x")?
        .into_iter()
        .map(|v| v - axis.0)
        .collect();
    let y: Vec<f64> = need(s.coordinate(1), "y")?
        .into_iter()
        .map(|v| v - axis.1)
        .collect();
    let vx = need(s.column("vx"), "vx")?;
    let vy = need(s.column("vy"), "vy")?;
    Ok((
        crate::series::omega_paper(&x, &y, &vx, &vy),
        crate::series::omega_inertia(&x, &y, &vx, &vy),
        ring.map(|r| crate::series::omega_ring(&x, &y, &vx, &vy, r)),
    ))
}

/// The series of a set of dumps, one value per kept snapshot.
#[derive(Debug, Default)]
pub struct DumpSeries {
    pub steps: Vec<u64>,
    /// Simulated times, where the dumps carry them.
    pub times: Vec<Option<f64>>,
    pub omega: Vec<f64>,
    pub omega_i: Vec<f64>,
    /// With a ring only.
    pub omega_ring: Vec<f64>,
    /// Atoms in the first snapshot.
    pub natoms: usize,
}

/// Omega, Omega_I (and Omega_ring with a ring) of every snapshot of the dumps, in order, read
/// one snapshot at a time (memory: one snapshot and the scalar series).
/// Damaged files give a warning (their complete snapshots are kept); repeated steps (overlapping
/// segments of a resumed run) are taken from the first file that has them.
pub fn omegas_of_dumps(
    files: &[PathBuf],
    columns: Option<&[String]>,
    axis: (f64, f64),
    ring: Option<[f64; 2]>,
) -> anyhow::Result<DumpSeries> {
    let mut d = DumpSeries::default();
    for f in files {
        for (kept, r) in dump::open(f, columns.map(|c| c.to_vec()))?.enumerate() {
            let s = match r {
                Ok(s) => s,
                Err(e) if kept == 0 => bail!("{e}"),
                Err(e) => {
                    eprintln!("warning: {e}");
                    break;
                }
            };
            if d.steps.last().is_some_and(|&l| s.timestep <= l) {
                continue;
            }
            if d.steps.is_empty() {
                d.natoms = s.natoms();
            }
            let (a, b, c) = snapshot_omegas(&s, axis, ring)?;
            d.steps.push(s.timestep);
            d.times.push(s.time);
            d.omega.push(a);
            d.omega_i.push(b);
            d.omega_ring.extend(c);
        }
    }
    if d.steps.is_empty() {
        bail!(
            "no snapshot in {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(d)
}

fn timestep_from_log(log: &Path) -> anyhow::Result<Option<(f64, Option<String>)>> {
    let bytes =
        std::fs::read(log).with_context(|| format!("cannot read the log {}", log.display()))?;
    let info = dump::read_log(&bytes);
    Ok(info.timestep.map(|t| (t, info.version)))
}

pub fn run(a: Args) -> anyhow::Result<()> {
    if a.dumps.iter().any(|d| is_table(d)) {
        return run_table(&a);
    }
    let d = omegas_of_dumps(&a.dumps, a.columns.as_deref(), a.axis, a.ring)?;
    let (steps, times, om, omi, natoms) = (&d.steps, &d.times, &d.omega, &d.omega_i, d.natoms);
    let step = if steps.len() > 1 {
        steps[1] - steps[0]
    } else {
        1
    };
    for w in steps.windows(2) {
        if w[1] - w[0] != step {
            bail!(
                "snapshots are not evenly spaced: step {} follows {} (spacing {step} before)",
                w[1],
                w[0]
            );
        }
    }
    let mut version = String::new();
    let md_dt = if let Some(dt) = a.dt {
        dt
    } else if let (Some(t0), Some(t1)) = (times[0], times.get(1).copied().flatten()) {
        (t1 - t0) / step as f64
    } else {
        let dir = a.dumps[0].parent().unwrap_or(Path::new("."));
        let logs = match &a.log {
            Some(l) => vec![l.clone()],
            None => vec![dir.join("log.lammps"), dir.join("log.liggghts")],
        };
        let mut found = None;
        for l in logs.iter().filter(|l| a.log.is_some() || l.exists()) {
            found = timestep_from_log(l)?;
            if found.is_some() {
                break;
            }
        }
        match found {
            Some((dt, v)) => {
                version = v.unwrap_or_default();
                dt
            }
            None => bail!(
                "no time step: give --dt S or --log FILE (no `timestep` in {})",
                logs.iter()
                    .map(|l| l.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    };
    if !(md_dt.is_finite() && md_dt > 0.0) {
        bail!("the time step {md_dt} is not a positive number");
    }
    let n_grains = natoms as u64;
    let source = a
        .dumps
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let meta = SeriesMeta {
        dt: step as f64 * md_dt,
        t0: times[0].unwrap_or(steps[0] as f64 * md_dt),
        units: "rad/s".into(),
        source,
        n_grains,
    };
    let out = AtomicFile::create(&a.output, &Provenance::now().with_engine("dump", &version))?;
    write_series(out.file(), "omega", om, &meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    write_series(out.file(), "omega_i", omi, &meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    if let Some([lo, hi]) = a.ring {
        let meta = SeriesMeta {
            source: format!("{} ring {lo}:{hi} m", meta.source),
            ..meta.clone()
        };
        write_series(out.file(), "omega_ring", &d.omega_ring, &meta)
            .with_context(|| format!("writing {}", a.output.display()))?;
    }
    let path = out.commit()?;
    println!(
        "{}: /series/omega, /series/omega_i{}, {} samples, dt = {:e} s, {} grains",
        path.display(),
        if a.ring.is_some() {
            ", /series/omega_ring"
        } else {
            ""
        },
        om.len(),
        meta.dt,
        n_grains
    );
    Ok(())
}

//! `shaker series DUMP... -o FILE.h5 [--axis X,Y] [--dt S]`: Omega(t) and Omega_I(t)
//! (physics.md section 2, `crate::series`) from LAMMPS or LIGGGHTS dumps (text, .gz or binary)
//! with positions and velocities. The sampling step is the snapshot spacing in steps times the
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
    /// MD time step [s] (otherwise read from the dumps' TIME fields or the log).
    #[arg(long)]
    pub dt: Option<f64>,
    /// LAMMPS log to read the time step from.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Column names of binary dumps without them in the header (LIGGGHTS), comma-separated,
    /// e.g. `id,type,x,y,z,vx,vy,vz`.
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<String>>,
}

fn parse_axis(s: &str) -> Result<(f64, f64), String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("expected X,Y, got {s:?}"))?;
    Ok((super::finite(x)?, super::finite(y)?))
}

/// Omega and Omega_I of one snapshot about the axis (x0, y0).
pub fn snapshot_omegas(s: &Snapshot, axis: (f64, f64)) -> anyhow::Result<(f64, f64)> {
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
    ))
}

/// Omega and Omega_I of every snapshot of the dumps, in order, read one snapshot at a time:
/// (steps, times when the dumps carry them, Omega, Omega_I, atoms in the first snapshot).
/// Damaged files give a warning (their complete snapshots are kept); repeated steps (overlapping
/// segments of a resumed run) are taken from the first file that has them.
#[allow(clippy::type_complexity)]
pub fn omegas_of_dumps(
    files: &[PathBuf],
    columns: Option<&[String]>,
    axis: (f64, f64),
) -> anyhow::Result<(Vec<u64>, Vec<Option<f64>>, Vec<f64>, Vec<f64>, usize)> {
    let (mut steps, mut times, mut om, mut omi) = (vec![], vec![], vec![], vec![]);
    let mut natoms = 0;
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
            if steps.last().is_some_and(|&l| s.timestep <= l) {
                continue;
            }
            if steps.is_empty() {
                natoms = s.natoms();
            }
            let (a, b) = snapshot_omegas(&s, axis)?;
            steps.push(s.timestep);
            times.push(s.time);
            om.push(a);
            omi.push(b);
        }
    }
    if steps.is_empty() {
        bail!(
            "no snapshot in {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok((steps, times, om, omi, natoms))
}

fn timestep_from_log(log: &Path) -> anyhow::Result<Option<(f64, Option<String>)>> {
    let bytes =
        std::fs::read(log).with_context(|| format!("cannot read the log {}", log.display()))?;
    let info = dump::read_log(&bytes);
    Ok(info.timestep.map(|t| (t, info.version)))
}

/// Whether two paths name one existing file (same device and inode, through any link).
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    for input in a.dumps.iter().chain(&a.log) {
        if same_file(input, &a.output) {
            bail!(
                "-o {}: is the input {}; refusing to replace an input",
                a.output.display(),
                input.display()
            );
        }
    }
    let (steps, times, om, omi, natoms) = omegas_of_dumps(&a.dumps, a.columns.as_deref(), a.axis)?;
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
    write_series(out.file(), "omega", &om, &meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    write_series(out.file(), "omega_i", &omi, &meta)
        .with_context(|| format!("writing {}", a.output.display()))?;
    let path = out.commit()?;
    println!(
        "{}: /series/omega and /series/omega_i, {} samples, dt = {:e} s, {} grains",
        path.display(),
        om.len(),
        meta.dt,
        n_grains
    );
    Ok(())
}

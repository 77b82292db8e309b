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
    Ok((super::finite(x)?, super::finite(y)?))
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

/// One evenly spaced run of snapshots: steps, times (when the dumps carry them), Omega, Omega_I
/// (and Omega_ring with a ring).
#[derive(Debug, Clone, Default)]
pub struct Segment {
    pub steps: Vec<u64>,
    pub times: Vec<Option<f64>>,
    pub omega: Vec<f64>,
    pub omega_i: Vec<f64>,
    /// With a ring only: Omega over the grains then in the ring.
    pub omega_ring: Vec<f64>,
}

impl Segment {
    /// Whether step `t` continues this segment: later than its last step by its spacing (any
    /// later step while the spacing is not yet known).
    fn continues(&self, t: u64) -> bool {
        match self.steps.as_slice() {
            [] => true,
            [a] => t > *a,
            [.., a, b] => t > *b && t - b == b - a,
        }
    }
}

/// Omega and Omega_I of every complete, consistent snapshot of the dumps, in order, read one
/// snapshot at a time, split into evenly spaced segments at every discontinuity (a step going
/// backwards or repeating within a file, after `reset_timestep`; a gap; a skipped snapshot),
/// and the atoms of the first snapshot. Nothing is dropped silently: a damaged file (its
/// complete snapshots are kept, the next file is read), a snapshot inconsistent with the first
/// (atom count, columns) and the steps of a later file already read from an earlier one
/// (overlapping files of a resumed run: taken from the first) each give a warning naming the
/// file, the byte offset and the snapshot.
pub fn omegas_of_dumps(
    files: &[PathBuf],
    columns: Option<&[String]>,
    axis: (f64, f64),
    ring: Option<[f64; 2]>,
) -> anyhow::Result<(Vec<Segment>, usize)> {
    let mut segs: Vec<Segment> = vec![];
    let mut natoms = None;
    let mut errors = vec![];
    for f in files {
        let mut it = match dump::open(f, columns.map(|c| c.to_vec())) {
            Ok(it) => it,
            Err(e) => bail!("{e}"),
        };
        let mut index = 0usize;
        let mut overlap: Option<(u64, usize, usize)> = None; // (byte, snapshot, count)
        loop {
            let at = it.offset();
            let Some(r) = it.next() else { break };
            let s = match r {
                Ok(s) => s,
                Err(e) => {
                    errors.push(e.to_string());
                    break;
                }
            };
            let here = format!(
                "{}: byte {at}, snapshot {index} (step {})",
                f.display(),
                s.timestep
            );
            index += 1;
            let n = *natoms.get_or_insert(s.natoms());
            let omegas = if s.natoms() == n {
                snapshot_omegas(&s, axis, ring)
            } else {
                Err(anyhow::anyhow!(
                    "{} atoms, the first snapshot has {n}",
                    s.natoms()
                ))
            };
            let (a, b, c) = match omegas {
                Ok(v) => v,
                Err(e) => {
                    eprintln!("warning: {here}: skipped: {e:#}");
                    segs.push(Segment::default()); // whatever follows is another segment
                    continue;
                }
            };
            let last = segs.iter().rev().find_map(|g| g.steps.last().copied());
            if last.is_some_and(|l| s.timestep <= l) && index - 1 == overlap.map_or(0, |o| o.2) {
                // the first snapshots of this file repeat steps already read: a resumed run
                let o = overlap.get_or_insert((at, index - 1, 0));
                o.2 += 1;
                continue;
            }
            let seg = match segs.last_mut() {
                Some(g) if g.continues(s.timestep) => g,
                _ => {
                    if let Some(l) = last {
                        eprintln!(
                            "warning: {here}: discontinuity after step {l}: a new segment starts"
                        );
                    }
                    segs.push(Segment::default());
                    segs.last_mut().expect("pushed")
                }
            };
            seg.steps.push(s.timestep);
            seg.times.push(s.time);
            seg.omega.push(a);
            seg.omega_i.push(b);
            seg.omega_ring.extend(c);
        }
        if let Some((byte, snap, count)) = overlap {
            eprintln!(
                "warning: {}: byte {byte}, snapshot {snap}: {count} snapshot(s) at steps already read from an earlier file skipped",
                f.display()
            );
        }
    }
    segs.retain(|g| !g.steps.is_empty());
    if segs.is_empty() {
        let mut msg = format!(
            "no complete snapshot in {}",
            files
                .iter()
                .map(|f| f.display().to_string())
                .collect::<Vec<_>>()
                .join(", ")
        );
        if !errors.is_empty() {
            msg += &format!(": {}", errors.join("; "));
        }
        bail!(msg);
    }
    for e in &errors {
        eprintln!("warning: {e}");
    }
    Ok((segs, natoms.unwrap_or(0)))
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
    if a.dumps.iter().any(|d| is_table(d)) {
        return run_table(&a);
    }
    for input in a.dumps.iter().chain(&a.log) {
        if same_file(input, &a.output) {
            bail!(
                "-o {}: is the input {}; refusing to replace an input",
                a.output.display(),
                input.display()
            );
        }
    }
    let (segments, natoms) = omegas_of_dumps(&a.dumps, a.columns.as_deref(), a.axis, a.ring)?;
    let spacing = |g: &Segment| (g.steps.len() > 1).then(|| g.steps[1] - g.steps[0]);
    let step = segments.iter().find_map(spacing).unwrap_or(1);
    if segments
        .iter()
        .any(|g| spacing(g).is_some_and(|s| s != step))
    {
        eprintln!("warning: the segments are sampled at different step spacings");
    }
    let first = &segments[0];
    let times = &first.times;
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
    if !(md_dt.is_normal() && md_dt > 0.0) {
        bail!("the time step {md_dt:e} s is not a normal positive number");
    }
    let n_grains = natoms as u64;
    let source = a
        .dumps
        .iter()
        .map(|f| f.display().to_string())
        .collect::<Vec<_>>()
        .join(" ");
    let out = AtomicFile::create(&a.output, &Provenance::now().with_engine("dump", &version))?;
    let mut written = vec![];
    for (k, g) in segments.iter().enumerate() {
        let meta = SeriesMeta {
            dt: spacing(g).unwrap_or(step) as f64 * md_dt,
            t0: g.times[0].unwrap_or(g.steps[0] as f64 * md_dt),
            units: "rad/s".into(),
            source: source.clone(),
            n_grains,
        };
        // the first segment is /series/omega; later ones (after a discontinuity) _seg2, _seg3...
        let tag = if k == 0 {
            String::new()
        } else {
            format!("_seg{}", k + 1)
        };
        for (name, v) in [("omega", &g.omega), ("omega_i", &g.omega_i)] {
            write_series(out.file(), &format!("{name}{tag}"), v, &meta)
                .with_context(|| format!("writing {}", a.output.display()))?;
        }
        if let Some([lo, hi]) = a.ring {
            let meta = SeriesMeta {
                source: format!("{} ring {lo}:{hi} m", meta.source),
                ..meta.clone()
            };
            write_series(
                out.file(),
                &format!("omega_ring{tag}"),
                &g.omega_ring,
                &meta,
            )
            .with_context(|| format!("writing {}", a.output.display()))?;
        }
        written.push(format!(
            "/series/omega{tag}, /series/omega_i{tag}{}: steps {}..{}, {} samples, dt = {:e} s",
            if a.ring.is_some() {
                format!(", /series/omega_ring{tag}")
            } else {
                String::new()
            },
            g.steps[0],
            g.steps[g.steps.len() - 1],
            g.omega.len(),
            meta.dt
        ));
    }
    let path = out.commit()?;
    println!(
        "{}: {}, {n_grains} grains",
        path.display(),
        written.join("; ")
    );
    Ok(())
}

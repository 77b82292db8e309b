//! `shaker bed WORKFLOW [--point SEL] -o FILE`: settle one point's grains into a bed that other
//! runs start from (`[run] initial_bed`), and print the line that names it.

use crate::config;
use anyhow::Context;
use std::path::{Path, PathBuf};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workflow TOML file.
    pub workflow: PathBuf,
    /// The point whose grains, contact law and time step settle the bed: its id or
    /// `key=value` (as `shaker deck`); default the workflow's first point.
    #[arg(long = "point")]
    pub point: Vec<String>,
    /// Insert from this seed instead of the point's own (another bed of the same system, for
    /// runs that differ by their beds only).
    #[arg(long)]
    pub seed: Option<u64>,
    /// The bed's data file (LAMMPS `atom_style sphere`), written to a temporary name, then
    /// renamed.
    #[arg(short = 'o', long)]
    pub output: PathBuf,
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let w = config::load(&a.workflow)?;
    let mut point = if a.point.is_empty() {
        w.points()?
            .into_iter()
            .next()
            .with_context(|| format!("{}: no points", a.workflow.display()))?
    } else {
        super::deck::select_point(&w, &a.point)?
    };
    if let Some(seed) = a.seed {
        point.seed = seed;
    }
    let (state, theta) = crate::engine::native::settled_bed(&point, true)?;
    let plan = crate::deck::lammps::plan(&point)?;
    let text = crate::deck::data::lammps_data_titled(
        &state,
        point.config.system.grains.density,
        plan.box_lo,
        plan.box_hi,
        &format!("shaker bed: point {} settled", point.id),
    );
    crate::store::write_atomic(&a.output, text.as_bytes())
        .with_context(|| format!("writing {}", a.output.display()))?;
    let hash = blake3::hash(text.as_bytes()).to_hex();
    println!(
        "{}: {} grains of point {} (seed {}) settled for {} s at dt = {:e} s",
        a.output.display(),
        state.len(),
        point.id,
        point.seed,
        point.config.run.settle_time,
        point.derived().timestep
    );
    if theta != 0.0 {
        println!(
            "the blade turned by {theta:.6e} rad while the grains settled; the bed is turned back by it (it fits the blade at rest at theta = 0)"
        );
    }
    println!("start a workflow's points from it with, under [run] (the path relative to that workflow file):");
    println!(
        "initial_bed = {{ path = \"{}\", blake3 = \"{hash}\" }}",
        relative_to(&a.output, w.base_dir()).display()
    );
    Ok(())
}

/// `path` relative to directory `base` when it lies below it, else absolute.
fn relative_to(path: &Path, base: &Path) -> PathBuf {
    let (Ok(p), Ok(b)) = (path.canonicalize(), base.canonicalize()) else {
        return path.to_path_buf();
    };
    p.strip_prefix(&b).map(Path::to_path_buf).unwrap_or(p)
}

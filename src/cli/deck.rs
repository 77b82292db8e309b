//! `shaker deck WORKFLOW --point gamma=39.8 [-o DIR]`: write the LAMMPS deck of one point.

use crate::config::{self, LoadedWorkflow, Point};
use anyhow::{bail, Context};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Workflow TOML file.
    pub workflow: PathBuf,
    /// The point: its id (see `shaker config check`) or `key=value` (e.g. `gamma=39.8`,
    /// `run.n_grains=500`); may be given once per key. Optional when the workflow has one point.
    #[arg(long = "point")]
    pub point: Vec<String>,
    /// Output directory (default: the point's directory in the workspace).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// Also write text dumps (%.10g) beside the binary ones.
    #[arg(long)]
    pub text_dump: bool,
    /// The deck is for a patched lmp (`shaker engine build --patched`): no wall-modulus
    /// workaround (PITFALLS item 1). Implied by `lammps = "patched"` in `[engines]`.
    #[arg(long)]
    pub patched: bool,
    /// LIGGGHTS only: segments per circle of the STL walls (8..=128; fewer are faster and less
    /// round, see deck::stl).
    #[arg(long, default_value_t = crate::deck::stl::DEFAULT_SEGMENTS)]
    pub segments: u32,
}

/// Whether `point` matches one selector (`id` or `key=value`).
fn matches(point: &Point, sel: &str) -> anyhow::Result<bool> {
    if sel == point.id {
        return Ok(true);
    }
    let Some((key, value)) = sel.split_once('=') else {
        return Ok(false);
    };
    let (key, value) = (key.trim(), value.trim());
    if key == "gamma" || key == "drive.gamma" {
        let v: f64 = value
            .parse()
            .with_context(|| format!("--point {sel}: {value:?} is not a number"))?;
        return Ok((point.gamma - v).abs() <= 1e-9 * v.abs().max(1.0));
    }
    let Some(pv) = point.params.get(key) else {
        return Ok(false);
    };
    Ok(match pv {
        toml::Value::Float(f) => value
            .parse::<f64>()
            .is_ok_and(|v| (f - v).abs() <= 1e-9 * v.abs().max(1.0)),
        toml::Value::Integer(i) => value.parse::<i64>().is_ok_and(|v| v == *i),
        toml::Value::String(s) => s == value,
        other => other.to_string() == value,
    })
}

/// The one point of `w` that every selector matches.
pub fn select_point(w: &LoadedWorkflow, selectors: &[String]) -> anyhow::Result<Point> {
    let points = w.points()?;
    let mut chosen = vec![];
    for p in points.iter() {
        let mut ok = true;
        for s in selectors {
            ok &= matches(p, s)?;
        }
        if ok {
            chosen.push(p);
        }
    }
    let ids: Vec<&str> = points.iter().map(|p| p.id.as_str()).collect();
    match chosen.as_slice() {
        [p] => Ok((*p).clone()),
        [] => bail!(
            "{}: no point matches {:?}; the points are: {}",
            w.path.display(),
            selectors,
            ids.join(", ")
        ),
        many => bail!(
            "{}: {} points match {:?} ({}); add --point selectors",
            w.path.display(),
            many.len(),
            selectors,
            many.iter()
                .map(|p| p.id.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let w = config::load(&a.workflow)?;
    let point = select_point(&w, &a.point)?;
    let dir = a
        .output
        .unwrap_or_else(|| w.workspace().join("points").join(&point.id).join("deck"));
    let opts = crate::deck::DeckOptions {
        text_dump: a.text_dump,
        segments: a.segments,
        patched: a.patched,
    };
    let Some(deck) = crate::deck::for_point(&point, &w.workflow.engines, &opts)? else {
        anyhow::bail!(
            "point {} runs on the native engine, which needs no deck (set run.engine)",
            point.id
        );
    };
    deck.write_to(&dir)?;
    let names: Vec<&str> = deck.files.iter().map(|f| f.0.as_str()).collect();
    println!(
        "{}: {} deck of point {} written ({})",
        dir.display(),
        point.config.run.engine.name(),
        point.id,
        names.join(", ")
    );
    Ok(())
}

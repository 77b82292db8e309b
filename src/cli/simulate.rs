//! `shaker simulate MODEL --param k=v ... --dt S --duration S --seed N -o FILE.h5`: an exact
//! simulation of a named Langevin model ([`crate::langevin`]). Writes the observed angular
//! velocity as /series/omega and every hidden state variable under its own name
//! (`Omega_1`, `Omega_2`, `z`, `omega_0`), with provenance (engine `langevin`, the seed) and
//! the model and its parameters as attributes of /langevin.

use crate::langevin::{by_name, Model, MODEL_NAMES};
use crate::store::{
    ensure_group, write_attr_f64, write_attr_str, write_series, AtomicFile, Provenance, SeriesMeta,
};
use anyhow::{bail, Context};
use std::path::PathBuf;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model: ou, two-ou, tracer3, itinerant, baldovin.
    pub model: String,
    /// A parameter, `name=value` (repeat; every parameter of the model is needed, e.g.
    /// tracer3: tau1 q1 tau2 q2 tau q alpha).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Sampling step [s].
    #[arg(long)]
    pub dt: f64,
    /// Duration [s] (the series has round(duration / dt) samples).
    #[arg(long)]
    pub duration: f64,
    /// Seed of the random stream (the run is reproducible bit for bit).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output HDF5 file (written under a temporary name, then renamed).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Look up a model by name, or fail with the list of names.
pub(crate) fn model_by_name(name: &str) -> anyhow::Result<Box<dyn Model>> {
    by_name(name).ok_or_else(|| {
        anyhow::anyhow!(
            "unknown model `{name}` (models: {})",
            MODEL_NAMES.join(", ")
        )
    })
}

/// Parse `name=value` pairs against the model's parameter names.
pub(crate) fn parse_assignments(
    model: &dyn Model,
    items: &[String],
    flag: &str,
) -> anyhow::Result<Vec<(String, f64)>> {
    let names: Vec<&str> = model.params().iter().map(|p| p.name).collect();
    items
        .iter()
        .map(|it| {
            let (k, v) = it
                .split_once('=')
                .ok_or_else(|| anyhow::anyhow!("{flag} `{it}`: expected NAME=VALUE"))?;
            let k = k.trim();
            if !names.contains(&k) {
                bail!(
                    "{flag} `{it}`: model {} has no parameter `{k}` (parameters: {})",
                    model.name(),
                    names.join(" ")
                );
            }
            let v: f64 = v
                .trim()
                .parse()
                .with_context(|| format!("{flag} `{it}`: `{v}` is not a number"))?;
            Ok((k.to_string(), v))
        })
        .collect()
}

/// Every parameter of `model` from `--param name=value` items, in the model's order; an
/// error names the missing ones with their units.
pub(crate) fn full_params(model: &dyn Model, items: &[String]) -> anyhow::Result<Vec<f64>> {
    let given = parse_assignments(model, items, "--param")?;
    let info = model.params();
    let mut p = vec![f64::NAN; info.len()];
    for (k, v) in &given {
        p[model.param_index(k).expect("checked")] = *v;
    }
    let missing: Vec<String> = info
        .iter()
        .zip(&p)
        .filter(|(_, v)| v.is_nan())
        .map(|(i, _)| format!("{} [{}]", i.name, i.units))
        .collect();
    if !missing.is_empty() {
        bail!(
            "model {} needs --param for: {}",
            model.name(),
            missing.join(", ")
        );
    }
    Ok(p)
}

pub fn run(a: Args) -> anyhow::Result<()> {
    let model = model_by_name(&a.model)?;
    let p = full_params(model.as_ref(), &a.params)?;
    let info = model.params();
    if !(a.dt.is_finite() && a.dt > 0.0) {
        bail!(
            "--dt {}: the step must be a positive number of seconds",
            a.dt
        );
    }
    if !(a.duration.is_finite() && a.duration >= 2.0 * a.dt) {
        bail!(
            "--duration {}: must cover at least two steps of {} s",
            a.duration,
            a.dt
        );
    }
    let n = (a.duration / a.dt).round() as usize;
    let sde = model.build(&p)?;
    let x = sde.simulate(a.dt, n, a.seed)?;
    let c = model.observable();
    let omega: Vec<f64> = (0..n)
        .map(|i| c.iter().zip(&x).map(|(ck, xk)| ck * xk[i]).sum())
        .collect();

    let prov = Provenance::now()
        .with_engine("langevin", env!("CARGO_PKG_VERSION"))
        .with_seed(a.seed);
    let out = AtomicFile::create(&a.output, &prov)?;
    let file = out.file();
    let ctx = || format!("{}: writing", a.output.display());
    let source = format!(
        "langevin {} {}",
        model.name(),
        info.iter()
            .zip(&p)
            .map(|(i, v)| format!("{}={v}", i.name))
            .collect::<Vec<_>>()
            .join(" ")
    );
    let meta = |units: &str| SeriesMeta {
        dt: a.dt,
        t0: 0.0,
        units: units.into(),
        source: source.clone(),
        n_grains: 0,
    };
    write_series(file, "omega", &omega, &meta("rad/s")).with_context(ctx)?;
    for (name, xs) in model.components().iter().zip(&x) {
        if *name != "omega" {
            write_series(
                file,
                name,
                xs,
                &meta(if *name == "z" { "rad" } else { "rad/s" }),
            )
            .with_context(ctx)?;
        }
    }
    let g = ensure_group(file, "langevin").with_context(ctx)?;
    write_attr_str(&g, "model", model.name()).with_context(ctx)?;
    for (i, v) in info.iter().zip(&p) {
        write_attr_f64(&g, i.name, *v).with_context(ctx)?;
    }
    let path = out.commit()?;
    eprintln!(
        "{}: {} samples of {} at dt = {} s (seed {})",
        path.display(),
        n,
        model.name(),
        a.dt,
        a.seed
    );
    Ok(())
}

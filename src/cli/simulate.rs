//! `shaker simulate MODEL --param k=v ... --dt S --duration S --seed N -o FILE.h5`: an exact
//! simulation of a named Langevin model ([`crate::langevin`]). Writes the observed angular
//! velocity as /series/omega and every hidden state variable under its own name
//! (`Omega_1`, `Omega_2`, `z`, `omega_0`), with provenance (engine `langevin`, the seed) and
//! the model and its parameters as attributes of /langevin.

use crate::langevin::{by_name, Model, ParamKind, MODEL_NAMES};
use crate::store::{
    ensure_group, write_attr_f64, write_attr_str, Provenance, SeriesAppender, SeriesMeta,
    SeriesSpec, APPEND_CHUNK,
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
    /// Duration [s] (the series has round(duration / dt) samples, streamed to the file in chunks).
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

/// Parse `name=value` pairs against the model's parameter names: each name at most once, each
/// value finite and in its parameter's range (a time or rate > 0, an amplitude >= 0). With
/// `variance` (`fit --fix`), `NAME=var` holds an amplitude (a variance, `q`...) at the measured
/// variance of the series; any other parameter refuses it (a time is no variance).
pub(crate) fn parse_assignments(
    model: &dyn Model,
    items: &[String],
    flag: &str,
    variance: Option<f64>,
) -> anyhow::Result<Vec<(String, f64)>> {
    let info = model.params();
    let mut out: Vec<(String, f64)> = Vec::new();
    for it in items {
        let (k, v) = it
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("{flag} `{it}`: expected NAME=VALUE"))?;
        let (k, v) = (k.trim(), v.trim());
        let Some(p) = info.iter().find(|p| p.name == k) else {
            bail!(
                "{flag} `{it}`: model {} has no parameter `{k}` (parameters: {})",
                model.name(),
                info.iter().map(|p| p.name).collect::<Vec<_>>().join(" ")
            );
        };
        if out.iter().any(|(n, _)| n == k) {
            bail!("{flag} `{it}`: parameter `{k}` is given more than once");
        }
        let x: f64 = match (v, variance) {
            ("var", Some(var)) if p.kind == ParamKind::Amplitude => var,
            ("var", Some(_)) => bail!(
                "{flag} `{it}`: `{k}` [{}] is {}, not a variance: only an amplitude parameter can be held at the measured variance",
                p.units,
                p.doc
            ),
            _ => v
                .parse()
                .with_context(|| format!("{flag} `{it}`: `{v}` is not a number"))?,
        };
        let ok = match p.kind {
            ParamKind::Positive => x.is_finite() && x > 0.0,
            ParamKind::Amplitude => x.is_finite() && x >= 0.0,
            ParamKind::Coupling => x.is_finite(),
        };
        if !ok {
            bail!(
                "{flag} `{it}`: {x} is outside the range of `{k}` [{}] ({})",
                p.units,
                match p.kind {
                    ParamKind::Positive => "a positive finite number",
                    ParamKind::Amplitude => "a finite number >= 0",
                    ParamKind::Coupling => "a finite number",
                }
            );
        }
        out.push((k.to_string(), x));
    }
    Ok(out)
}

/// Every parameter of `model` from `--param name=value` items, in the model's order; an
/// error names the missing ones with their units.
pub(crate) fn full_params(model: &dyn Model, items: &[String]) -> anyhow::Result<Vec<f64>> {
    let given = parse_assignments(model, items, "--param", None)?;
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
    if !a.dt.is_normal() {
        bail!(
            "--dt {}: the step must be a normal positive number of seconds",
            a.dt
        );
    }
    let samples = (a.duration / a.dt).round();
    if samples > crate::config::MAX_STEPS as f64 {
        bail!(
            "--duration {} at --dt {}: {samples:e} samples, more than {} (2^53)",
            crate::config::seconds(a.duration),
            crate::config::seconds(a.dt),
            crate::config::MAX_STEPS
        );
    }
    let n = samples as usize;
    let sde = model.build(&p)?;
    let c = model.observable();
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
    // /series/omega first, then every hidden variable under its own name
    let components = model.components();
    let mut specs = vec![SeriesSpec {
        name: "omega".into(),
        meta: meta("rad/s"),
    }];
    let mut columns = vec![];
    for (k, name) in components.iter().enumerate() {
        if *name != "omega" {
            columns.push(k);
            specs.push(SeriesSpec {
                name: (*name).into(),
                meta: meta(if *name == "z" { "rad" } else { "rad/s" }),
            });
        }
    }
    let prov = Provenance::now()
        .with_engine("langevin", env!("CARGO_PKG_VERSION"))
        .with_seed(a.seed);
    // streamed: memory ~ APPEND_CHUNK samples per variable, whatever the duration
    let mut out = SeriesAppender::create(&a.output, &specs, &prov)?;
    sde.simulate_chunks(a.dt, n, a.seed, APPEND_CHUNK, |x: &[Vec<f64>]| {
        let len = x.first().map_or(0, Vec::len);
        let omega: Vec<f64> = (0..len)
            .map(|i| c.iter().zip(x).map(|(ck, xk)| ck * xk[i]).sum())
            .collect();
        let mut cols = vec![omega];
        cols.extend(columns.iter().map(|&k| x[k].clone()));
        out.append(&cols).map_err(anyhow::Error::from)
    })?;
    let ctx = || format!("{}: writing /langevin", a.output.display());
    let g = ensure_group(out.file(), "langevin").with_context(ctx)?;
    write_attr_str(&g, "model", model.name()).with_context(ctx)?;
    for (i, v) in info.iter().zip(&p) {
        write_attr_f64(&g, i.name, *v).with_context(ctx)?;
    }
    let path = out.finish(&prov)?;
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

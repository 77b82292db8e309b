//! `shaker model spectrum|msd MODEL --param k=v ...`: the spectrum (paper convention, Eq. A2;
//! the sampled process's with `--dt`) or the MSD of the integrated observable of a named
//! Langevin model from given parameters ([`crate::report::figures::model`]), the paper's
//! Fig. 6 tool. `--json` prints `{"f": [...], "S": [...]}` / `{"t": [...], "msd": [...]}`;
//! otherwise `-o STEM` writes `STEM.png` and `STEM.svg` (log-log axes).

use super::simulate::{full_params, model_by_name};
use crate::report::figures::model;
use crate::report::plot::{Curve, Figure, Style};
use anyhow::bail;
use std::path::PathBuf;

#[derive(Debug, clap::Subcommand)]
pub enum ModelCmd {
    /// Spectrum S(f) of the model's observable (paper convention).
    Spectrum(SpectrumArgs),
    /// MSD of the integrated observable (Theta or the tracer's angle).
    Msd(MsdArgs),
}

/// What both curves share: the model, its parameters and where the curve goes.
#[derive(Debug, clap::Args)]
pub struct Common {
    /// Model: ou, two-ou, tracer3, itinerant, baldovin.
    pub model: String,
    /// A parameter, `name=value` (repeat; every parameter of the model is needed).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub params: Vec<String>,
    /// Number of log-spaced points.
    #[arg(long, default_value_t = 200)]
    pub points: usize,
    /// Print the curve as JSON on stdout.
    #[arg(long)]
    pub json: bool,
    /// Figure stem: writes STEM.png and STEM.svg (".png"/".svg" at its end is dropped).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

#[derive(Debug, clap::Args)]
pub struct SpectrumArgs {
    #[command(flatten)]
    pub common: Common,
    /// Lowest frequency [Hz].
    #[arg(long, default_value_t = 0.01)]
    pub fmin: f64,
    /// Highest frequency [Hz].
    #[arg(long, default_value_t = 1000.0)]
    pub fmax: f64,
    /// Sampling step [s]: the spectrum of the process sampled at this step (aliasing included).
    #[arg(long)]
    pub dt: Option<f64>,
}

#[derive(Debug, clap::Args)]
pub struct MsdArgs {
    #[command(flatten)]
    pub common: Common,
    /// Shortest lag [s].
    #[arg(long, default_value_t = 1e-4)]
    pub tmin: f64,
    /// Longest lag [s].
    #[arg(long, default_value_t = 100.0)]
    pub tmax: f64,
}

pub fn run(c: ModelCmd) -> anyhow::Result<()> {
    let (common, x, y, keys, labels) = match &c {
        ModelCmd::Spectrum(a) => {
            let m = model_by_name(&a.common.model)?;
            let p = full_params(m.as_ref(), &a.common.params)?;
            let f = model::log_grid(a.fmin, a.fmax, a.common.points)?;
            let s = model::spectrum(m.as_ref(), &p, &f, a.dt)?;
            (&a.common, f, s, ["f", "S"], ["f [Hz]", "S(f) [rad^2 s^-1]"])
        }
        ModelCmd::Msd(a) => {
            let m = model_by_name(&a.common.model)?;
            let p = full_params(m.as_ref(), &a.common.params)?;
            let t = model::log_grid(a.tmin, a.tmax, a.common.points)?;
            let msd = model::msd(m.as_ref(), &p, &t)?;
            (&a.common, t, msd, ["t", "msd"], ["t [s]", "MSD [rad^2]"])
        }
    };
    if !common.json && common.output.is_none() {
        bail!("say where the curve goes: --json (stdout) or -o STEM (STEM.png and STEM.svg)");
    }
    if common.json {
        let mut obj = serde_json::Map::new();
        obj.insert(keys[0].into(), serde_json::json!(x));
        obj.insert(keys[1].into(), serde_json::json!(y));
        println!("{}", serde_json::Value::Object(obj));
    }
    if let Some(out) = &common.output {
        let stem = match out.extension().and_then(|e| e.to_str()) {
            Some("png" | "svg") => out.with_extension(""),
            _ => out.clone(),
        };
        let label = format!("{} {}", common.model, common.params.join(" "));
        let fig = Figure {
            title: format!("model {}", common.model),
            xlabel: labels[0].into(),
            ylabel: labels[1].into(),
            logx: true,
            logy: true,
            curves: vec![Curve::new(label, x, y, Style::Line)],
        };
        fig.render(&stem, crate::report::FIG_SIZE)?;
        if !common.json {
            println!("{}.png, {}.svg", stem.display(), stem.display());
        }
    }
    Ok(())
}

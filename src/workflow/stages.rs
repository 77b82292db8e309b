//! What each target does. Every output is written under a temporary name and renamed.

use super::plan::{Stage, Workspace};
use super::stamp::write_atomic;
use crate::config::Point;
use crate::engine::{self, RunOptions};
use crate::fit::{self, FailedFit, FitRecord, PointFits};
use crate::series;
use crate::spectra::{self, Detrend, Request, WelchOpts, Window};
use crate::store::{self, AtomicFile, Provenance};
use anyhow::Context;
use indicatif::ProgressBar;
use std::path::Path;

/// Build one target of `p` (or the report when `p` is `None`) in `dir`.
pub fn run(
    ws: &Workspace,
    p: Option<&Point>,
    stage: Stage,
    dir: &Path,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<()> {
    match (stage, p) {
        (Stage::Deck, Some(p)) => deck(ws, p, dir),
        (Stage::Run, Some(p)) => run_engine(ws, p, dir, bar),
        (Stage::Spectra, Some(p)) => spectra(ws, p, dir),
        (Stage::Fit, Some(p)) => fit(ws, p, dir),
        (Stage::Report, None) => report(ws, dir),
        (s, _) => anyhow::bail!("stage {} has no such target", s.name()),
    }
}

/// `point.toml`: the resolved configuration of the point, with its id, seed and hashes; for
/// LAMMPS and LIGGGHTS points also the engine's deck in `deck/`.
fn deck(ws: &Workspace, p: &Point, dir: &Path) -> anyhow::Result<()> {
    if let Some(d) = ws.data.get(&p.id) {
        let text = format!(
            "# shaker data set {}\n# file {}\n# workflow {} (hash {})\n[[data]]\n{}",
            p.id,
            d.path.display(),
            ws.workflow.path.display(),
            ws.workflow.hash(),
            toml::to_string(&d.set)?
        );
        write_atomic(&dir.join("point.toml"), text.as_bytes())?;
        return Ok(());
    }
    let text = format!(
        "# shaker point {}\n# seed {}\n# config hash {}\n# workflow {} (hash {})\n{}",
        p.id,
        p.seed,
        p.config_hash(),
        ws.workflow.path.display(),
        ws.workflow.hash(),
        p.to_toml()
    );
    // The engine's input deck beside it, for the user to read or run by hand (the engine
    // renders the same deck again in its run directory).
    let opts = crate::deck::DeckOptions::default();
    if let Some(deck) = crate::deck::for_point(p, &ws.workflow.workflow.engines, &opts)? {
        deck.write_to(&dir.join("deck"))?;
    }
    write_atomic(&dir.join("point.toml"), text.as_bytes())?;
    Ok(())
}

/// The engine run, resumed from its checkpoint when one is there.
fn run_engine(
    ws: &Workspace,
    p: &Point,
    dir: &Path,
    bar: Option<&ProgressBar>,
) -> anyhow::Result<()> {
    if let Some(d) = ws.data.get(&p.id) {
        return import_data(d, &dir.join("run"));
    }
    let mut eng = engine::for_kind(p.config.run.engine, &ws.workflow.workflow.engines)?;
    if let Some(b) = bar {
        b.set_message(format!("run ({})", eng.name()));
    }
    let opts = RunOptions {
        progress: false,
        resume: true,
        bar: bar.cloned(),
    };
    let run_dir = dir.join("run");
    let ck = run_dir.join(engine::native::CHECKPOINT_FILE);
    if p.config.run.engine == crate::config::EngineKind::Native && ck.exists() {
        let native = engine::native::Native::default();
        // a finished shorter run, else an interrupted run of another length (the run time
        // changed in the workflow meanwhile) that the checkpoint lies within
        let other = match native.earlier_run(p, &run_dir) {
            Some(t) => Some((t, "extends its earlier")),
            None => native
                .resumable(p, &run_dir, None)
                .ok()
                .and_then(|r| r.1)
                .map(|t| (t, "continues its interrupted")),
        };
        match other {
            Some((t, how)) => {
                eprintln!("shaker: {} run {how} {t} s run from {}", p.id, ck.display());
                eng = Box::new(engine::native::Native {
                    extends_run_time: Some(t),
                    ..native
                });
            }
            None => eprintln!("shaker: {} run resumes from {}", p.id, ck.display()),
        }
    }
    eng.run(&ws.workflow, p, &run_dir, &opts)?;
    Ok(())
}

/// A data set's series into `run/series.h5` (`series::table::read_external`), with the file's
/// name as its source.
fn import_data(d: &super::plan::DataSource, run_dir: &Path) -> anyhow::Result<()> {
    let s = &d.set;
    let series = series::table::read_external(&d.path, &s.series, s.columns.as_deref(), s.dt)?;
    std::fs::create_dir_all(run_dir)?;
    let prov = Provenance::now().with_engine("data", &d.path.display().to_string());
    let out = AtomicFile::create(&run_dir.join(engine::SERIES_FILE), &prov)?;
    store::write_series(out.file(), &s.series, &series.values, &series.meta)
        .with_context(|| format!("{}: /series/{}", out.target().display(), s.series))?;
    out.commit()?;
    Ok(())
}

/// Names of the configured series this point has (`blade` only with a blade).
fn analysed_series(p: &Point) -> Vec<String> {
    let blade = p.config.system.blade.enabled;
    p.config
        .analysis
        .series
        .iter()
        .filter(|s| blade || s.as_str() != "blade")
        .cloned()
        .collect()
}

/// Provenance of a stage's output: the run's (engine, version, seed, hashes), this command and time.
fn provenance_from(series_file: &Path) -> anyhow::Result<Provenance> {
    let f = hdf5::File::open(series_file)
        .with_context(|| format!("{}: open", series_file.display()))?;
    let old =
        Provenance::read(&f).with_context(|| format!("{}: provenance", series_file.display()))?;
    let now = Provenance::now();
    Ok(Provenance {
        shaker_version: now.shaker_version,
        command: now.command,
        created: now.created,
        ..old
    })
}

/// `analysis.h5`: for each analysed series its copy under /series, the Welch spectrum
/// (log-binned, paper convention) under /spectra/NAME, the MSD of Theta under /msd/NAME, and
/// for each filter window tau_f the MSD of the integral of Omega_s under /msd/NAME_s<tau_f>
/// (the paper's Figs. 3b, 4).
fn spectra(_ws: &Workspace, p: &Point, dir: &Path) -> anyhow::Result<()> {
    let input = dir.join("run").join(engine::SERIES_FILE);
    let a = &p.config.analysis;
    let out = AtomicFile::create(&dir.join("analysis.h5"), &provenance_from(&input)?)?;
    for name in analysed_series(p) {
        let series = store::read_series(&input, &name)?;
        let n = series.values.len();
        store::write_series(out.file(), &name, &series.values, &series.meta)
            .with_context(|| format!("{}: /series/{name}", out.target().display()))?;
        let nperseg = (a.nperseg as usize).min(n);
        let welch = WelchOpts {
            nperseg,
            noverlap: ((nperseg as f64 * a.overlap) as usize).min(nperseg.saturating_sub(1)),
            window: match a.window {
                crate::config::Window::Hann => Window::Hann,
                crate::config::Window::Boxcar => Window::Boxcar,
            },
            detrend: Detrend::Mean,
        };
        let max_lag = Some(n.saturating_sub(1).min(1 << 20));
        let req = Request {
            welch,
            log_bins: a.log_bins as usize,
            max_lag,
        };
        spectra::analyse_into(&input, &name, &req, out.file(), |_, _| {})?;
        for &tau in &a.tau_f {
            let Ok(smooth) = series::moving_average_forward(&series.values, series.meta.dt, tau)
            else {
                continue; // a window longer than the run: nothing to filter
            };
            let theta = series::theta(&smooth, series.meta.dt);
            let msd = spectra::msd_fft(&theta, theta.len().saturating_sub(1).min(1 << 20));
            let g = store::ensure_group(out.file(), &format!("msd/{name}_s{tau}"))?;
            let lag: Vec<f64> = (0..msd.len()).map(|m| m as f64 * series.meta.dt).collect();
            store::write_finite_dataset(&g, "lag", &lag)?;
            store::write_finite_dataset(&g, "msd", &msd)?;
            store::write_attr_f64(&g, "tau_f", tau)?;
            store::write_attr_str(
                &g,
                "definition",
                "MSD of the integral of the forward moving average Omega_s (window tau_f)",
            )?;
        }
    }
    out.commit()?;
    Ok(())
}

/// `fits.h5` (/fits/SERIES/MODEL) and `fits.json`: every configured model fitted to the
/// analysed series it describes ([`models_for`]), on the periodogram of the series (debiased
/// Whittle against the expected periodogram of the record by default, see
/// [`crate::fit::Objective`]). With `fix_variance`, a model parameter named `q` is held at the
/// measured variance of the series (the paper's practice for the tracer model). A series of
/// kurtosis above `fit::NON_GAUSSIAN_KURTOSIS` gives each of its fits the warning that their
/// errors are lower bounds. A model that fails to fit is recorded in `failed` with its reason;
/// the other fits go on.
fn fit(_ws: &Workspace, p: &Point, dir: &Path) -> anyhow::Result<()> {
    let input = dir.join("analysis.h5");
    let f = &p.config.fit;
    let objective = match f.objective {
        crate::config::Objective::Whittle => fit::Objective::Whittle,
        crate::config::Objective::WhittlePlain => fit::Objective::WhittlePlain,
        crate::config::Objective::LogLsq => fit::Objective::LogLsq,
        crate::config::Objective::Exact => fit::Objective::Exact,
    };
    let exclude: Vec<(f64, f64)> = f.exclude.iter().map(|b| (b[0], b[1])).collect();
    let out = AtomicFile::create(&dir.join("fits.h5"), &provenance_from(&input)?)?;
    let mut records = Vec::new();
    let mut failed = Vec::new();
    for name in analysed_series(p) {
        let models = models_for(f, &name);
        if models.is_empty() {
            continue;
        }
        let series = store::read_series(&input, &name)?;
        let dt = series.meta.dt;
        let (data, bins) = fit::spectrum_for(
            &series.values,
            dt,
            objective,
            p.config.analysis.log_bins as usize,
        );
        let values: std::sync::Arc<[f64]> = series.values.clone().into();
        let gaussian = fit::non_gaussian_warning(series::kurtosis(&series.values));
        for model_name in &models {
            let model = crate::langevin::by_name(model_name)
                .ok_or_else(|| anyhow::anyhow!("unknown model `{model_name}`"))?;
            let mut fixed = Vec::new();
            if f.fix_variance && model.param_index("q").is_some() {
                let n = series.values.len() as f64;
                let mean = series.values.iter().sum::<f64>() / n;
                let var = series
                    .values
                    .iter()
                    .map(|v| (v - mean).powi(2))
                    .sum::<f64>()
                    / n;
                fixed.push(("q".to_string(), var));
            }
            let opts = fit::FitOptions {
                objective,
                fmin: (f.fmin > 0.0).then_some(f.fmin),
                fmax: f.fmax,
                exclude: exclude.clone(),
                fixed,
                sampling: Some(dt),
                bins_per_decade: bins,
                series: (objective == fit::Objective::Exact).then(|| values.clone()),
                ..Default::default()
            };
            let mut r = match fit::fit(model.as_ref(), &data, &opts) {
                Ok(r) => r,
                Err(e) => {
                    failed.push(FailedFit {
                        series: name.clone(),
                        model: model_name.clone(),
                        reason: format!(
                            "point {}: fitting {model_name} to /series/{name}: {e}",
                            p.id
                        ),
                    });
                    continue;
                }
            };
            r.warnings.extend(gaussian.clone());
            fit::write_fit(out.file(), out.target(), &name, &r, &exclude)?;
            records.push(FitRecord::of(&name, &r));
        }
    }
    out.commit()?;
    let json = PointFits {
        point: p.id.clone(),
        gamma: p.gamma,
        seed: p.seed,
        fits: records,
        failed,
    };
    write_atomic(
        &dir.join("fits.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    Ok(())
}

/// The models fitted to `series`: `[fit.per_series]` where it names the series, else those of
/// `[fit] models` that describe it: the tracer models (`tracer3`, `itinerant`, `baldovin`) the
/// blade's `blade`, the collective ones (`ou`, `two-ou`) every other series (`omega`, `omega_i`).
pub fn models_for(f: &crate::config::Fit, series: &str) -> Vec<String> {
    if let Some(m) = f.per_series.get(series) {
        return m.clone();
    }
    let tracer = |m: &str| matches!(m, "tracer3" | "itinerant" | "baldovin");
    f.models
        .iter()
        .filter(|m| tracer(m) == (series == "blade"))
        .cloned()
        .collect()
}

/// `report/summary.json` and `report/summary.md`, the HTML report `report/report.html` (and
/// its Markdown twin `report/report.md`) with the figures in `report/figures/`: see
/// [`crate::report`].
fn report(ws: &Workspace, dir: &Path) -> anyhow::Result<()> {
    crate::report::write_report(&ws.report_sources(), dir)?;
    Ok(())
}

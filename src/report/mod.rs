//! Reports of a workflow: figures (plotters, PNG and SVG), a self-contained HTML page (PNGs
//! embedded as base64 data URIs) and its Markdown twin, and the validation of two engines
//! against each other ([`validate`]).
//!
//! Per point (paper Figs. 2, 3, 5 and 3b, 4):
//! - PSD of each analysed series on log-log axes: what the fits compared, the raw periodogram
//!   of the record (paper convention Eq. 3) merged into log bins with +-1 sigma bars, and every
//!   fitted model as its expectation for the same bins (the expected periodogram of the
//!   record, sampled at the series' step dt, aliasing and the record's leakage included,
//!   physics.md section 3), so that curve and points agree where the model fits;
//! - MSD of Theta = int Omega dt with the model MSD `2 c^T [t A^-1 - A^-2 (I - e^{-A t})] Sigma c`
//!   of the same fits, and the MSDs of the integrals of the filtered Omega_s (one per tau_f),
//!   at lags up to T/10 (beyond, the time-averaged estimate of one record means little).
//!
//! Across the sweep (Figs. 7, 8): the two-OU parameters with +-1 standard-error bars against
//! Gamma beside the paper's Table I collective rows ([`PAPER_COLLECTIVE`]), a Table-I-like
//! table of this run, and AIC/BIC of each model per point.
//!
//! The paper's figures (Figs. 1B, 2/5, 3, 4, 6, 7, 8) and Table I with every paper row beside
//! this run's values: [`figures::paper`], each figure's data in `figures/STEM.json`. Points
//! that differ in anything besides Gamma are separate series there, grouped by their swept
//! values other than Gamma; `[[data]]` sets form the group `data`.

pub mod figures;
mod html;
pub mod observables;
pub mod plot;
pub mod validate;

use crate::config::{LoadedWorkflow, Point};
use crate::fit;
use crate::fit::{FitRecord, PointFits};
use crate::langevin::{self, Model};
use crate::store::write_atomic;
use crate::store::{self, Provenance};
use anyhow::{anyhow, Context, Result};
use plot::{Curve, Figure, Style};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Paper Table I, collective-variable simulation rows without blade (physics.md section 4):
/// (Gamma, tau_1 [s], q_1 [s^-2], tau_2 [s], q_2 [s^-2]).
pub const PAPER_COLLECTIVE: [(f64, f64, f64, f64, f64); 4] = [
    (19.5, 5.8e-3, 1.1e-3, 3.1e4, 1.8e-4),
    (30.6, 1.1e-2, 1.4e-3, 3.9e3, 9.9e-5),
    (39.8, 1.2e-2, 2.0e-3, 1.2e3, 6.1e-6),
    (59.8, 1.4e-2, 3.6e-3, 1.1e3, 5.4e-6),
];

/// Figure size in pixels.
pub const FIG_SIZE: (u32, u32) = (860, 600);

/// What one point contributed: its fits, provenance, run length and the figure files.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PointReport {
    pub fits: PointFits,
    pub provenance: Provenance,
    /// Samples and duration [s] of each analysed series.
    pub run_lengths: BTreeMap<String, (usize, f64)>,
    pub figures: Vec<PathBuf>,
    /// Its series in the paper's figures and Table I (see [`figures::paper::Entry::group`]).
    pub group: String,
    /// A `[[data]]` set rather than a sweep point.
    pub data_set: bool,
}

/// The report of a workflow.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Report {
    pub workflow: String,
    pub workflow_hash: String,
    pub shaker_version: String,
    pub points: Vec<PointReport>,
    pub sweep_figures: Vec<PathBuf>,
    /// The paper's figures ([`figures::paper`]), each with its data in `STEM.json`.
    pub paper_figures: Vec<PathBuf>,
    /// Table I: every paper row beside this run's values, errors and ratios.
    pub table_one: Vec<figures::paper::TableRow>,
    pub html: PathBuf,
    pub markdown: PathBuf,
}

/// Parameter values of a fit record in the model's parameter order.
pub fn ordered_params(model: &dyn Model, r: &FitRecord) -> Result<Vec<f64>> {
    model
        .params()
        .iter()
        .map(|i| {
            r.params
                .get(i.name)
                .copied()
                .ok_or_else(|| anyhow!("fit {}/{}: no parameter {}", r.series, r.model, i.name))
        })
        .collect()
}

fn read_group_vec(file: &hdf5::File, path: &str, what: &Path) -> Result<Vec<f64>> {
    file.dataset(path)
        .and_then(|d| d.read_raw::<f64>())
        .with_context(|| format!("{}: reading {path}", what.display()))
}

/// What the report reads: the workflow (name, file, hash) and, per point, its configuration,
/// its directory (`fits.json`, `analysis.h5`, `run/series.h5`) and whether it is a `[[data]]`
/// set (`workflow::Workspace::report_sources` gives them for a workspace).
pub struct Sources<'a> {
    pub workflow: &'a LoadedWorkflow,
    pub points: Vec<Source<'a>>,
}

/// One point of [`Sources`].
pub struct Source<'a> {
    pub point: &'a Point,
    pub dir: PathBuf,
    pub is_data: bool,
}

/// Build the figures and the HTML/Markdown report of `src` under `dir/report/`; also writes
/// `summary.md` and `summary.json` (the fits of every point, with provenance).
pub fn write_report(src: &Sources, dir: &Path) -> Result<Report> {
    let out = dir.join("report");
    let figdir = out.join("figures");
    std::fs::create_dir_all(&figdir).with_context(|| figdir.display().to_string())?;
    let mut points = Vec::new();
    let mut group_of = BTreeMap::new();
    let mut data_sets = std::collections::BTreeSet::new();
    for source in &src.points {
        let p = source.point;
        group_of.insert(p.id.clone(), group_label(source));
        if source.is_data {
            data_sets.insert(p.id.clone());
        }
        let pdir = source.dir.clone();
        let path = pdir.join("fits.json");
        let text =
            std::fs::read_to_string(&path).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        let fits: PointFits =
            serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", path.display()))?;
        let series_file = pdir.join("run").join(crate::engine::SERIES_FILE);
        let provenance = {
            let f = hdf5::File::open(&series_file)
                .with_context(|| format!("{}: open", series_file.display()))?;
            Provenance::read(&f)
                .with_context(|| format!("{}: provenance", series_file.display()))?
        };
        // The exact seed is the one of fits.json (from the configuration):
        // `store::read_attr_u64` reads through f64, so seeds above 2^53 lose their last digits.
        let provenance = Provenance {
            seed: fits.seed,
            ..provenance
        };
        points.push((pdir, fits, provenance));
    }
    points.sort_by(|a, b| {
        a.1.gamma
            .total_cmp(&b.1.gamma)
            .then(a.1.point.cmp(&b.1.point))
    });
    let entries: Vec<figures::paper::Entry> = points
        .iter()
        .map(|(pdir, fits, _)| figures::paper::Entry {
            id: fits.point.clone(),
            gamma: fits.gamma,
            group: group_of[&fits.point].clone(),
            is_data: data_sets.contains(&fits.point),
            fits: fits.clone(),
            analysis: pdir.join("analysis.h5"),
        })
        .collect();
    let mut reports: Vec<PointReport> = {
        use rayon::prelude::*;
        points
            .into_par_iter()
            .map(|(pdir, fits, provenance)| point_figures(&pdir, fits, provenance, &figdir))
            .collect::<Result<_>>()?
    };
    for (r, e) in reports.iter_mut().zip(&entries) {
        r.group = e.group.clone();
        r.data_set = e.is_data;
    }
    let sweep_figures = sweep_figures(&reports, &figdir)?;
    let paper_figures = figures::paper::write(&figures::paper::all(&entries)?, &figdir, FIG_SIZE)?;
    let table_one = figures::paper::table_one(&entries);
    let mut report = Report {
        workflow: src.workflow.path.display().to_string(),
        workflow_hash: src.workflow.hash(),
        shaker_version: env!("CARGO_PKG_VERSION").to_string(),
        points: reports,
        sweep_figures,
        paper_figures,
        table_one,
        html: out.join("report.html"),
        markdown: out.join("report.md"),
    };
    let name = &src.workflow.workflow.workflow.name;
    let (html, md) = html::render(name, &report, &out)?;
    write_atomic(&report.html, html.as_bytes())?;
    write_atomic(&report.markdown, md.as_bytes())?;
    write_atomic(&out.join("summary.md"), md.as_bytes())?;
    // Figure paths in the JSON are relative to report/.
    let rel = |f: &mut PathBuf| {
        *f = f
            .strip_prefix(&out)
            .map(Path::to_path_buf)
            .unwrap_or_else(|_| f.clone());
    };
    for p in &mut report.points {
        p.figures.iter_mut().for_each(rel);
    }
    report.sweep_figures.iter_mut().for_each(rel);
    report.paper_figures.iter_mut().for_each(rel);
    let json = serde_json::to_string_pretty(&report)?;
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    Ok(report)
}

/// The series a point belongs to in the paper's figures: `data` for a `[[data]]` set, else
/// its swept values other than Gamma (`blade.enabled=true, n_grains=500`, the first part of
/// each dotted path dropped), `sim` without such axes.
fn group_label(source: &Source) -> String {
    let p = source.point;
    if source.is_data {
        return "data".into();
    }
    let parts: Vec<String> = p
        .params
        .iter()
        .filter(|(k, _)| k.as_str() != "drive.gamma")
        .map(|(k, v)| {
            let short = k.split_once('.').map_or(k.as_str(), |(_, r)| r);
            let v = match v {
                toml::Value::String(s) => s.clone(),
                v => v.to_string(),
            };
            format!("{short}={v}")
        })
        .collect();
    if parts.is_empty() {
        "sim".into()
    } else {
        parts.join(", ")
    }
}

/// Log bins per decade of the periodogram in the per-point PSD figures.
const PSD_BINS_PER_DECADE: f64 = 20.0;

/// Figures of one point: PSD and MSD of each analysed series.
fn point_figures(
    pdir: &Path,
    fits: PointFits,
    provenance: Provenance,
    figdir: &Path,
) -> Result<PointReport> {
    let apath = pdir.join("analysis.h5");
    let f = hdf5::File::open(&apath).with_context(|| format!("{}: open", apath.display()))?;
    let mut series: Vec<String> = fits.fits.iter().map(|r| r.series.clone()).collect();
    series.dedup();
    let mut run_lengths = BTreeMap::new();
    let mut figures = Vec::new();
    for name in &series {
        let ds = f
            .dataset(&format!("series/{name}"))
            .with_context(|| format!("{}: /series/{name}", apath.display()))?;
        let dt = store::read_attr_f64(&ds, "dt")
            .ok()
            .flatten()
            .ok_or_else(|| anyhow!("{}: /series/{name} has no dt", apath.display()))?;
        let units = store::read_attr_str(&ds, "units")
            .ok()
            .flatten()
            .unwrap_or_else(|| "rad/s".into());
        let n = ds.size();
        run_lengths.insert(name.clone(), (n, n as f64 * dt));
        let records: Vec<&FitRecord> = fits.fits.iter().filter(|r| &r.series == name).collect();
        // What the fits compared: the Hann-tapered periodogram of the whole series, shown
        // merged into log bins (mean of the ordinates, +-1 sigma = S sqrt(2 / dof) with the
        // correlated ordinates' effective dof, at most S for one ordinate); each model is drawn
        // as its expectation for the same bins (the record's expected periodogram averaged
        // over the bin, as the debiased fit compares), so points and curve agree where the
        // model fits.
        let values = store::read_series(&apath, name)?.values;
        let binned = fit::SpectrumData::periodogram(&values, dt)
            .select(None, None, &[])
            .compress(PSD_BINS_PER_DECADE);
        drop(values);
        let mut points = Curve::new(
            format!("periodogram (fitted), {PSD_BINS_PER_DECADE} bins/decade"),
            binned.f.clone(),
            binned.s.clone(),
            Style::Points,
        );
        points.err = Some(
            binned
                .s
                .iter()
                .zip(&binned.dof)
                .map(|(s, nu)| s * (2.0 / nu.max(2.0)).sqrt())
                .collect(),
        );
        let mut psd = Figure {
            title: format!("{}: PSD of {name} (Gamma = {})", fits.point, fits.gamma),
            xlabel: "f [Hz]".into(),
            ylabel: format!("S(f) [({units})^2/Hz]"),
            logx: true,
            logy: true,
            curves: vec![points],
        };
        // the MSD estimate of a record of length T means something up to T / 10
        let t_max = n as f64 * dt / 10.0;
        let lag = read_group_vec(&f, &format!("msd/{name}/lag"), &apath)?;
        let msd = read_group_vec(&f, &format!("msd/{name}/msd"), &apath)?;
        let keep = lag.iter().take_while(|&&t| t <= t_max).count();
        let (lag, msd) = (lag[..keep].to_vec(), msd[..keep].to_vec());
        let mut msdfig = Figure {
            // the point's name carries Gamma: a longer title is clipped at this width
            title: format!("{}: MSD of Theta from {name}, lags <= T/10", fits.point),
            xlabel: "t [s]".into(),
            ylabel: "<dTheta^2> [rad^2]".into(),
            logx: true,
            logy: true,
            curves: vec![Curve::new(
                "Theta = int Omega dt",
                lag.clone(),
                msd,
                Style::Line,
            )],
        };
        // Filtered Omega_s MSDs, one per tau_f.
        if let Ok(g) = f.group("msd") {
            let prefix = format!("{name}_s");
            let mut names = g.member_names().unwrap_or_default();
            names.sort();
            for m in names.iter().filter(|m| m.starts_with(&prefix)) {
                let l = read_group_vec(&f, &format!("msd/{m}/lag"), &apath)?;
                let v = read_group_vec(&f, &format!("msd/{m}/msd"), &apath)?;
                let keep = l.iter().take_while(|&&t| t <= t_max).count();
                let (l, v) = (l[..keep].to_vec(), v[..keep].to_vec());
                msdfig.curves.push(Curve::new(
                    format!("Omega_s, tau_f = {} s", &m[prefix.len()..]),
                    l,
                    v,
                    Style::Dashed,
                ));
            }
        }
        let tgrid = log_grid(
            lag.get(1).copied().unwrap_or(dt),
            lag.last().copied().unwrap_or(t_max),
            120,
        );
        for r in records {
            let Some(model) = langevin::by_name(&r.model) else {
                continue;
            };
            let p = ordered_params(model.as_ref(), r)?;
            let sde = model
                .build(&p)
                .with_context(|| format!("point {}: model {}", fits.point, r.model))?;
            let c = model.observable();
            let label = format!("{} (AIC {:.1}), expected periodogram", r.model, r.aic);
            let expected = fit::objective::Problem::new(
                model.as_ref(),
                &binned,
                p.clone(),
                vec![],
                fit::Objective::Whittle,
                Some(dt),
                None,
            );
            let ev = expected.evaluator(&sde);
            psd.curves.push(Curve::new(
                label.clone(),
                binned.f.clone(),
                expected.eval_bins(&ev),
                Style::Line,
            ));
            msdfig.curves.push(Curve::new(
                format!("{} model", r.model),
                tgrid.clone(),
                tgrid.iter().map(|&t| sde.msd(c, t)).collect(),
                Style::Line,
            ));
        }
        for (fig, kind) in [(&psd, "psd"), (&msdfig, "msd")] {
            let stem = figdir.join(format!("{}_{name}_{kind}", fits.point));
            fig.render(&stem, FIG_SIZE)?;
            figures.push(plot::with_ext(&stem, "png"));
        }
    }
    Ok(PointReport {
        fits,
        provenance,
        run_lengths,
        figures,
        group: String::new(),
        data_set: false,
    })
}

/// `n` log-spaced values from `lo` to `hi`.
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let (a, b) = (lo.ln(), hi.ln());
    (0..n)
        .map(|i| (a + (b - a) * i as f64 / (n - 1).max(1) as f64).exp())
        .collect()
}

/// Two-OU parameters of the sweep against Gamma beside the paper's (one figure per series and
/// parameter pair: timescales, amplitudes).
fn sweep_figures(points: &[PointReport], figdir: &Path) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut series: Vec<String> = points
        .iter()
        .flat_map(|p| p.fits.fits.iter().map(|r| r.series.clone()))
        .collect();
    series.sort();
    series.dedup();
    for s in &series {
        for (what, names, unit, paper_idx) in [
            ("timescales", ["tau1", "tau2"], "s", [1usize, 3]),
            ("amplitudes", ["q1", "q2"], "s^-2", [2, 4]),
        ] {
            let mut curves = Vec::new();
            for (k, n) in names.iter().enumerate() {
                let (mut x, mut y, mut e) = (vec![], vec![], vec![]);
                for p in points {
                    if let Some(r) = p
                        .fits
                        .fits
                        .iter()
                        .find(|r| &r.series == s && r.model == "two-ou")
                    {
                        if let Some(v) = r.params.get(*n) {
                            x.push(p.fits.gamma);
                            y.push(*v);
                            e.push(r.stderr.get(*n).copied().flatten().unwrap_or(f64::NAN));
                        }
                    }
                }
                if x.is_empty() {
                    continue;
                }
                let mut c = Curve::new(format!("{n}, this run"), x, y, Style::Points);
                c.err = Some(e);
                c.color = Some(2 * k + 1);
                curves.push(c);
                let col = |row: &(f64, f64, f64, f64, f64)| {
                    [row.0, row.1, row.2, row.3, row.4][paper_idx[k]]
                };
                curves.push(Curve::new(
                    format!("{n}, paper Table I"),
                    PAPER_COLLECTIVE.iter().map(|r| r.0).collect(),
                    PAPER_COLLECTIVE.iter().map(col).collect(),
                    Style::Squares,
                ));
                if let Some(last) = curves.last_mut() {
                    last.color = Some(2 * k + 1);
                }
            }
            if curves.is_empty() {
                continue;
            }
            let fig = Figure {
                title: format!("two-OU {what} of {s} vs Gamma"),
                xlabel: "Gamma (peak acceleration / g)".into(),
                ylabel: format!("{} [{unit}]", names.join(", ")),
                logx: false,
                logy: true,
                curves,
            };
            let stem = figdir.join(format!("sweep_{s}_{what}"));
            fig.render(&stem, FIG_SIZE)?;
            out.push(plot::with_ext(&stem, "png"));
        }
    }
    Ok(out)
}

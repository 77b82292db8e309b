//! The paper's figures and Table I from a built workflow, one function per figure, each
//! returning [`PaperFigure`]s whose curves are the data behind the image (also written beside
//! it as `STEM.json`). Points that differ in anything besides Gamma (blade on/off, N, engine,
//! a data set) are separate series, grouped by [`Entry::group`].
//!
//! - Fig. 1B: MSD of the blade's angle and of Theta at one Gamma (the one nearest 39.8);
//! - Figs. 2 and 5: the blade's PSD with the itinerant (Eq. 1), Baldovin (Eq. 5) and tracer3
//!   (Eq. A7) fits, per point;
//! - Fig. 3: the collective PSD at every Gamma with its two-OU fits (Eq. 8b), per group;
//! - Fig. 4: MSDs of Theta and of the integral of Omega_s for each tau_f, per group (one file
//!   per N when N is swept) at the Gamma nearest 39.8;
//! - Fig. 6: tracer3 spectra (Eq. A7) when one pair of parameters changes ([`super::model`]);
//! - Fig. 7: tau_1, q_1, tau_2, q_2 of the collective two-OU fit against Gamma, +-1 s.e.,
//!   Table I's collective rows beside;
//! - Fig. 8: tau, q, alpha, tau_1, q_1 of the tracer3 fit of the blade against Gamma, and q
//!   against the measured var(omega), Table I's tracer rows beside.
//!
//! Model curves are the spectra of the fitted models sampled at the series' step (aliasing
//! included, as in the fit).

use super::model;
use crate::fit::Estimate;
use crate::fit::{FitRecord, PointFits};
use crate::langevin;
use crate::report::ordered_params;
use crate::report::plot::{Curve, Figure, Style};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// One point or data set as the paper's figures see it.
#[derive(Debug, Clone)]
pub struct Entry {
    pub id: String,
    pub gamma: f64,
    /// The series it belongs to: the swept values other than Gamma (`blade.enabled=true`,
    /// `n_grains=500`...), `sim` without such axes, `data` for a `[[data]]` set.
    pub group: String,
    pub is_data: bool,
    pub fits: PointFits,
    /// Its `analysis.h5` (series, spectra, MSDs).
    pub analysis: PathBuf,
}

impl Entry {
    fn fit(&self, series: &str, model: &str) -> Option<&FitRecord> {
        self.fits
            .fits
            .iter()
            .find(|f| f.series == series && f.model == model)
    }
    fn has(&self, series: &str) -> bool {
        self.fits.fits.iter().any(|f| f.series == series)
    }
    fn read(&self, path: &str) -> Result<Vec<f64>> {
        let f = hdf5::File::open(&self.analysis)
            .with_context(|| format!("{}: open", self.analysis.display()))?;
        f.dataset(path)
            .and_then(|d| d.read_raw::<f64>())
            .with_context(|| format!("{}: reading {path}", self.analysis.display()))
    }
    /// Sampling step of /series/NAME.
    fn dt(&self, name: &str) -> Result<f64> {
        let f = hdf5::File::open(&self.analysis)?;
        let ds = f.dataset(&format!("series/{name}"))?;
        crate::store::read_attr_f64(&ds, "dt")?
            .with_context(|| format!("{}: /series/{name} has no dt", self.analysis.display()))
    }
    /// The MSD of `msd/NAME` (from the series `series`' record) as a curve, cut at a tenth of
    /// the record (beyond, an MSD estimate averages fewer than ten independent windows).
    fn msd_curve(&self, name: &str, series: &str, label: String, style: Style) -> Result<Curve> {
        let f = hdf5::File::open(&self.analysis)?;
        let t = f.dataset(&format!("series/{series}"))?.size() as f64 * self.dt(series)?;
        let lag = self.read(&format!("msd/{name}/lag"))?;
        let msd = self.read(&format!("msd/{name}/msd"))?;
        let keep = lag.iter().take_while(|&&l| l <= t / 10.0).count();
        Ok(Curve::new(
            label,
            lag[..keep].to_vec(),
            msd[..keep].to_vec(),
            style,
        ))
    }
    /// Variance of /series/NAME.
    fn variance(&self, name: &str) -> Result<f64> {
        let v = self.read(&format!("series/{name}"))?;
        let n = v.len() as f64;
        let m = v.iter().sum::<f64>() / n;
        Ok(v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n)
    }
}

/// A figure of the paper and the stem (under figures/) it is written to.
#[derive(Debug, Clone)]
pub struct PaperFigure {
    pub stem: String,
    pub figure: Figure,
    /// Further panels drawn beside `figure` in the same image (Fig. 4: one per N).
    pub panels: Vec<Figure>,
}

/// Paper Table I (physics.md section 4): the case, Gamma, and
/// (tau_1, q_1, tau_2, q_2, tau, q, alpha), `None` where the paper gives none.
pub const TABLE_I: [(Case, f64, [Option<f64>; 7]); 11] = {
    use Case::*;
    const N: Option<f64> = None;
    [
        (
            TracerSim,
            19.5,
            [
                Some(9.6e-2),
                Some(5.7e-3),
                Some(1.1e4),
                Some(2.0e-2),
                Some(7.3e-4),
                Some(4.4e-1),
                Some(5.0),
            ],
        ),
        (
            CollBlade,
            19.5,
            [
                Some(5.8e-3),
                Some(1.1e-3),
                Some(1.1e4),
                Some(8.1e-4),
                N,
                N,
                N,
            ],
        ),
        (
            Coll,
            19.5,
            [
                Some(5.8e-3),
                Some(1.1e-3),
                Some(3.1e4),
                Some(1.8e-4),
                N,
                N,
                N,
            ],
        ),
        (
            Coll,
            30.6,
            [
                Some(1.1e-2),
                Some(1.4e-3),
                Some(3.9e3),
                Some(9.9e-5),
                N,
                N,
                N,
            ],
        ),
        (
            Coll,
            39.8,
            [
                Some(1.2e-2),
                Some(2.0e-3),
                Some(1.2e3),
                Some(6.1e-6),
                N,
                N,
                N,
            ],
        ),
        (
            Coll,
            59.8,
            [
                Some(1.4e-2),
                Some(3.6e-3),
                Some(1.1e3),
                Some(5.4e-6),
                N,
                N,
                N,
            ],
        ),
        (
            TracerExp,
            19.5,
            [
                Some(1.03e-1),
                Some(1.0e-3),
                Some(4.6e3),
                Some(4.2e-1),
                Some(2.8e-3),
                Some(4.5e-1),
                Some(6.8),
            ],
        ),
        (
            TracerExp,
            23.0,
            [
                Some(1.06e-1),
                Some(1.1e-3),
                Some(7.0e3),
                Some(5.1e-1),
                Some(2.8e-3),
                Some(5.1e-1),
                Some(5.0),
            ],
        ),
        (
            TracerExp,
            26.8,
            [
                Some(1.09e-1),
                Some(1.2e-3),
                Some(2.0e1),
                Some(4.7e-3),
                Some(3.0e-3),
                Some(6.2e-1),
                Some(3.7),
            ],
        ),
        (
            TracerExp,
            30.6,
            [
                Some(1.10e-1),
                Some(1.4e-3),
                Some(4.0e1),
                Some(3.4e-3),
                Some(3.3e-3),
                Some(7.3e-1),
                Some(2.8),
            ],
        ),
        (
            TracerExp,
            39.8,
            [
                Some(1.11e-1),
                Some(2.0e-3),
                Some(1.1e1),
                Some(2.5e-3),
                Some(4.2e-3),
                Some(9.5e-1),
                Some(2.1),
            ],
        ),
    ]
};

/// Parameter names of Table I's columns (tracer3's names; two-ou has the first four).
pub const TABLE_I_PARAMS: [&str; 7] = ["tau1", "q1", "tau2", "q2", "tau", "q", "alpha"];

/// The kinds of rows of Table I, and which of this run's fits each is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Case {
    /// tracer sim.: tracer3 on the blade series of a simulated point with a blade.
    TracerSim,
    /// coll. var. sim. with blade: two-ou on Omega of a simulated point with a blade.
    CollBlade,
    /// coll. var. sim.: two-ou on Omega of a simulated point without a blade.
    Coll,
    /// tracer exp.: tracer3 on a `[[data]]` blade series.
    TracerExp,
}

impl Case {
    pub fn label(self) -> &'static str {
        match self {
            Case::TracerSim => "tracer sim.",
            Case::CollBlade => "coll. var. sim. with blade",
            Case::Coll => "coll. var. sim.",
            Case::TracerExp => "tracer exp.",
        }
    }
    /// (series, model) of this run compared with the row.
    fn fit_of(self) -> (&'static str, &'static str) {
        match self {
            Case::TracerSim | Case::TracerExp => ("blade", "tracer3"),
            Case::CollBlade | Case::Coll => ("omega", "two-ou"),
        }
    }
    fn matches(self, e: &Entry) -> bool {
        let blade = e.has("blade");
        match self {
            Case::TracerSim | Case::CollBlade => !e.is_data && blade,
            Case::Coll => !e.is_data && !blade,
            Case::TracerExp => e.is_data,
        }
    }
}

/// One cell of the Table I comparison: a paper value beside this run's.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TableRow {
    pub case: String,
    pub gamma: f64,
    pub param: String,
    pub paper: f64,
    /// The point or data set compared, its group, and its value and standard error.
    pub point: Option<String>,
    pub group: Option<String>,
    pub value: Option<f64>,
    pub stderr: Option<f64>,
    /// What the fit says of the value (an interval or a bound where its stderr is not
    /// trustworthy).
    pub estimate: Option<crate::fit::Estimate>,
    /// value / paper.
    pub ratio: Option<f64>,
    /// The fitted series is far from Gaussian ([`crate::fit::is_non_gaussian`]): the error is
    /// a lower bound.
    pub non_gaussian: bool,
}

/// Table I: every paper row and parameter beside each matching point of this run (same case
/// and Gamma to 1e-6), or alone when none matches.
pub fn table_one(entries: &[Entry]) -> Vec<TableRow> {
    let mut rows = vec![];
    for (case, gamma, vals) in TABLE_I {
        let (series, model) = case.fit_of();
        let matched: Vec<(&Entry, &FitRecord)> = entries
            .iter()
            .filter(|e| case.matches(e) && (e.gamma - gamma).abs() <= 1e-6 * gamma)
            .filter_map(|e| e.fit(series, model).map(|f| (e, f)))
            .collect();
        for (k, name) in TABLE_I_PARAMS.iter().enumerate() {
            let Some(paper) = vals[k] else { continue };
            let base = TableRow {
                case: case.label().into(),
                gamma,
                param: (*name).into(),
                paper,
                point: None,
                group: None,
                value: None,
                stderr: None,
                estimate: None,
                ratio: None,
                non_gaussian: false,
            };
            if matched.is_empty() {
                rows.push(base.clone());
            }
            for (e, f) in &matched {
                let value = f.params.get(*name).copied();
                rows.push(TableRow {
                    point: Some(e.id.clone()),
                    group: Some(e.group.clone()),
                    value,
                    stderr: f.stderr.get(*name).copied().flatten(),
                    estimate: f.estimates.get(*name).cloned(),
                    ratio: value.map(|v| v / paper),
                    non_gaussian: crate::fit::is_non_gaussian(&f.warnings),
                    ..base.clone()
                });
            }
        }
    }
    rows
}

/// Groups in order of first appearance.
fn groups(entries: &[Entry]) -> Vec<String> {
    let mut g: Vec<String> = vec![];
    for e in entries {
        if !g.contains(&e.group) {
            g.push(e.group.clone());
        }
    }
    g
}

/// A safe file-name part of a group label.
/// A log-log spectrum figure in the paper's units.
fn psd_figure(title: String, curves: Vec<Curve>) -> Figure {
    Figure {
        title,
        xlabel: "f [Hz]".into(),
        ylabel: "S(f) [rad^2/s]".into(),
        logx: true,
        logy: true,
        curves,
    }
}

fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The fitted model's sampled spectrum on a grid from the spectrum's lowest frequency to
/// Nyquist.
fn model_psd(r: &FitRecord, f: &[f64], dt: f64) -> Result<Option<Curve>> {
    let Some(m) = langevin::by_name(&r.model) else {
        return Ok(None);
    };
    let p = ordered_params(m.as_ref(), r)?;
    let lo = f
        .iter()
        .copied()
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !lo.is_finite() {
        return Ok(None);
    }
    let grid = model::log_grid(lo, 0.5 / dt, 160)?;
    let s = model::spectrum(m.as_ref(), &p, &grid, Some(dt))?;
    Ok(Some(Curve::new(
        format!("{} fit", r.model),
        grid,
        s,
        Style::Line,
    )))
}

/// The entry of a group nearest Gamma = 39.8 that has `series`.
fn nearest_39_8<'a>(entries: &'a [Entry], group: &str, series: &str) -> Option<&'a Entry> {
    entries
        .iter()
        .filter(|e| e.group == group && e.has(series))
        .min_by(|a, b| (a.gamma - 39.8).abs().total_cmp(&(b.gamma - 39.8).abs()))
}

/// Fig. 1B: MSD of the blade's angle and of Theta, per group with a blade, at the Gamma
/// nearest 39.8.
pub fn fig1b(entries: &[Entry]) -> Result<Vec<PaperFigure>> {
    let mut out = vec![];
    for g in groups(entries) {
        let Some(e) = nearest_39_8(entries, &g, "blade") else {
            continue;
        };
        let mut curves = vec![];
        for (s, label) in [("blade", "blade angle"), ("omega", "Theta = int Omega dt")] {
            if e.has(s) {
                curves.push(e.msd_curve(s, s, label.into(), Style::Line)?);
            }
        }
        out.push(PaperFigure {
            stem: format!("fig1b_{}", slug(&g)),
            panels: vec![],
            figure: Figure {
                title: format!("Fig. 1B: MSD, {g}, Gamma = {}", e.gamma),
                xlabel: "t [s]".into(),
                ylabel: "MSD [rad^2]".into(),
                logx: true,
                logy: true,
                curves,
            },
        });
    }
    Ok(out)
}

/// Figs. 2 and 5: the blade's PSD with its itinerant, Baldovin and tracer3 fits, per entry.
pub fn fig2_5(entries: &[Entry]) -> Result<Vec<PaperFigure>> {
    let mut out = vec![];
    for e in entries.iter().filter(|e| e.has("blade")) {
        let f = e.read("spectra/blade/f")?;
        let s = e.read("spectra/blade/S")?;
        let dt = e.dt("blade")?;
        let mut curves = vec![Curve::new("blade PSD", f.clone(), s, Style::Points)];
        for m in ["itinerant", "baldovin", "tracer3"] {
            if let Some(r) = e.fit("blade", m) {
                curves.extend(model_psd(r, &f, dt)?);
            }
        }
        out.push(PaperFigure {
            stem: format!("fig2_5_{}", e.id),
            panels: vec![],
            figure: psd_figure(
                format!(
                    "Figs. 2, 5: blade PSD, {} ({}), Gamma = {}",
                    e.id, e.group, e.gamma
                ),
                curves,
            ),
        });
    }
    Ok(out)
}

/// Fig. 3: the collective PSD (Omega) at every Gamma of a group, with the two-OU fits.
pub fn fig3(entries: &[Entry]) -> Result<Vec<PaperFigure>> {
    let mut out = vec![];
    for g in groups(entries) {
        let mut curves = vec![];
        for (k, e) in entries
            .iter()
            .filter(|e| e.group == g && e.has("omega"))
            .enumerate()
        {
            let f = e.read("spectra/omega/f")?;
            let s = e.read("spectra/omega/S")?;
            let mut c = Curve::new(format!("Gamma = {}", e.gamma), f.clone(), s, Style::Points);
            c.color = Some(k);
            curves.push(c);
            if let Some(r) = e.fit("omega", "two-ou") {
                if let Some(mut m) = model_psd(r, &f, e.dt("omega")?)? {
                    m.label = String::new(); // the line of the points' colour (title)
                    m.color = Some(k);
                    curves.push(m);
                }
            }
        }
        if curves.is_empty() {
            continue;
        }
        out.push(PaperFigure {
            stem: format!("fig3_{}", slug(&g)),
            panels: vec![],
            figure: psd_figure(
                format!("Fig. 3: PSD of Omega, {g} (lines: two-OU fits)"),
                curves,
            ),
        });
    }
    Ok(out)
}

/// A group's label without its `n_grains=...` part (`sim` when nothing else is left), and
/// that part.
fn split_n(group: &str) -> (String, Option<String>) {
    let (n, rest): (Vec<&str>, Vec<&str>) =
        group.split(", ").partition(|p| p.starts_with("n_grains="));
    let rest = if rest.is_empty() {
        "sim".to_string()
    } else {
        rest.join(", ")
    };
    (rest, n.first().map(|s| s.to_string()))
}

/// Fig. 4: MSDs of Theta and of the integrals of Omega_s (each tau_f, lags up to T/10) at the
/// Gamma nearest 39.8, one file per group; when `n_grains` is swept, one file per group of the other axes
/// with one panel per N (as the paper's Fig. 4).
pub fn fig4(entries: &[Entry]) -> Result<Vec<PaperFigure>> {
    let mut by_rest: Vec<(String, Vec<String>)> = vec![];
    for g in groups(entries) {
        let (rest, _) = split_n(&g);
        match by_rest.iter_mut().find(|(r, _)| *r == rest) {
            Some((_, gs)) => gs.push(g),
            None => by_rest.push((rest, vec![g])),
        }
    }
    let mut out = vec![];
    for (rest, gs) in by_rest {
        let mut panels = vec![];
        for g in &gs {
            if let Some(e) = nearest_39_8(entries, g, "omega") {
                panels.push(fig4_panel(e, g)?);
            }
        }
        if panels.is_empty() {
            continue;
        }
        let figure = panels.remove(0);
        let stem = if gs.len() == 1 { &gs[0] } else { &rest };
        out.push(PaperFigure {
            stem: format!("fig4_{}", slug(stem)),
            figure,
            panels,
        });
    }
    Ok(out)
}

/// One panel of Fig. 4: the MSD of Theta and of each Theta_s of entry `e` of group `g`.
fn fig4_panel(e: &Entry, g: &str) -> Result<Figure> {
    let mut curves = vec![e.msd_curve("omega", "omega", "Theta".into(), Style::Line)?];
    let f = hdf5::File::open(&e.analysis)?;
    let mut names = f
        .group("msd")
        .and_then(|g| g.member_names())
        .unwrap_or_default();
    names.sort();
    for m in names.iter().filter(|m| m.starts_with("omega_s")) {
        curves.push(e.msd_curve(
            m,
            "omega",
            format!("Theta_s, tau_f = {} s", &m["omega_s".len()..]),
            Style::Dashed,
        )?);
    }
    Ok(Figure {
        title: format!("Fig. 4: MSD of Theta and Theta_s, {g}, Gamma = {}", e.gamma),
        xlabel: "t [s]".into(),
        ylabel: "MSD [rad^2]".into(),
        logx: true,
        logy: true,
        curves,
    })
}

/// Fig. 6: tracer3 spectra (Eq. A7) from Table I's Gamma = 39.8 experimental row, and with
/// one pair of parameters changed: (tau, alpha) moves the back-scattering peak, (tau1, q1)
/// the valley.
pub fn fig6() -> Result<Vec<PaperFigure>> {
    let m = langevin::by_name("tracer3").expect("tracer3");
    let base = [1.11e-1, 2.0e-3, 1.1e1, 2.5e-3, 4.2e-3, 9.5e-1, 2.1];
    let f = model::log_grid(1e-3, 1e3, 240)?;
    let variants: [(&str, [f64; 7]); 4] = [
        ("Table I, Gamma = 39.8 exp. (base)", base),
        (
            "tau x 2, alpha x 4",
            [
                base[0],
                base[1],
                base[2],
                base[3],
                2.0 * base[4],
                base[5],
                4.0 * base[6],
            ],
        ),
        (
            "tau1 x 5, q1 / 5",
            [
                5.0 * base[0],
                base[1] / 5.0,
                base[2],
                base[3],
                base[4],
                base[5],
                base[6],
            ],
        ),
        (
            "tau1 / 5, q1 x 5",
            [
                base[0] / 5.0,
                5.0 * base[1],
                base[2],
                base[3],
                base[4],
                base[5],
                base[6],
            ],
        ),
    ];
    let mut curves = vec![];
    for (label, p) in variants {
        let s = model::spectrum(m.as_ref(), &p, &f, None)?;
        curves.push(Curve::new(label, f.clone(), s, Style::Line));
    }
    Ok(vec![PaperFigure {
        stem: "fig6_tracer3_shapes".into(),
        panels: vec![],
        figure: psd_figure(
            "Fig. 6: tracer3 spectra (Eq. A7), one pair changed".into(),
            curves,
        ),
    }])
}

/// Fig. `fig_no`: a parameter of (series, model) against Gamma, one point series per group
/// (bars: +-1 s.e. where the curvature error is trustworthy, else the 95 % profile interval),
/// the one-sided 95 % bounds of points where the data do not determine the parameter as
/// triangles (up: lower bound, down: upper bound; a point without any bound is left out, as
/// its value means nothing), and the paper's rows of `cases` as squares; stem
/// `fig<no>_<param>`.
fn param_vs_gamma(
    entries: &[Entry],
    series: &str,
    model_name: &str,
    param: &str,
    unit: &str,
    cases: &[Case],
    fig_no: u8,
) -> Option<PaperFigure> {
    let k = TABLE_I_PARAMS.iter().position(|p| *p == param)?;
    let mut curves = vec![];
    let mut any_fit = false;
    for (ci, g) in groups(entries).iter().enumerate() {
        let (mut x, mut y, mut bars) = (vec![], vec![], vec![]);
        let mut bounds = [(vec![], vec![]), (vec![], vec![])];
        for en in entries.iter().filter(|en| &en.group == g) {
            let Some(r) = en.fit(series, model_name) else {
                continue;
            };
            let Some(&v) = r.params.get(param) else {
                continue;
            };
            any_fit = true;
            let se = r.stderr.get(param).copied().flatten();
            match (r.estimates.get(param), se) {
                (Some(Estimate::Undetermined { lower, upper, .. }), _) => {
                    for (k, b) in [lower, upper].into_iter().enumerate() {
                        if let Some(b) = b {
                            bounds[k].0.push(en.gamma);
                            bounds[k].1.push(*b);
                        }
                    }
                }
                (Some(Estimate::Interval { lo, hi }), _) => {
                    x.push(en.gamma);
                    y.push(v);
                    bars.push([*lo, *hi]);
                }
                (_, se) => {
                    let s = se.unwrap_or(f64::NAN);
                    x.push(en.gamma);
                    y.push(v);
                    bars.push([v - s, v + s]);
                }
            }
        }
        if !x.is_empty() {
            let mut c = Curve::new(format!("{g} (this run)"), x, y, Style::Points);
            c.bars = Some(bars);
            c.color = Some(ci + 1);
            curves.push(c);
        }
        for (k, (bx, by)) in bounds.into_iter().enumerate() {
            if bx.is_empty() {
                continue;
            }
            let (what, style) = if k == 0 {
                ("lower", Style::LowerBound)
            } else {
                ("upper", Style::UpperBound)
            };
            let mut c = Curve::new(
                format!("{g}: undetermined, 95 % {what} bound"),
                bx,
                by,
                style,
            );
            c.color = Some(ci + 1);
            curves.push(c);
        }
    }
    if !any_fit {
        return None;
    }
    for (ci, case) in cases.iter().enumerate() {
        let rows: Vec<(f64, f64)> = TABLE_I
            .iter()
            .filter(|r| r.0 == *case)
            .filter_map(|r| r.2[k].map(|v| (r.1, v)))
            .collect();
        if rows.is_empty() {
            continue;
        }
        let mut c = Curve::new(
            format!("paper: {}", case.label()),
            rows.iter().map(|r| r.0).collect(),
            rows.iter().map(|r| r.1).collect(),
            Style::Squares,
        );
        c.color = Some(ci);
        curves.push(c);
    }
    Some(PaperFigure {
        stem: format!("fig{fig_no}_{param}"),
        panels: vec![],
        figure: Figure {
            title: format!("Fig. {fig_no}: {model_name} {param} of {series} vs Gamma"),
            xlabel: "Gamma".into(),
            ylabel: format!("{param} [{unit}]"),
            logx: false,
            logy: param != "alpha",
            curves,
        },
    })
}

/// Fig. 7: tau_1, q_1, tau_2, q_2 of the two-OU fits of Omega against Gamma.
pub fn fig7(entries: &[Entry]) -> Vec<PaperFigure> {
    [("tau1", "s"), ("q1", "s^-2"), ("tau2", "s"), ("q2", "s^-2")]
        .iter()
        .filter_map(|(p, u)| {
            param_vs_gamma(
                entries,
                "omega",
                "two-ou",
                p,
                u,
                &[Case::Coll, Case::CollBlade],
                7,
            )
        })
        .collect()
}

/// Fig. 8: tau, q, alpha, tau_1, q_1 of the tracer3 fits of the blade against Gamma, and q
/// against the measured var(omega) of the blade (the line q = var beside).
pub fn fig8(entries: &[Entry]) -> Result<Vec<PaperFigure>> {
    let mut out: Vec<PaperFigure> = [
        ("tau", "s"),
        ("q", "s^-2"),
        ("alpha", "s^-1"),
        ("tau1", "s"),
        ("q1", "s^-2"),
    ]
    .iter()
    .filter_map(|(p, u)| {
        param_vs_gamma(
            entries,
            "blade",
            "tracer3",
            p,
            u,
            &[Case::TracerSim, Case::TracerExp],
            8,
        )
    })
    .collect();
    let mut curves = vec![];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for (ci, g) in groups(entries).iter().enumerate() {
        let (mut x, mut y) = (vec![], vec![]);
        for e in entries.iter().filter(|e| &e.group == g) {
            if let Some(q) = e.fit("blade", "tracer3").and_then(|r| r.params.get("q")) {
                let v = e.variance("blade")?;
                lo = lo.min(v.min(*q));
                hi = hi.max(v.max(*q));
                x.push(v);
                y.push(*q);
            }
        }
        if !x.is_empty() {
            let mut c = Curve::new(format!("{g} (this run)"), x, y, Style::Points);
            c.color = Some(ci + 1);
            curves.push(c);
        }
    }
    if !curves.is_empty() {
        curves.push(Curve::new(
            "q = var(omega)",
            vec![lo, hi],
            vec![lo, hi],
            Style::Dashed,
        ));
        out.push(PaperFigure {
            stem: "fig8_q_vs_var".into(),
            panels: vec![],
            figure: Figure {
                title: "Fig. 8: tracer3 q vs the measured var(omega)".into(),
                xlabel: "var(omega) [s^-2]".into(),
                ylabel: "q [s^-2]".into(),
                logx: true,
                logy: true,
                curves,
            },
        });
    }
    Ok(out)
}

/// Every paper figure of `entries`.
pub fn all(entries: &[Entry]) -> Result<Vec<PaperFigure>> {
    let mut out = fig1b(entries)?;
    out.extend(fig2_5(entries)?);
    out.extend(fig3(entries)?);
    out.extend(fig4(entries)?);
    out.extend(fig6()?);
    out.extend(fig7(entries));
    out.extend(fig8(entries)?);
    Ok(out)
}

/// The data behind a paper figure: [`sidecar`] of its figure, with `panels` (the same for each
/// further panel) where it has them.
pub fn paper_sidecar(f: &PaperFigure) -> serde_json::Value {
    let mut v = sidecar(&f.figure);
    if !f.panels.is_empty() {
        v["panels"] = f.panels.iter().map(sidecar).collect();
    }
    v
}

/// The data behind a figure: its title, axes and every curve (label, x, y, err).
pub fn sidecar(fig: &Figure) -> serde_json::Value {
    serde_json::json!({
        "title": fig.title,
        "xlabel": fig.xlabel,
        "ylabel": fig.ylabel,
        "curves": fig.curves.iter().map(|c| serde_json::json!({
            "label": c.label,
            "x": c.x,
            "y": c.y,
            "err": c.err,
            "bars": c.bars,
            "style": format!("{:?}", c.style),
        })).collect::<Vec<_>>(),
    })
}

/// Render each figure (PNG, SVG) under `figdir` with its `STEM.json`; the PNG paths.
pub fn write(figs: &[PaperFigure], figdir: &Path, size: (u32, u32)) -> Result<Vec<PathBuf>> {
    let mut out = vec![];
    for f in figs {
        let stem = figdir.join(&f.stem);
        let panels: Vec<&Figure> = std::iter::once(&f.figure).chain(&f.panels).collect();
        crate::report::plot::render_panels(&panels, &stem, size)?;
        let json = serde_json::to_string_pretty(&paper_sidecar(f))?;
        crate::store::write_atomic(
            &crate::report::plot::with_ext(&stem, "json"),
            json.as_bytes(),
        )?;
        out.push(crate::report::plot::with_ext(&stem, "png"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn fig4_groups_by_the_axes_other_than_n() {
        assert_eq!(
            super::split_n("n_grains=500, blade.enabled=true"),
            (
                "blade.enabled=true".to_string(),
                Some("n_grains=500".to_string())
            )
        );
        assert_eq!(
            super::split_n("n_grains=2600"),
            ("sim".to_string(), Some("n_grains=2600".to_string()))
        );
        assert_eq!(
            super::split_n("blade.enabled=false"),
            ("blade.enabled=false".to_string(), None)
        );
    }
}

//! HTML (self-contained: PNGs as base64 data URIs) and Markdown (figures linked) of a
//! [`Report`], from one list of blocks so the two never drift apart.

use super::{PointReport, Report, PAPER_COLLECTIVE};
use anyhow::{Context, Result};
use std::path::Path;

/// Standard base64 (RFC 4648, with padding).
pub fn base64(data: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(data.len().div_ceil(3) * 4);
    for ch in data.chunks(3) {
        let b = [ch[0], *ch.get(1).unwrap_or(&0), *ch.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= ch.len() {
                s.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// A piece of the report.
enum Block {
    Heading(usize, String),
    Para(String),
    Table(Vec<String>, Vec<Vec<String>>),
    /// A PNG path (relative to report/ in Markdown, embedded in HTML).
    Image(std::path::PathBuf),
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn num(v: f64) -> String {
    format!("{v:.3e}")
}

/// Parameter `n` of a fit: `value ± s.e.` only where the error is trustworthy, else the value
/// with its 95 % profile interval, or `undetermined` with its one-sided bound (`held` when
/// the fit held it).
fn with_err(f: &crate::fit::FitRecord, n: &str) -> String {
    f.params.get(n).map_or_else(String::new, |&v| {
        estimate_cell(
            v,
            f.estimates.get(n),
            f.stderr.get(n).copied(),
            crate::fit::is_non_gaussian(&f.warnings),
        )
    })
}

/// A fitted value as the data support it: `x ± e` only with a trustworthy error, else its
/// profile interval, its bound, or "(no error)"; `stderr` is the record's entry (`None`: held).
/// For a series far from Gaussian the error is a lower bound (`x (s.e. ≥ e, non-Gaussian)`)
/// and the interval too narrow.
fn estimate_cell(
    v: f64,
    estimate: Option<&crate::fit::Estimate>,
    stderr: Option<Option<f64>>,
    non_gaussian: bool,
) -> String {
    use crate::fit::Estimate;
    let narrow = if non_gaussian {
        ", too narrow: non-Gaussian"
    } else {
        ""
    };
    match (estimate, stderr) {
        (Some(Estimate::Interval { lo, hi }), _) => {
            format!("{} (95%: {}..{}{narrow})", num(v), num(*lo), num(*hi))
        }
        (Some(e @ Estimate::Undetermined { .. }), _) => format!("{} ({})", num(v), e.describe()),
        (_, Some(Some(e))) => error_cell(v, e, non_gaussian),
        (_, Some(None)) => format!("{} (no error)", num(v)),
        (_, None) => format!("{} (held)", num(v)),
    }
}

/// `x ± e`, or `x (s.e. ≥ e, non-Gaussian)` where `e` is only a lower bound.
fn error_cell(v: f64, e: f64, non_gaussian: bool) -> String {
    if non_gaussian {
        format!("{} (s.e. ≥ {e:.1e}, non-Gaussian)", num(v))
    } else {
        format!("{} ± {e:.1e}", num(v))
    }
}

fn blocks(name: &str, r: &Report) -> Vec<Block> {
    use Block::*;
    let mut b = vec![
        Heading(1, format!("{name}: spectra, MSDs and Langevin fits")),
        Para(format!(
            "Made from workflow `{}` (hash {}), shaker {}, {} point(s). Model curves are the spectra of the fitted models sampled at the series' step dt (aliasing included, as in the fit) and their MSDs of Theta.",
            r.workflow,
            r.workflow_hash,
            r.shaker_version,
            r.points.len()
        )),
        Heading(2, "Provenance".into()),
    ];
    let mut rows = Vec::new();
    for p in &r.points {
        let lengths: Vec<String> = p
            .run_lengths
            .iter()
            .map(|(s, (n, t))| format!("{s}: {n} samples, {t:.4} s"))
            .collect();
        rows.push(vec![
            p.fits.point.clone(),
            p.fits.gamma.to_string(),
            if p.data_set {
                format!("{} (data set)", p.group)
            } else {
                p.group.clone()
            },
            format!("{} {}", p.provenance.engine, p.provenance.engine_version),
            p.provenance.seed.to_string(),
            lengths.join("; "),
            p.provenance.config_hash.chars().take(16).collect(),
            p.provenance.created.clone(),
        ]);
    }
    b.push(Table(
        [
            "point",
            "Gamma",
            "group",
            "engine",
            "seed",
            "run length",
            "config hash",
            "run created",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    // Table I of this run: two-OU per series.
    let mut series: Vec<String> = r
        .points
        .iter()
        .flat_map(|p| p.fits.fits.iter().map(|f| f.series.clone()))
        .collect();
    series.sort();
    series.dedup();
    let t1 = ["tau1", "q1", "tau2", "q2"];
    // points that differ in more than Gamma (blade on and off at one Gamma) need their group
    // in the row's name, or two rows read alike
    let mut groups: Vec<&str> = r.points.iter().map(|p| p.group.as_str()).collect();
    groups.sort_unstable();
    groups.dedup();
    let case = |p: &PointReport, s: &str| {
        if groups.len() > 1 {
            format!("Gamma={} {s} (this run, {})", p.fits.gamma, p.group)
        } else {
            format!("Gamma={} {s} (this run)", p.fits.gamma)
        }
    };
    for s in &series {
        let rows: Vec<Vec<String>> = r
            .points
            .iter()
            .filter_map(|p| {
                let f = p
                    .fits
                    .fits
                    .iter()
                    .find(|f| &f.series == s && f.model == "two-ou")?;
                let mut row = vec![case(p, s)];
                row.extend(t1.iter().map(|n| with_err(f, n)));
                Some(row)
            })
            .collect();
        if !rows.is_empty() {
            b.push(Heading(
                2,
                format!("Table I of this run: two-OU fits of {s}"),
            ));
            b.push(Table(
                ["case", "tau_1 [s]", "q_1 [s^-2]", "tau_2 [s]", "q_2 [s^-2]"]
                    .map(String::from)
                    .to_vec(),
                rows,
            ));
        }
    }
    b.push(Heading(
        2,
        "Paper, Table I (collective variable, simulation)".into(),
    ));
    b.push(Table(
        ["case", "tau_1 [s]", "q_1 [s^-2]", "tau_2 [s]", "q_2 [s^-2]"]
            .map(String::from)
            .to_vec(),
        PAPER_COLLECTIVE
            .iter()
            .map(|p| {
                vec![
                    format!("Gamma={} coll. var. sim.", p.0),
                    num(p.1),
                    num(p.2),
                    num(p.3),
                    num(p.4),
                ]
            })
            .collect(),
    ));
    b.push(Heading(2, "Across the sweep".into()));
    for f in &r.sweep_figures {
        b.push(Image(f.clone()));
    }
    b.push(Heading(2, "Table I: the paper beside this run".into()));
    b.push(Para("Tracer rows: tracer3 fits of the blade series (alpha the rate of Eq. A7; the dimensionless coupling of Eq. 17c is alpha tau1); collective rows: two-OU fits of Omega. Points differing in anything besides Gamma are listed by their group. Empty cells: no point of this run at that case and Gamma.".into()));
    b.push(Table(
        [
            "case",
            "Gamma",
            "parameter",
            "paper",
            "point",
            "group",
            "this run ± s.e.",
            "ratio run/paper",
        ]
        .map(String::from)
        .to_vec(),
        r.table_one
            .iter()
            .map(|t| {
                vec![
                    t.case.clone(),
                    t.gamma.to_string(),
                    t.param.clone(),
                    num(t.paper),
                    t.point.clone().unwrap_or_default(),
                    t.group.clone().unwrap_or_default(),
                    t.value
                        .map(|v| {
                            estimate_cell(v, t.estimate.as_ref(), Some(t.stderr), t.non_gaussian)
                        })
                        .unwrap_or_default(),
                    t.ratio.map(|v| format!("{v:.3}")).unwrap_or_default(),
                ]
            })
            .collect(),
    ));
    b.push(Heading(2, "The paper's figures".into()));
    b.push(Para("Each figure's data (every curve's label, x, y and errors) is in figures/STEM.json beside it.".into()));
    for f in &r.paper_figures {
        b.push(Image(f.clone()));
    }
    b.push(Heading(
        2,
        "Model comparison (AIC / BIC; lower is better)".into(),
    ));
    let mut models: Vec<(String, String)> = r
        .points
        .iter()
        .flat_map(|p| {
            p.fits
                .fits
                .iter()
                .map(|f| (f.series.clone(), f.model.clone()))
        })
        .collect();
    models.sort();
    models.dedup();
    let mut head = vec!["point".to_string(), "Gamma".into()];
    head.extend(models.iter().map(|(s, m)| format!("{s}/{m} AIC / BIC")));
    head.push("best (AIC)".into());
    let rows = r
        .points
        .iter()
        .map(|p| {
            let mut row = vec![p.fits.point.clone(), p.fits.gamma.to_string()];
            for (s, m) in &models {
                row.push(
                    p.fits
                        .fits
                        .iter()
                        .find(|f| &f.series == s && &f.model == m)
                        .map(|f| format!("{:.1} / {:.1}", f.aic, f.bic))
                        .unwrap_or_default(),
                );
            }
            let best: Vec<String> = series
                .iter()
                .filter_map(|s| {
                    p.fits
                        .fits
                        .iter()
                        .filter(|f| &f.series == s)
                        .min_by(|a, b| a.aic.total_cmp(&b.aic))
                        .map(|f| format!("{s}: {}", f.model))
                })
                .collect();
            row.push(best.join(", "));
            row
        })
        .collect();
    b.push(Table(head, rows));
    b.push(Heading(2, "All fits".into()));
    let mut rows = Vec::new();
    for p in &r.points {
        for f in &p.fits.fits {
            let mut params: Vec<String> = f
                .params
                .keys()
                .map(|n| format!("{n} = {}", with_err(f, n)))
                .collect();
            // combinations (q2/tau2; alpha_17c = alpha tau1, the Eq. 17c reading of the
            // tracer coupling, beside alpha, the rate of Eq. A7)
            let non_gaussian = crate::fit::is_non_gaussian(&f.warnings);
            params.extend(f.derived.iter().map(|d| {
                let v = d
                    .stderr
                    .map_or(format!("{} (no error)", num(d.value)), |e| {
                        error_cell(d.value, e, non_gaussian)
                    });
                format!("{} = {v}", d.name)
            }));
            let mut state = if f.converged {
                "converged".to_string()
            } else {
                "NOT converged".to_string()
            };
            for w in &f.warnings {
                state += &format!("; {w}");
            }
            rows.push(vec![
                p.fits.point.clone(),
                f.series.clone(),
                f.model.clone(),
                params.join(", "),
                format!("{} {:.4e}", f.objective, f.objective_value),
                format!("{:.1}..{:.1}", f.fmin, f.fmax),
                state,
            ]);
        }
        for f in &p.fits.failed {
            rows.push(vec![
                p.fits.point.clone(),
                f.series.clone(),
                f.model.clone(),
                format!("fit failed: {}", f.reason),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    b.push(Table(
        [
            "point",
            "series",
            "model",
            "parameters (± s.e. where trustworthy; alpha is the Eq. A7 rate)",
            "objective",
            "band [Hz]",
            "convergence, warnings",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    ));
    for p in &r.points {
        b.push(Heading(
            2,
            format!("Point {} (Gamma = {})", p.fits.point, p.fits.gamma),
        ));
        for f in &p.figures {
            b.push(Image(f.clone()));
        }
    }
    b
}

/// The HTML page and the Markdown twin. Figures are read from disk for embedding.
pub fn render(name: &str, r: &Report, out: &Path) -> Result<(String, String)> {
    let mut html = String::from(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>shaker report</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #999;padding:3px 8px;font-size:90%}img{max-width:100%}</style></head><body>\n",
    );
    let mut md = String::new();
    for b in blocks(name, r) {
        match b {
            Block::Heading(l, t) => {
                html += &format!("<h{l}>{}</h{l}>\n", esc(&t));
                md += &format!("\n{} {t}\n\n", "#".repeat(l));
            }
            Block::Para(t) => {
                html += &format!("<p>{}</p>\n", esc(&t));
                md += &format!("{t}\n");
            }
            Block::Table(head, rows) => {
                html += "<table><tr>";
                for h in &head {
                    html += &format!("<th>{}</th>", esc(h));
                }
                html += "</tr>\n";
                // a `|` inside a cell would split it into two Markdown columns
                let cells = |v: &[String]| {
                    v.iter()
                        .map(|c| c.replace('|', "\\|"))
                        .collect::<Vec<_>>()
                        .join(" | ")
                };
                md += &format!("| {} |\n|{}\n", cells(&head), "---|".repeat(head.len()));
                for row in rows {
                    html += "<tr>";
                    for c in &row {
                        html += &format!("<td>{}</td>", esc(c));
                    }
                    html += "</tr>\n";
                    debug_assert_eq!(
                        row.len(),
                        head.len(),
                        "a row of {} cells under {} columns",
                        row.len(),
                        head.len()
                    );
                    md += &format!("| {} |\n", cells(&row));
                }
                html += "</table>\n";
            }
            Block::Image(p) => {
                let bytes =
                    std::fs::read(&p).with_context(|| format!("{}: read figure", p.display()))?;
                let rel = p.strip_prefix(out).unwrap_or(&p).display().to_string();
                html += &format!(
                    "<p><img alt=\"{}\" src=\"data:image/png;base64,{}\"></p>\n",
                    esc(&rel),
                    base64(&bytes)
                );
                md += &format!(
                    "\n![{rel}]({rel}) ([svg]({}))\n",
                    Path::new(&rel).with_extension("svg").display()
                );
            }
        }
    }
    html += "</body></html>\n";
    Ok((html, md))
}

#[cfg(test)]
mod tests {
    use crate::fit::Estimate;

    /// `x ± e` only where e is trustworthy: a non-Gaussian series's error is a lower bound and
    /// its interval too narrow, whatever kind of estimate the fit gave.
    #[test]
    fn non_gaussian_errors_are_printed_as_lower_bounds() {
        let se = Estimate::Stderr { stderr: 1e-4 };
        let cell = |e: &Estimate, ng| super::estimate_cell(4.68e-3, Some(e), Some(Some(1e-4)), ng);
        assert_eq!(cell(&se, false), "4.680e-3 ± 1.0e-4");
        assert_eq!(cell(&se, true), "4.680e-3 (s.e. ≥ 1.0e-4, non-Gaussian)");
        let iv = Estimate::Interval { lo: 4e-3, hi: 5e-3 };
        assert_eq!(cell(&iv, false), "4.680e-3 (95%: 4.000e-3..5.000e-3)");
        assert!(cell(&iv, true).ends_with("too narrow: non-Gaussian)"));
        assert!(!cell(&se, true).contains('±') && !cell(&iv, true).contains('±'));
        assert_eq!(se.describe_for(true), "s.e. >= 1.000e-4 (non-Gaussian)");
        assert_eq!(se.describe_for(false), se.describe());
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(i.as_bytes()), o);
        }
    }
}

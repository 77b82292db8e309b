//! Validation of one engine against another: contact-level checks (the engine audit,
//! [`crate::audit`]) and bulk statistics of the same small vibrated bed run by both.
//!
//! Bulk statistics of a series x (Omega, Omega_I), each with a statistical error from
//! `K` = [`BLOCKS`] non-overlapping blocks (block estimate spread / sqrt(K)):
//! - variance `<(x - <x>)^2>`;
//! - PSD ratio in a low and a high band: the band power `P = sum S(f) df` over the
//!   periodograms of the blocks (paper convention Eq. 3), ratio `P_a / P_b` with its error
//!   from the two relative errors in quadrature;
//! - MSD of Theta = int x dt at the lag `T_block / 4`.
//!
//! Rule: a check passes when `|a - b| <= Z sqrt(se_a^2 + se_b^2)` (`Z` = [`Z_TOL`], i.e. a
//! 3-sigma band; the ratio passes when `|P_a/P_b - 1|` is within `Z` times its error).
//! Kinetic energy and bed height are not in the engines' series files (only omega, omega_i,
//! z_wall are), so they are reported as not available.

use crate::audit::Check;
use crate::spectra::{periodogram, PeriodogramOpts};

/// Number of blocks for the statistical errors.
pub const BLOCKS: usize = 8;
/// Width of the pass band in standard errors.
pub const Z_TOL: f64 = 3.0;

/// Mean and standard error of per-block estimates.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let k = v.len() as f64;
    let m = v.iter().sum::<f64>() / k;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1.0);
    (m, (var / k).sqrt())
}

/// Per-block estimates of one statistic.
fn per_block(x: &[f64], f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    let n = x.len() / BLOCKS;
    (0..BLOCKS).map(|k| f(&x[k * n..(k + 1) * n])).collect()
}

fn variance(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n
}

/// Band power `sum S df` of the block periodogram between `lo` and `hi` [Hz].
fn band_power(x: &[f64], dt: f64, lo: f64, hi: f64) -> f64 {
    let s = periodogram(x, dt, &PeriodogramOpts::raw());
    let df = 1.0 / (x.len() as f64 * dt);
    s.f.iter()
        .zip(&s.s)
        .filter(|(f, _)| **f >= lo && **f < hi)
        .map(|(_, v)| v * df)
        .sum()
}

fn msd_at(x: &[f64], dt: f64, lag: usize) -> f64 {
    let theta = crate::series::theta(x, dt);
    crate::spectra::msd_fft(&theta, lag)[lag]
}

/// Bulk checks of series `name` from engine `a` against engine `b`, both sampled at `dt`.
/// Errors when a series is too short for [`BLOCKS`] blocks of 16 samples.
pub fn bulk_checks(name: &str, a: &[f64], b: &[f64], dt: f64) -> anyhow::Result<Vec<Check>> {
    let n = a.len().min(b.len()) / BLOCKS;
    anyhow::ensure!(
        n >= 16,
        "series {name}: {} samples are too few for {BLOCKS} blocks of 16",
        a.len().min(b.len())
    );
    let (a, b) = (&a[..n * BLOCKS], &b[..n * BLOCKS]);
    let two = |f: &dyn Fn(&[f64]) -> f64| (mean_se(&per_block(a, f)), mean_se(&per_block(b, f)));
    let diff = |label: String,
                unit: &str,
                ((ma, sa), (mb, sb)): ((f64, f64), (f64, f64)),
                what: &str| {
        let tol = Z_TOL * (sa * sa + sb * sb).sqrt();
        Check::new(label, ma - mb, 0.0, tol, unit)
            .detail(format!("a = {ma:.4e} ± {sa:.1e}, b = {mb:.4e} ± {sb:.1e} ({what})"))
            .meaning("the two engines do not produce the same bulk dynamics of the bed within the statistical error")
    };
    let mut out = vec![diff(
        format!("bulk/{name}/variance"),
        "(rad/s)^2",
        two(&variance),
        "block means",
    )];
    let fnyq = 0.5 / dt;
    let f0 = 1.0 / (n as f64 * dt);
    let split = (f0 * fnyq).sqrt();
    for (band, lo, hi) in [("low", f0, split), ("high", split, fnyq)] {
        let ((pa, sa), (pb, sb)) = two(&|x| band_power(x, dt, lo, hi));
        let ratio = pa / pb;
        let se = ratio * ((sa / pa).powi(2) + (sb / pb).powi(2)).sqrt();
        out.push(
            Check::new(format!("bulk/{name}/psd-ratio-{band}"), ratio, 1.0, Z_TOL * se, "1")
                .detail(format!("band {lo:.1}..{hi:.1} Hz; P_a = {pa:.3e} ± {sa:.1e}, P_b = {pb:.3e} ± {sb:.1e}; ratio ± {se:.2e}"))
                .meaning("the engines' spectra of the collective rotation differ beyond their confidence band"),
        );
    }
    let lag = (n / 4).max(1);
    out.push(diff(
        format!("bulk/{name}/msd@{:.3e}s", lag as f64 * dt),
        "rad^2",
        two(&|x| msd_at(x, dt, lag)),
        "MSD of Theta per block",
    ));
    Ok(out)
}

/// Contact-level check of the deck LAMMPS actually ran: the effective Hertz modulus of every
/// `fix ... wall/gran ... hertz/material E_pass ...` line against the grain-grain value
/// `E* = E / (2 (1 - nu^2))` (walls of the grains' material). The stock build uses
/// `E_pass / (2 (1 - nu))` for walls (PITFALLS item 1), the patched build `E_pass / (2 (1 - nu^2))`.
/// Tolerance: 1e-9 relative (the deck prints 17 digits).
pub fn deck_wall_checks(
    deck: &str,
    deck_name: &str,
    young: f64,
    nu: f64,
    patched_binary: bool,
) -> Vec<Check> {
    let expected = young / (2.0 * (1.0 - nu * nu));
    deck.lines()
        .filter(|l| l.trim_start().starts_with("fix") && l.contains("wall/gran"))
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            let k = w.iter().position(|t| *t == "hertz/material")?;
            let e_pass: f64 = w.get(k + 1)?.parse().ok()?;
            let e_star = if patched_binary { e_pass / (2.0 * (1.0 - nu * nu)) } else { e_pass / (2.0 * (1.0 - nu)) };
            Some(
                Check::new(format!("deck/{}/wall-modulus", w.get(1).unwrap_or(&"?")), e_star, expected, 1e-9 * expected, "Pa")
                    .detail(format!(
                        "{deck_name}: E passed = {e_pass:.6e}, {} build: wall E* = {e_star:.6e}, grains E/(2(1-nu^2)) = {expected:.6e}",
                        if patched_binary { "patched" } else { "stock" }
                    ))
                    .meaning(crate::audit::MEANING_WALL_MODULUS),
            )
        })
        .collect()
}

/// Audit checks of stock LAMMPS that the workflow's deck does not depend on or works around:
/// reported, not gated (pair styles other than `granular`, the raw-E wall overlap, whose
/// workaround [`deck_wall_checks`] checks on the deck itself).
fn informational(name: &str, patched_binary: bool) -> bool {
    let n = name.strip_prefix("audit/lammps/").unwrap_or("");
    !patched_binary
        && (n.starts_with("angmom/gran/")
            || n == "wall/static-overlap"
            || n == "wall/torque-lever-arm")
}

/// Options of [`validate`].
#[derive(Debug, Clone, Default)]
pub struct ValidateOptions {
    /// Inject a disagreement: give the stock LAMMPS walls the grains' modulus E instead of the
    /// E / (1 + nu) workaround (PITFALLS item 1), so its walls are (1 + nu) times too stiff.
    pub inject_wall_modulus: bool,
    /// Skip the contact-level audit (bulk statistics only).
    pub skip_audit: bool,
}

/// Outcome of [`validate`]: every check, and the report files written.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Validation {
    pub point: String,
    pub engines: Vec<String>,
    pub checks: Vec<Check>,
    /// Audit checks shown but not gated (see [`informational`]); a stock-build defect the deck
    /// does not work around (the wall torque lever arm) is listed here too, with its meaning.
    pub informational: Vec<Check>,
    pub not_available: Vec<String>,
    pub markdown: std::path::PathBuf,
    pub json: std::path::PathBuf,
}

impl Validation {
    pub fn pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
}

/// Run the first (lowest-Gamma) point of `ws` with the native DEM and with LAMMPS (the
/// workflow's `[engines] lammps`) under `ws.dir/validate/`, compare the bulk statistics of
/// every analysed series, and run the engine audit of both; write `validate/validate.{md,json}`.
pub fn validate(
    ws: &crate::workflow::Workspace,
    opts: &ValidateOptions,
) -> anyhow::Result<Validation> {
    use crate::config::EngineKind;
    use crate::engine::{Engine, RunOptions};
    use anyhow::Context;
    let p = ws
        .points
        .iter()
        .min_by(|a, b| a.gamma.total_cmp(&b.gamma))
        .ok_or_else(|| anyhow::anyhow!("{}: no points", ws.workflow.path.display()))?;
    let out = ws.dir.join("validate");
    let ropts = RunOptions {
        progress: true,
        resume: false,
    };
    let mut lmp = crate::engine::lammps::Lammps::new(&ws.workflow.workflow.engines);
    if opts.inject_wall_modulus {
        lmp.deck.patched_walls = true;
    }
    let engines: [(EngineKind, Box<dyn Engine>); 2] = [
        (EngineKind::Native, Box::new(crate::engine::native::Native)),
        (EngineKind::Lammps, Box::new(lmp.clone())),
    ];
    let mut files = Vec::new();
    let mut names = Vec::new();
    for (kind, eng) in &engines {
        let mut q = p.clone();
        q.config.run.engine = *kind;
        let dir = out.join(eng.name());
        if dir.exists() {
            std::fs::remove_dir_all(&dir).with_context(|| dir.display().to_string())?;
        }
        let r = eng
            .run(&ws.workflow, &q, &dir, &ropts)
            .with_context(|| format!("validate: running {} on point {}", eng.name(), p.id))?;
        names.push(format!("{} {}", r.engine, r.engine_version));
        files.push(r.series_file);
    }
    let patched_binary = lmp.lmp == "patched";
    let mut checks = Vec::new();
    let mut info = Vec::new();
    let deck_path = out.join("lammps").join("in.model");
    let deck = std::fs::read_to_string(&deck_path)
        .with_context(|| format!("{}: read", deck_path.display()))?;
    let g = &p.config.system.grains;
    let wall = deck_wall_checks(
        &deck,
        &deck_path.display().to_string(),
        g.young_modulus,
        g.poisson_ratio,
        patched_binary,
    );
    anyhow::ensure!(
        !wall.is_empty(),
        "{}: no wall/gran hertz/material line",
        deck_path.display()
    );
    checks.extend(wall);
    for name in &p.config.analysis.series {
        let (Ok(a), Ok(b)) = (
            crate::store::read_series(&files[0], name),
            crate::store::read_series(&files[1], name),
        ) else {
            continue;
        };
        anyhow::ensure!(
            (a.meta.dt - b.meta.dt).abs() <= 1e-9 * a.meta.dt,
            "series {name}: sampling steps differ ({} vs {})",
            a.meta.dt,
            b.meta.dt
        );
        checks.extend(bulk_checks(name, &a.values, &b.values, a.meta.dt)?);
    }
    if !opts.skip_audit {
        let work = crate::audit::Workdir::new(Some(&out.join("audit")))?;
        for c in crate::audit::run(&crate::audit::Target::Native, &work.path)? {
            checks.push(Check {
                name: format!("audit/native/{}", c.name),
                ..c
            });
        }
        let bin = crate::engine::patched::resolve_lammps_binary(&lmp.lmp)?;
        for c in crate::audit::run(&crate::audit::Target::Lammps(bin), &work.path)? {
            let c = Check {
                name: format!("audit/lammps/{}", c.name),
                ..c
            };
            if informational(&c.name, patched_binary) {
                info.push(c);
            } else {
                checks.push(c);
            }
        }
    }
    let not_available = vec![
        "kinetic energy: not in the engines' series.h5 (omega, omega_i, z_wall only)".to_string(),
        "bed height: not in the engines' series.h5".to_string(),
        "LIGGGHTS: no engine in this build".to_string(),
    ];
    let md_path = out.join("validate.md");
    let json_path = out.join("validate.json");
    let v = Validation {
        point: p.id.clone(),
        engines: names,
        checks,
        informational: info,
        not_available,
        markdown: md_path.clone(),
        json: json_path.clone(),
    };
    let md = format!(
        "# Validation: {} vs {}\n\nworkflow `{}` (hash {}), point {} (Gamma = {}, seed {}), engines' series in `{}`.\n\nRule: bulk checks pass when |a - b| <= {Z_TOL} sqrt(se_a^2 + se_b^2), se from {BLOCKS} blocks; audit checks as in `shaker engine audit`; deck checks 1e-9 relative.{}\n\n```\n{}```\n\nReported, not gated (stock-build defects the deck does not use or works around):\n\n```\n{}```\n\nNot compared:\n{}\n",
        v.engines[0],
        v.engines[1],
        ws.workflow.path.display(),
        ws.workflow.hash(),
        p.id,
        p.gamma,
        p.seed,
        out.display(),
        if opts.inject_wall_modulus { "\n\nINJECTED: LAMMPS walls given E instead of E/(1+nu)." } else { "" },
        crate::audit::table(&v.checks),
        crate::audit::table(&v.informational),
        v.not_available.iter().map(|s| format!("- {s}")).collect::<Vec<_>>().join("\n")
    );
    crate::workflow::write_atomic(&md_path, md.as_bytes())?;
    crate::workflow::write_atomic(&json_path, serde_json::to_string_pretty(&v)?.as_bytes())?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// AR(1) (sampled OU) series of standard deviation `sd`.
    fn ar1(n: usize, phi: f64, sd: f64, seed: u64) -> Vec<f64> {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let g = Normal::new(0.0, sd * (1.0 - phi * phi).sqrt()).unwrap();
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x = phi * x + g.sample(&mut rng);
                x
            })
            .collect()
    }

    #[test]
    fn same_process_passes_scaled_process_fails() {
        let dt = 1e-4;
        let a = ar1(16_000, 0.9, 1.0, 1);
        let b = ar1(16_000, 0.9, 1.0, 2);
        let same = bulk_checks("omega", &a, &b, dt).unwrap();
        assert!(
            same.iter().all(|c| c.pass),
            "{}",
            crate::audit::table(&same)
        );
        // A stiffer wall: the bed rotates with 30 % more amplitude (variance x 1.69).
        let c: Vec<f64> = ar1(16_000, 0.9, 1.3, 3);
        let diff = bulk_checks("omega", &a, &c, dt).unwrap();
        for name in ["variance", "psd-ratio-low", "psd-ratio-high"] {
            let ch = diff.iter().find(|c| c.name.contains(name)).unwrap();
            assert!(
                !ch.pass,
                "{name} not caught:\n{}",
                crate::audit::table(&diff)
            );
        }
    }

    #[test]
    fn deck_wall_modulus_workaround_passes_raw_modulus_fails() {
        let (e, nu) = (2e9, 0.3);
        let line = |ep: f64| {
            format!("fix wside grains wall/gran/region granular hertz/material {ep:e} 0.86 0.3 tangential mindlin 1e9 1 0.3 damping tsuji region side\n")
        };
        let ok = deck_wall_checks(&line(e / (1.0 + nu)), "in.model", e, nu, false);
        assert_eq!(ok.len(), 1);
        assert!(ok[0].pass, "{:?}", ok[0]);
        // The unpatched wall modulus on the stock build: walls (1 + nu) times too stiff.
        let bad = deck_wall_checks(&line(e), "in.model", e, nu, false);
        assert!(!bad[0].pass);
        assert!((bad[0].measured / bad[0].expected - (1.0 + nu)).abs() < 1e-12);
        // The patched build takes E unchanged.
        assert!(deck_wall_checks(&line(e), "in.model", e, nu, true)[0].pass);
    }

    #[test]
    fn too_short_is_an_error() {
        assert!(bulk_checks("omega", &[0.0; 50], &[0.0; 50], 1e-4).is_err());
    }
}

//! Validation of the external engines (LAMMPS, LIGGGHTS) against the native DEM:
//! contact-level checks (the engine audit, [`crate::audit`]; the wall modulus of the deck
//! LAMMPS ran) and bulk statistics of the same small vibrated bed run by each engine.
//!
//! Every engine starts from ONE state: the native engine's insertion of the point
//! (`engine::native::initial_state`), written as [`INITIAL_STATE`] (`deck::data::write_lammps_data`)
//! and given to LAMMPS (`deck::lammps::Options::initial_state`: `read_data` in place of the
//! lattice insertion) and LIGGGHTS (`deck::liggghts::Options::initial_state`: its grains.data);
//! all three then settle, apply the container-frame kick -A w at t_s and shake (the bed keeps a
//! memory of its initial packing for longer than a validation run, so separate insertions
//! differ in bulk beyond the block errors).
//!
//! The validation runs shake for [`ValidateOptions::run_time`] (default
//! max(`run.run_time`, [`RUN_TIME`])); the first [`ValidateOptions::warmup`] (default
//! [`WARMUP`]) after the start of shaking (the bed's collapse from the insertion lattice and its
//! fluidisation) is dropped. The rest of each series is cut into `K` = [`BLOCKS`]
//! non-overlapping blocks whose length is a whole number of drive periods (so that every block
//! sees the same drive phases); a statistic's value is the mean of its per-block estimates and
//! its standard error the block spread / sqrt(K) (batch means; the blocks, a few drive periods
//! long, are longer than the correlation time of the fast observables, which makes the error of
//! the slow ones, Omega's variance, conservative rather than optimistic).
//!
//! Statistics of a fluctuating series x (Omega, Omega_I, blade omega):
//! - variance `<(x - <x>_block)^2>` within blocks;
//! - PSD ratio in a low and a high band: the band power `P = sum S(f) df` of the block
//!   periodograms (paper convention Eq. 3), ratio `P_a / P_b` with the confidence band
//!   `1 +- Z sqrt(se_a^2 + se_b^2) / P_b` (the difference test below in units of `P_b`);
//! - MSD of Theta = int x dt at the lag `T_block / 4`, and at the fixed lags [`MSD_LAGS`]
//!   shorter than that. A block holds about four independent increments of its quarter, so
//!   the band of the quarter-block MSD stays the same width however long the run (it grows
//!   with the blocks); a fixed lag L gets T_block / L increments per block, and its band
//!   narrows as 1/sqrt(T) once the blocks are independent. Both include the square of the
//!   block's mean rotation (MSD(L) ~ (var + mean^2) L^2 at lags below the correlation time),
//!   so a slow collective rotation shows in them, and in their block errors, at every lag.
//!
//! Statistics of a level series: the mean of the kinetic energy (translational + rotational,
//! container frame, J) and of the bed height (mean grain z above the floor top, container
//! frame, m), `dem::State::kinetic_energy`, `engine::native::bed_height` and their deck twins
//! (`deck::lammps::bulk_series`).
//!
//! Rule: a check passes when `|a - b| <= Z sqrt(se_a^2 + se_b^2)` (`Z` = [`Z_TOL`]; for the
//! PSD ratio this is `|P_a/P_b - 1|` within its confidence band). `Z` = 4 with `K` = 20 blocks
//! keeps the false-alarm rate of the ~30 bulk checks of a run near 1 % (Student t, 19 degrees
//! of freedom, two-sided 4-sigma tail 8e-4 per check).
//!
//! The batch-means error holds only when the blocks are independent, i.e. longer than every
//! correlation time of the statistic. A bed with slow collective modes breaks this for the
//! levels (its kinetic energy and height drift over seconds), so each error is tested
//! ([`BatchMean`]): the error from `K / M` merged blocks (`M` = [`MERGE`] neighbours averaged)
//! against the `K`-block one. For independent Gaussian blocks their squared ratio is
//! (19/4) B with B = between-group / total sum of squares ~ Beta(2, 15/2), which exceeds
//! [`GROWTH_LIMIT`]^2 = 2.25 with probability 0.037; a larger ratio means that the error grows
//! with the block length, and the merged-block error is used instead (a lower bound still, if
//! it has not stopped growing; `Z` = 4 with 4 degrees of freedom is a two-sided tail of
//! 1.6 %). The detail of such a check says so.

use crate::audit::Check;
use crate::spectra::{periodogram, PeriodogramOpts};

/// Number of blocks for the statistical errors.
pub const BLOCKS: usize = 20;
/// Fixed lags of the MSD checks [s], each used where it is shorter than a quarter block.
pub const MSD_LAGS: [f64; 2] = [1e-2, 1e-1];
/// Width of the pass band in standard errors.
pub const Z_TOL: f64 = 4.0;
/// Default shaken duration of a validation run [s] (at least the workflow's `run.run_time`).
pub const RUN_TIME: f64 = 0.4;
/// Default part of a validation run dropped after the start of shaking [s].
pub const WARMUP: f64 = 0.1;
/// Series compared through their mean (name, unit, what).
pub const LEVEL_SERIES: [(&str, &str, &str); 2] = [
    (
        "ke",
        "J",
        "kinetic energy of the grains, translational + rotational, container frame",
    ),
    (
        "bed_height",
        "m",
        "bed height: mean grain z above the floor top, container frame",
    ),
];

/// Mean and standard error of per-block estimates.
fn mean_se(v: &[f64]) -> (f64, f64) {
    let k = v.len() as f64;
    let m = v.iter().sum::<f64>() / k;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (k - 1.0);
    (m, (var / k).sqrt())
}

/// Neighbouring blocks merged into one for the test of a block error ([`BatchMean`]).
pub const MERGE: usize = 4;
/// Growth of the block error from [`BLOCKS`] to [`BLOCKS`] / [`MERGE`] blocks beyond which it
/// counts as not converged (see the module doc).
pub const GROWTH_LIMIT: f64 = 1.5;

/// Batch mean of per-block estimates, with its error tested against that of merged blocks:
/// `se` is the [`BLOCKS`]-block error, or the merged-block one when the latter is more than
/// [`GROWTH_LIMIT`] times larger (`growth` = merged / plain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchMean {
    pub mean: f64,
    pub se: f64,
    pub growth: f64,
}

impl BatchMean {
    pub fn of(v: &[f64]) -> Self {
        let (mean, se) = mean_se(v);
        let merged: Vec<f64> = v.chunks_exact(MERGE).map(self::mean).collect();
        let (_, se_long) = mean_se(&merged);
        let growth = if se > 0.0 { se_long / se } else { 1.0 };
        Self {
            mean,
            se: if growth > GROWTH_LIMIT { se_long } else { se },
            growth,
        }
    }
    pub fn converged(&self) -> bool {
        self.growth <= GROWTH_LIMIT
    }
}

/// What the details of a check say of errors that did not converge (empty when both did).
fn growth_note(a: &BatchMean, b: &BatchMean) -> String {
    let grew: Vec<String> = [("a", a), ("b", b)]
        .iter()
        .filter(|(_, m)| !m.converged())
        .map(|(k, m)| format!("{k} x{:.2}", m.growth))
        .collect();
    if grew.is_empty() {
        return String::new();
    }
    format!(
        "; block error not converged ({} from {BLOCKS} blocks to {} blocks {MERGE}x longer: slow fluctuations), so the error of {} is that of the longer blocks, a lower bound if it is still growing",
        grew.join(", "),
        BLOCKS / MERGE,
        if grew.len() == 2 { "both" } else { "that engine" }
    )
}

/// Per-block estimates of one statistic over [`BLOCKS`] blocks of `n` samples.
pub(crate) fn per_block(x: &[f64], n: usize, f: impl Fn(&[f64]) -> f64) -> Vec<f64> {
    (0..BLOCKS).map(|k| f(&x[k * n..(k + 1) * n])).collect()
}

pub(crate) fn variance(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n
}

pub(crate) fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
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

/// How the bulk statistics of two series are cut: samples dropped at the start, block length.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Blocking {
    /// Sampling step [s].
    pub dt: f64,
    /// Samples dropped at the start (warm-up).
    pub skip: usize,
    /// Samples per block: a whole number of drive periods when a period is at least one sample.
    pub block: usize,
}

impl Blocking {
    /// Blocks for series of `len` samples at `dt`, dropping `warmup` seconds and, when
    /// `period` [s] spans at least one sample, rounding the block down to whole periods.
    /// Errors when fewer than 16 samples per block remain.
    pub fn new(len: usize, dt: f64, warmup: f64, period: Option<f64>) -> anyhow::Result<Self> {
        let skip = ((warmup / dt).round().max(0.0) as usize).min(len);
        let mut block = (len - skip) / BLOCKS;
        if let Some(p) = period.map(|p| (p / dt).round() as usize) {
            if p >= 1 && block >= p {
                block = block / p * p;
            }
        }
        anyhow::ensure!(
            block >= 16,
            "{} samples after a warm-up of {warmup} s are too few for {BLOCKS} blocks of 16",
            len - skip
        );
        Ok(Self { dt, skip, block })
    }
    fn cut<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[self.skip..self.skip + self.block * BLOCKS]
    }
    /// Duration the statistics cover [s].
    pub fn span(&self) -> f64 {
        (self.block * BLOCKS) as f64 * self.dt
    }
}

fn bulk_meaning(c: Check) -> Check {
    c.meaning("the two engines do not produce the same bulk dynamics of the bed within the statistical error")
}

/// `|a - b| <= Z sqrt(se_a^2 + se_b^2)` of two batch means.
fn diff_check(label: String, unit: &str, (a, b): (BatchMean, BatchMean), what: &str) -> Check {
    let (ma, sa, mb, sb) = (a.mean, a.se, b.mean, b.se);
    let tol = Z_TOL * (sa * sa + sb * sb).sqrt();
    bulk_meaning(Check::new(label, ma - mb, 0.0, tol, unit).detail(format!(
        "a = {ma:.4e} ± {sa:.1e}, b = {mb:.4e} ± {sb:.1e} ({what}){}",
        growth_note(&a, &b)
    )))
}

/// Bulk checks of the fluctuating series `name` (label prefix `prefix`) of engine `a` against
/// engine `b`: variance, PSD ratio in two bands, MSD of Theta.
pub fn bulk_checks(
    prefix: &str,
    name: &str,
    a: &[f64],
    b: &[f64],
    bl: &Blocking,
) -> anyhow::Result<Vec<Check>> {
    let (a, b) = pair(name, a, b, bl)?;
    let (n, dt) = (bl.block, bl.dt);
    let two = |f: &dyn Fn(&[f64]) -> f64| {
        (
            BatchMean::of(&per_block(a, n, f)),
            BatchMean::of(&per_block(b, n, f)),
        )
    };
    let mut out = vec![diff_check(
        format!("{prefix}/{name}/variance"),
        "(rad/s)^2",
        two(&variance),
        "variance within blocks",
    )];
    let fnyq = 0.5 / dt;
    let f0 = 1.0 / (n as f64 * dt);
    let split = (f0 * fnyq).sqrt();
    for (band, lo, hi) in [("low", f0, split), ("high", split, fnyq)] {
        let (ba, bb) = two(&|x| band_power(x, dt, lo, hi));
        let ((pa, sa), (pb, sb)) = ((ba.mean, ba.se), (bb.mean, bb.se));
        // the band of the ratio is that of the difference P_a - P_b in units of P_b: first-order
        // propagation of relative errors fails for the heavy-tailed band powers of Omega (one
        // grain passing near the axis), the difference of two block means does not
        let ratio = pa / pb;
        let band_half = Z_TOL * (sa * sa + sb * sb).sqrt() / pb;
        out.push(
            Check::new(format!("{prefix}/{name}/psd-ratio-{band}"), ratio, 1.0, band_half, "1")
                .detail(format!("band {lo:.1}..{hi:.1} Hz; P_a = {pa:.3e} ± {sa:.1e}, P_b = {pb:.3e} ± {sb:.1e}; confidence band of the ratio 1 ± {band_half:.2e}{}", growth_note(&ba, &bb)))
                .meaning("the engines' spectra of the collective rotation differ beyond their confidence band"),
        );
    }
    let quarter = (n / 4).max(1);
    let fixed = MSD_LAGS
        .iter()
        .map(|&l| (l / dt).round() as usize)
        .filter(|&l| l >= 1 && l < quarter);
    for lag in fixed.chain([quarter]) {
        out.push(diff_check(
            format!("{prefix}/{name}/msd@{:.3e}s", lag as f64 * dt),
            "rad^2",
            two(&|x| msd_at(x, dt, lag)),
            "MSD of Theta per block",
        ));
    }
    Ok(out)
}

/// Bulk check of the mean of the level series `name` (kinetic energy, bed height).
pub fn level_check(
    prefix: &str,
    name: &str,
    unit: &str,
    what: &str,
    a: &[f64],
    b: &[f64],
    bl: &Blocking,
) -> anyhow::Result<Check> {
    let (a, b) = pair(name, a, b, bl)?;
    let n = bl.block;
    Ok(diff_check(
        format!("{prefix}/{name}/mean"),
        unit,
        (
            BatchMean::of(&per_block(a, n, mean)),
            BatchMean::of(&per_block(b, n, mean)),
        ),
        what,
    ))
}

fn pair<'a>(
    name: &str,
    a: &'a [f64],
    b: &'a [f64],
    bl: &Blocking,
) -> anyhow::Result<(&'a [f64], &'a [f64])> {
    let need = bl.skip + bl.block * BLOCKS;
    anyhow::ensure!(
        a.len() >= need && b.len() >= need,
        "series {name}: {} and {} samples, {need} needed ({} warm-up + {BLOCKS} blocks of {})",
        a.len(),
        b.len(),
        bl.skip,
        bl.block
    );
    Ok((bl.cut(a), bl.cut(b)))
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

/// File name (under `<workspace>/validate/`) of the initial state all engines start from.
pub const INITIAL_STATE: &str = "initial_state.data";

/// Options of [`validate`].
#[derive(Debug, Clone, Default)]
pub struct ValidateOptions {
    /// Inject a disagreement: give the stock LAMMPS walls the grains' modulus E instead of the
    /// E / (1 + nu) workaround (PITFALLS item 1), so its walls are (1 + nu) times too stiff.
    pub inject_wall_modulus: bool,
    /// Inject a disagreement into this external engine: its contacts restitute
    /// `hertz_restitution(tsuji_alpha(e))` (0.928 for e = 0.9) instead of e, what LAMMPS's
    /// `damping tsuji` does when given e without the conversion `deck::restitution::tsuji_input`
    /// (PITFALLS item 4); done by giving the engine's deck that restitution.
    pub inject_restitution: Option<crate::config::EngineKind>,
    /// Skip the contact-level audit (bulk statistics only).
    pub skip_audit: bool,
    /// Skip LIGGGHTS.
    pub skip_liggghts: bool,
    /// Skip LAMMPS (and the check of its deck).
    pub skip_lammps: bool,
    /// Shaken duration of the validation runs [s]; `None`: max(`run.run_time`, [`RUN_TIME`]).
    pub run_time: Option<f64>,
    /// Part of the shaken run dropped before the statistics [s]; `None`: [`WARMUP`].
    pub warmup: Option<f64>,
    /// Continue LAMMPS from the newest restart of an earlier validation run in the same
    /// directory (a killed one, or a longer `run_time`), when that run's physics deck and initial
    /// state are the ones this validation would run ([`resumable`]); continue the native run
    /// from its checkpoint when it was written for this run by this engine version
    /// (`engine::native::Native::resumable`: a killed run, or one of the same length whose
    /// statistics are recomputed), else start it over (its checkpoints belong to one run
    /// length); LIGGGHTS starts over (it does not resume).
    pub resume: bool,
    /// Diagnostics of the native walls and blade ([`crate::engine::native::Diagnostics`]: the
    /// torque lever R - C delta with another C, 0 = stock LAMMPS's R; LAMMPS's curved R*, cone
    /// history and blade body).
    pub native_diagnostics: crate::engine::native::Diagnostics,
}

/// Whether LAMMPS may continue the validation run in `dir` as a run of `total_steps`: the step
/// of the restart it continues from ([`crate::engine::lammps::resume_step`]) when there is one,
/// its
/// `in.model` is the one rendered now but for comments (tool version, config hash) and the
/// `thermo` interval (the log's cadence, which follows the run length), and its `initial.data`
/// is `initial` byte for byte after the title line (which names the tool's version, and which
/// LAMMPS skips). `Ok(None)`: nothing to resume; an error names what differs.
pub fn resumable(
    dir: &std::path::Path,
    total_steps: u64,
    model: &str,
    initial: &[u8],
) -> anyhow::Result<Option<u64>> {
    use anyhow::Context;
    let Some(step) = crate::engine::lammps::resume_step(dir, total_steps) else {
        return Ok(None);
    };
    let physics = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("thermo "))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    let path = dir.join("in.model");
    let old =
        std::fs::read_to_string(&path).with_context(|| format!("{}: read", path.display()))?;
    anyhow::ensure!(
        physics(&old) == physics(model),
        "--resume: {} is not the deck this validation runs (the workflow or the tool changed its physics): run without --resume",
        path.display()
    );
    let data = dir.join("initial.data");
    let old = std::fs::read(&data).with_context(|| format!("{}: read", data.display()))?;
    let body = |b: &[u8]| {
        b.splitn(2, |&c| c == b'\n')
            .nth(1)
            .unwrap_or_default()
            .to_vec()
    };
    anyhow::ensure!(
        body(&old) == body(initial),
        "--resume: {} is not this validation's initial state: run without --resume",
        data.display()
    );
    Ok(Some(step))
}

/// The `run_time` of `engine`'s run in an earlier validation's JSON record at `path`, if any.
fn earlier_run_time(path: &std::path::Path, engine: &str) -> Option<f64> {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()?;
    v["runs"]
        .as_array()?
        .iter()
        .find(|r| r["engine"] == engine)?["run_time"]
        .as_f64()
}

/// What one validation run was: engine, version, seed, lengths, files.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunInfo {
    pub engine: String,
    pub version: String,
    pub seed: u64,
    pub config_hash: String,
    pub n_grains: u64,
    pub timestep: f64,
    pub settle_time: f64,
    pub run_time: f64,
    pub samples: usize,
    pub sample_dt: f64,
    /// Time of the first sample [s] (the native engine samples t_s itself, LAMMPS and LIGGGHTS
    /// start one interval later: a shift of one sample, immaterial to stationary statistics).
    pub t0: f64,
    pub series_file: std::path::PathBuf,
    /// How this run's configuration differs from the workflow point's (the validation length,
    /// an injected fault).
    pub changes: Vec<String>,
}

/// Outcome of [`validate`]: every check, and the report files written.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Validation {
    /// The tool that made it, `shaker X.Y.Z`.
    pub tool: String,
    pub workflow: String,
    pub workflow_hash: String,
    pub point: String,
    pub gamma: f64,
    /// The one state every engine started from, in words.
    pub initial_state: String,
    pub engines: Vec<String>,
    pub runs: Vec<RunInfo>,
    pub blocking: Blocking,
    pub checks: Vec<Check>,
    /// Audit checks shown but not gated (see [`informational`]); a stock-build defect the deck
    /// does not work around (the wall torque lever arm) is listed here too, with its meaning.
    pub informational: Vec<Check>,
    /// What the engines do differently and is therefore not compared.
    pub not_comparable: Vec<String>,
    pub markdown: std::path::PathBuf,
    pub json: std::path::PathBuf,
}

impl Validation {
    pub fn pass(&self) -> bool {
        self.checks.iter().all(|c| c.pass)
    }
    /// Names of the failed gated checks.
    pub fn failures(&self) -> Vec<&str> {
        self.checks
            .iter()
            .filter(|c| !c.pass)
            .map(|c| c.name.as_str())
            .collect()
    }
}

/// What the validation cannot compare between the native DEM and `engine` (LAMMPS: the stock
/// or the patched build, whose walls take the torque at R - delta/2 as the native engine's;
/// `diagnostics`: the native walls given LAMMPS's curved R*, the native blade the decks' body).
fn not_comparable(
    engine: &str,
    p: &crate::config::Point,
    patched_binary: bool,
    diagnostics: &crate::engine::native::Diagnostics,
) -> Vec<String> {
    let lammps_curvature = diagnostics.lammps_curvature;
    let blade = (p.config.system.blade.enabled && diagnostics.box_blade).then(|| {
        format!("{engine}: its blade is a plate of fused spheres (radius thickness/2, a radius apart, pair contact law), the native blade of this run a flat box (wall contact law, `--native-box-blade`)")
    });
    let common = format!("{engine}: trajectories (the engines start from the same state, but the dynamics is chaotic and round-off differs): only statistics are compared");
    let c = &p.config.system.container;
    let mut v = match engine {
        "lammps" => {
            let mut v = vec![common];
            if !patched_binary {
                v.push("lammps: wall torque lever arm R (native and LIGGGHTS R - delta/2; stock audit item wall/torque-lever-arm, reported not gated)".into());
            }
            v.extend(blade);
            if matches!(c.orientation, crate::config::Orientation::Up) && diagnostics.per_part_cone_history {
                v.push("lammps: its cone floor is one region contact whose tangential history crosses the cap, ridge and slope; the native floor's parts of this run each start a fresh history (`--native-per-part-cone-history`; tests/dem_lammps.rs)".into());
            }
            // the native walls given LAMMPS's curvature (the diagnostic) are comparable
            if !lammps_curvature {
                v.push(format!(
                    "lammps: its region walls are curved for the contact law (fix wall/gran/region: R* = r c/(r + c) with the region's curvature c): the side wall c = -2R, R* = {:.4} r; the cone floor, though convex seen from the grains, c = -2 rho (its local radius), R* = 2 rho r/(2 rho - r), {:.3} r at rho = 10 mm; the native walls are locally flat (R* = r). Equal restitution and tangential outcome (the Hertz-Mindlin-Tsuji contact only scales in time with R*), shorter and stiffer wall contacts in LAMMPS (tests/dem_lammps.rs)",
                    2.0 * c.radius / (2.0 * c.radius - p.config.system.grains.diameter / 2.0),
                    0.02 / (0.02 - p.config.system.grains.diameter / 2.0)
                ));
            }
            return v;
        }
        "liggghts" => vec![
            common,
            format!(
                "liggghts: walls are STL meshes ({} segments per circle, radial sag {:.2e} m) instead of analytic cylinder and cone: no deck wall-modulus check (the meshes take the grains' material in the type pair)",
                crate::deck::stl::DEFAULT_SEGMENTS,
                crate::deck::stl::radial_sag(p.config.system.container.radius, crate::deck::stl::DEFAULT_SEGMENTS)
            ),
            "liggghts: normal damping by LIGGGHTS's restitution law, input chosen to restitute the same head-on e (deck::liggghts::input_restitution); tangential force hertz/history with its own tangential damping, not Mindlin with tsuji damping".into(),
            "liggghts: no restarts (every run starts afresh)".into(),
        ],
        _ => vec![common],
    };
    if engine == "liggghts" {
        v.extend(blade);
    }
    if lammps_curvature {
        v.push(format!("{engine}: the native walls have LAMMPS's curved R* (diagnostic), this engine's are flat"));
    }
    v
}

/// Run the first (lowest-Gamma) of `points` with the native DEM, LAMMPS (the workflow's
/// `[engines] lammps`) and LIGGGHTS under `dir/validate/`, each for the validation length;
/// compare the bulk statistics of every analysed series and of the kinetic energy and bed
/// height of each external engine with the native ones, check the wall modulus of the deck
/// LAMMPS ran, and run the engine audit of all three; write `validate/validate.{md,json}`.
pub fn validate(
    workflow: &crate::config::LoadedWorkflow,
    points: &[crate::config::Point],
    dir: &std::path::Path,
    opts: &ValidateOptions,
) -> anyhow::Result<Validation> {
    use crate::config::{Damping, EngineKind};
    use crate::engine::{Engine, RunOptions};
    use anyhow::Context;
    let p = points
        .iter()
        .min_by(|a, b| a.gamma.total_cmp(&b.gamma))
        .ok_or_else(|| anyhow::anyhow!("{}: no points", workflow.path.display()))?;
    let run_time = opts.run_time.unwrap_or(p.config.run.run_time.max(RUN_TIME));
    let warmup = opts.warmup.unwrap_or(WARMUP);
    anyhow::ensure!(
        run_time > warmup && warmup >= 0.0,
        "validate: run time {run_time} s must exceed the warm-up {warmup} s"
    );
    if let Some(c) = opts.native_diagnostics.lever_overlap {
        anyhow::ensure!(
            c.is_finite() && (0.0..=1.0).contains(&c),
            "--native-wall-lever {c}: expected C in [0, 1] (the lever R - C delta)"
        );
    }
    let out = dir.join("validate");
    // one initial state for every engine: the native engine's insertion of the point
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let initial_path = out.join(INITIAL_STATE);
    let initial = {
        let params = crate::engine::native::dem_params(p)?;
        let st = crate::engine::native::initial_state(p, &params)?;
        let plan = crate::deck::lammps::plan(p)?;
        crate::deck::data::write_lammps_data(
            &initial_path,
            &st,
            p.config.system.grains.density,
            plan.box_lo,
            plan.box_hi,
        )?;
        let from = match &p.initial_bed {
            Some(bed) => format!(
                "the bed of run.initial_bed of point {} ({}: {} grains)",
                p.id,
                bed.display(),
                st.len()
            ),
            None => format!(
                "the native engine's insertion of point {} (engine::native::initial_state, seed {}: {} grains, net momentum and angular momentum zero)",
                p.id,
                p.seed,
                st.len()
            ),
        };
        format!(
            "every engine started from {from}, written as {} and read by LAMMPS (read_data) and LIGGGHTS (its grains.data); then settle {} s, the container-frame kick -A w at t_s, shake",
            initial_path.display(),
            p.config.run.settle_time
        )
    };
    let mut lmp = crate::engine::lammps::Lammps::new(&workflow.workflow.engines);
    lmp.deck.initial_state = Some(initial_path.clone());
    if opts.inject_wall_modulus {
        lmp.deck.patched_walls = true;
    }
    let mut native = crate::engine::native::Native {
        diagnostics: opts.native_diagnostics,
        extends_run_time: None,
    };
    // the native run: continued (its own checkpoint, a shorter run's of the same point that
    // the earlier validation.json records, or an interrupted one's of another length), else
    // started over where there is no checkpoint to lose
    // the point an engine runs: this one, on that engine, for the validation length
    let engine_point = |kind: EngineKind| {
        let mut q = p.clone();
        q.config.run.engine = kind;
        q.config.run.run_time = run_time;
        q
    };
    let mut native_resume = None;
    let native_dir = out.join("native");
    if opts.resume && native_dir.exists() {
        let q = engine_point(EngineKind::Native);
        let earlier = earlier_run_time(&out.join("validate.json"), "native");
        native_resume = Some(match native.resumable(&q, &native_dir, earlier) {
            Ok((step, extends)) => {
                native.extends_run_time = extends;
                Ok(match extends {
                    None => format!(
                        "resumed: continues the earlier validation run in {} from its checkpoint at step {step}",
                        native_dir.display()
                    ),
                    Some(t) => format!(
                        "resumed: extends the earlier {t} s validation run in {} from its checkpoint at step {step}",
                        native_dir.display()
                    ),
                })
            }
            // a checkpoint that cannot be continued is not thrown away (as the LAMMPS deck
            // check below): hours of a long run would be lost to a changed option
            Err(why)
                if native_dir
                    .join(crate::engine::native::CHECKPOINT_FILE)
                    .is_file() =>
            {
                anyhow::bail!(
                    "--resume: the native run in {} cannot continue: {why}; nothing was removed: run without --resume to start it over",
                    native_dir.display()
                )
            }
            Err(why) => Err(format!("started over: {why}")),
        });
    }
    let mut engines: Vec<(EngineKind, Box<dyn Engine + Send + Sync>)> =
        vec![(EngineKind::Native, Box::new(native))];
    if !opts.skip_lammps {
        engines.push((EngineKind::Lammps, Box::new(lmp.clone())));
    }
    if !opts.skip_liggghts {
        engines.push((
            EngineKind::Liggghts,
            Box::new({
                let mut lig = crate::engine::liggghts::Liggghts::new(&workflow.workflow.engines);
                lig.deck.initial_state = Some(initial_path.clone());
                lig
            }),
        ));
    }
    // with neither external engine, the native run (and its audit) only: a record that a later
    // `--resume` compares with an external one (e.g. one run elsewhere, copied into the workspace)
    // the points each engine runs: the validation length, and an injected fault
    let mut jobs = Vec::new();
    for (kind, eng) in &engines {
        let mut q = engine_point(*kind);
        let mut changes = vec![format!(
            "run.run_time = {run_time} s (validation length; the point has {} s)",
            p.config.run.run_time
        )];
        if *kind == EngineKind::Lammps && opts.inject_wall_modulus {
            changes.push("INJECTED: stock walls given E instead of E/(1+nu)".into());
        }
        if opts.inject_restitution == Some(*kind) {
            let g = &mut q.config.system.grains;
            anyhow::ensure!(
                g.damping == Damping::Tsuji && *kind != EngineKind::Native,
                "--inject-restitution: needs system.grains.damping = \"tsuji\" and an external engine"
            );
            let raw = crate::deck::restitution::hertz_restitution(
                crate::deck::restitution::tsuji_alpha(g.restitution),
            );
            changes.push(format!(
                "INJECTED: contacts restitute {raw:.4} instead of e = {} (LAMMPS's damping tsuji given e unconverted)",
                g.restitution
            ));
            g.restitution = raw;
        }
        if *kind == EngineKind::Native {
            changes.extend(opts.native_diagnostics.describe());
        }
        let dir = out.join(eng.name());
        let mut resume = false;
        if *kind == EngineKind::Native {
            match &native_resume {
                Some(Ok(note)) => {
                    resume = true;
                    changes.push(note.clone());
                }
                Some(Err(note)) => changes.push(note.clone()),
                None => {}
            }
        }
        if opts.resume && *kind == EngineKind::Lammps && dir.exists() {
            let deck = crate::deck::lammps::render(&q, &lmp.deck)?;
            let model = deck
                .files
                .iter()
                .find(|f| f.0 == "in.model")
                .map(|f| f.1.as_str())
                .context("the LAMMPS deck has no in.model")?;
            let initial = std::fs::read(&initial_path)
                .with_context(|| format!("{}: read", initial_path.display()))?;
            let total = crate::deck::lammps::plan(&q)?.total_steps;
            if let Some(step) = resumable(&dir, total, model, &initial)? {
                resume = true;
                changes.push(format!(
                    "resumed: continues the earlier validation run in {} from its restart at step {step}",
                    dir.display()
                ));
            }
        }
        let ropts = RunOptions {
            progress: true,
            resume,
            bar: None,
        };
        jobs.push((eng, q, dir, changes, ropts));
    }
    // every resume decided (and refused) before an earlier run is removed
    for (_, _, dir, _, ropts) in &jobs {
        if !ropts.resume && dir.exists() {
            std::fs::remove_dir_all(dir).with_context(|| dir.display().to_string())?;
        }
    }
    // the engines run side by side (each is serial), the reports keep their order
    let results: Vec<anyhow::Result<crate::engine::RunOutput>> = std::thread::scope(|sc| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|(eng, q, dir, _, ropts)| {
                let wf = workflow;
                sc.spawn(move || {
                    eng.run(wf, q, dir, ropts).with_context(|| {
                        format!("validate: running {} on point {}", eng.name(), q.id)
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow::anyhow!("validate: an engine thread panicked")))
            })
            .collect()
    });
    let mut runs = Vec::new();
    for ((_, q, _, changes, _), r) in jobs.into_iter().zip(results) {
        let r = r?;
        let om = crate::store::read_series(&r.series_file, "omega")
            .with_context(|| format!("{}: /series/omega", r.series_file.display()))?;
        runs.push(RunInfo {
            engine: r.engine,
            version: r.engine_version,
            seed: q.seed,
            config_hash: q.config_hash(),
            n_grains: q.config.run.n_grains,
            timestep: q.derived().timestep,
            settle_time: q.config.run.settle_time,
            run_time,
            samples: om.values.len(),
            sample_dt: om.meta.dt,
            t0: om.meta.t0,
            series_file: r.series_file,
            changes,
        });
    }
    let patched_binary = lmp.lmp == "patched";
    let mut checks = Vec::new();
    let mut info = Vec::new();
    if !opts.skip_lammps {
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
    }
    let native = &runs[0];
    let blocking = Blocking::new(
        native.samples,
        native.sample_dt,
        warmup,
        Some(1.0 / p.config.drive.frequency),
    )?;
    let read = |r: &RunInfo, name: &str| crate::store::read_series(&r.series_file, name);
    for r in &runs[1..] {
        let prefix = format!("bulk/{}", r.engine);
        for name in &p.config.analysis.series {
            let (Ok(nat), Ok(ext)) = (read(native, name), read(r, name)) else {
                continue;
            };
            anyhow::ensure!(
                (nat.meta.dt - ext.meta.dt).abs() <= 1e-9 * nat.meta.dt,
                "series {name}: sampling steps differ ({} vs {})",
                nat.meta.dt,
                ext.meta.dt
            );
            // a = the external engine, b = the native reference
            checks.extend(bulk_checks(
                &prefix,
                name,
                &ext.values,
                &nat.values,
                &blocking,
            )?);
        }
        for (name, unit, what) in LEVEL_SERIES {
            let nat = read(native, name)
                .with_context(|| format!("{}: /series/{name}", native.series_file.display()))?;
            let ext = read(r, name)
                .with_context(|| format!("{}: /series/{name}", r.series_file.display()))?;
            checks.push(level_check(
                &prefix,
                name,
                unit,
                what,
                &ext.values,
                &nat.values,
                &blocking,
            )?);
        }
    }
    if !opts.skip_audit {
        use crate::audit::Target;
        let work = crate::audit::Workdir::new(Some(&out.join("audit")))?;
        let mut targets = vec![("native", Target::Native)];
        if !opts.skip_lammps {
            targets.push((
                "lammps",
                Target::Lammps(crate::engine::patched::resolve_lammps_binary(&lmp.lmp)?),
            ));
        }
        if !opts.skip_liggghts {
            let lig = crate::engine::liggghts::Liggghts::new(&workflow.workflow.engines);
            targets.push(("liggghts", Target::Liggghts(lig.bin.into())));
        }
        for (engine, target) in &targets {
            for c in crate::audit::run(target, &work.path)? {
                let c = Check {
                    name: format!("audit/{engine}/{}", c.name),
                    ..c
                };
                if informational(&c.name, patched_binary) {
                    info.push(c);
                } else {
                    checks.push(c);
                }
            }
        }
    }
    let not_comparable: Vec<String> = runs[1..]
        .iter()
        .flat_map(|r| not_comparable(&r.engine, p, patched_binary, &opts.native_diagnostics))
        .collect();
    let md_path = out.join("validate.md");
    let json_path = out.join("validate.json");
    let v = Validation {
        tool: format!("shaker {}", env!("CARGO_PKG_VERSION")),
        workflow: workflow.path.display().to_string(),
        workflow_hash: workflow.hash(),
        point: p.id.clone(),
        gamma: p.gamma,
        initial_state: initial,
        engines: runs
            .iter()
            .map(|r| format!("{} {}", r.engine, r.version))
            .collect(),
        runs,
        blocking,
        checks,
        informational: info,
        not_comparable,
        markdown: md_path.clone(),
        json: json_path.clone(),
    };
    crate::store::write_atomic(&md_path, markdown(&v).as_bytes())?;
    crate::store::write_atomic(&json_path, serde_json::to_string_pretty(&v)?.as_bytes())?;
    Ok(v)
}

/// The Markdown report of a validation.
fn markdown(v: &Validation) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Validation: {}\n\nworkflow `{}` (hash {}), point {} (Gamma = {}), by {}.\n\nResult: **{}**{}\n",
        v.engines.join(" / "),
        v.workflow,
        v.workflow_hash,
        v.point,
        v.gamma,
        v.tool,
        if v.pass() { "pass" } else { "FAIL" },
        if v.pass() {
            String::new()
        } else {
            format!(" ({})", v.failures().join(", "))
        }
    );
    let _ = writeln!(s, "Initial state: {}.\n", v.initial_state);
    s.push_str("## Runs\n\n| engine | version | seed | config hash | N | dt [s] | settle [s] | shaken [s] | samples | sample dt [s] | t0 [s] | changes |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in &v.runs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:e} | {} | {} | {} | {:e} | {} | {} |",
            r.engine,
            r.version,
            r.seed,
            r.config_hash,
            r.n_grains,
            r.timestep,
            r.settle_time,
            r.run_time,
            r.samples,
            r.sample_dt,
            r.t0,
            r.changes.join("; ")
        );
    }
    let b = &v.blocking;
    let _ = writeln!(
        s,
        "\n## Rule\n\nBulk statistics (a = the external engine, b = native; measured = a - b, PSD ratio = P_a / P_b): the first {} samples ({:.3} s of shaking) dropped, then {BLOCKS} blocks of {} samples ({:.4} s, whole drive periods), {:.3} s in all; value = mean of the block estimates, se = block spread / sqrt({BLOCKS}), or, where the spread of {} merged blocks ({MERGE} neighbours each) gives an error over {GROWTH_LIMIT} times larger (the blocks are not independent), that error, a lower bound (the check's detail says so); pass when |a - b| <= {Z_TOL} sqrt(se_a^2 + se_b^2) (PSD ratios: |P_a/P_b - 1| <= {Z_TOL} sqrt(se_a^2 + se_b^2) / P_b). Audit checks as in `shaker engine audit`; deck checks 1e-9 relative.\n",
        b.skip,
        b.skip as f64 * b.dt,
        b.block,
        b.block as f64 * b.dt,
        b.span(),
        BLOCKS / MERGE
    );
    let _ = writeln!(
        s,
        "## Checks\n\n```\n{}```\n\nReported, not gated (stock-build defects the deck does not use or works around):\n\n```\n{}```\n\n## Not comparable\n",
        crate::audit::table(&v.checks),
        crate::audit::table(&v.informational)
    );
    for n in &v.not_comparable {
        let _ = writeln!(s, "- {n}");
    }
    s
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
        let n = 32_000;
        let bl = Blocking::new(n, dt, 0.0, Some(5e-3)).unwrap();
        // 1600 samples per block: a whole number of 50-sample drive periods
        assert_eq!((bl.skip, bl.block), (0, 1600));
        let a = ar1(n, 0.9, 1.0, 1);
        let b = ar1(n, 0.9, 1.0, 2);
        let same = bulk_checks("bulk/x", "omega", &a, &b, &bl).unwrap();
        assert!(
            same.iter().all(|c| c.pass),
            "{}",
            crate::audit::table(&same)
        );
        // A stiffer wall: the bed rotates with 30 % more amplitude (variance x 1.69).
        // The series are long enough for the rule to catch it even when a block error of one
        // of them counts as not converged by chance (3.7 %) and the wider error is used.
        // the MSD at the fixed lag 10 ms (100 samples) below the quarter block (40 ms); 0.1 s
        // is longer than the quarter and left out
        let lags: Vec<&str> = same
            .iter()
            .filter_map(|c| c.name.strip_prefix("bulk/x/omega/msd@"))
            .collect();
        assert_eq!(lags, ["1.000e-2s", "4.000e-2s"]);
        let c: Vec<f64> = ar1(n, 0.9, 1.3, 3);
        let diff = bulk_checks("bulk/x", "omega", &a, &c, &bl).unwrap();
        for name in ["variance", "psd-ratio-low", "psd-ratio-high"] {
            let ch = diff.iter().find(|c| c.name.contains(name)).unwrap();
            assert!(
                !ch.pass,
                "{name} not caught:\n{}",
                crate::audit::table(&diff)
            );
        }
    }

    /// The fixed-lag MSD band narrows as 1/sqrt(T) and the quarter-block one does not; at
    /// 4x the length the fixed lag catches the 30 % larger amplitude (MSD x 1.69).
    #[test]
    fn the_fixed_lag_msd_band_narrows_with_the_run() {
        let dt = 1e-4;
        // the band relative to b's MSD at that lag
        let band = |n: usize, lag: usize| -> f64 {
            let bl = Blocking::new(n, dt, 0.0, None).unwrap();
            let (a, b) = (ar1(n, 0.9, 1.0, 5), ar1(n, 0.9, 1.0, 6));
            let ch = bulk_checks("bulk/x", "omega", &a, &b, &bl).unwrap();
            let name = format!("msd@{:.3e}s", lag as f64 * dt);
            let c = ch.iter().find(|c| c.name.ends_with(&name)).unwrap();
            c.tolerance / mean(&per_block(&b, bl.block, |x| msd_at(x, dt, lag)))
        };
        // 3.2 s and 12.8 s: quarter blocks of 40 and 160 ms
        let fixed = band(128_000, 100) / band(32_000, 100);
        assert!((0.35..0.7).contains(&fixed), "10 ms band ratio {fixed}");
        let quarter = band(128_000, 1600) / band(32_000, 400);
        assert!(quarter > 0.7, "quarter-block band ratio {quarter}");
        let n = 128_000;
        let bl = Blocking::new(n, dt, 0.0, None).unwrap();
        let (a, c) = (ar1(n, 0.9, 1.0, 7), ar1(n, 0.9, 1.3, 8));
        let diff = bulk_checks("bulk/x", "omega", &a, &c, &bl).unwrap();
        let ch = diff
            .iter()
            .find(|c| c.name.ends_with("msd@1.000e-2s"))
            .unwrap();
        assert!(!ch.pass, "not caught:\n{}", crate::audit::table(&diff));
    }

    #[test]
    fn level_mean_catches_a_shift_of_a_few_standard_errors() {
        let dt = 1e-4;
        let bl = Blocking::new(4_000, dt, 0.05, Some(5e-3)).unwrap();
        // 500 samples dropped, 3500 / 20 = 175 -> 150 (3 periods of 50)
        assert_eq!((bl.skip, bl.block), (500, 150));
        let noise = |seed| ar1(4_000, 0.5, 1e-4, seed);
        let a: Vec<f64> = noise(4).iter().map(|x| 1e-3 + x).collect();
        let b: Vec<f64> = noise(5).iter().map(|x| 1e-3 + x).collect();
        let ok = level_check("bulk/x", "ke", "J", "", &a, &b, &bl).unwrap();
        assert!(ok.pass, "{ok:?}");
        // the standard error of a block mean of 3000 samples of sd 1e-4 is ~ 3e-6
        let shifted: Vec<f64> = b.iter().map(|x| x * 1.05).collect();
        let bad = level_check("bulk/x", "ke", "J", "", &a, &shifted, &bl).unwrap();
        assert!(!bad.pass, "{bad:?}");
        assert!((bad.measured + 5e-5).abs() < 1e-5, "{bad:?}");
    }

    /// Independent blocks keep their error: the merged-block error exceeds it by more than
    /// GROWTH_LIMIT in 3.7 % of cases (the Beta(2, 15/2) tail of the module doc).
    #[test]
    fn independent_blocks_keep_the_plain_error_but_one_time_in_27() {
        let trials = 2000;
        let flagged = (0..trials)
            .filter(|&seed| {
                let v = ar1(BLOCKS, 0.0, 1.0, 100 + seed);
                !BatchMean::of(&v).converged()
            })
            .count();
        let rate = flagged as f64 / trials as f64;
        // binomial s.e. of the rate: sqrt(0.037 * 0.963 / 2000) = 0.0042
        assert!((0.025..0.05).contains(&rate), "flagged {rate}");
    }

    /// A level with a slow component (correlation time 2 s, blocks of 0.32 s): the plain block
    /// error is too small, and two independent runs of one process "differ" far more often than
    /// the pass rule's 1e-3 (19 of 60 here); the tested error fails them 4 times in 60, not
    /// never: the merged blocks (1.28 s) are still shorter than the correlation time, so their
    /// error is a lower bound too, as the check's detail says.
    #[test]
    fn a_level_with_slow_fluctuations_gets_the_longer_blocks_error() {
        let (n, dt) = (64_000, 1e-4);
        let bl = Blocking::new(n, dt, 0.0, None).unwrap();
        let level = |seed: u64| -> Vec<f64> {
            let slow = ar1(n, (-1.0f64 / 20_000.0).exp(), 1e-4, seed);
            let fast = ar1(n, 0.5, 1e-4, seed + 7_000);
            slow.iter().zip(&fast).map(|(s, f)| 1e-2 + s + f).collect()
        };
        let (mut plain_fail, mut tested_fail, mut grew) = (0, 0, 0);
        let trials = 60u64;
        for t in 0..trials {
            let (a, b) = (level(2 * t), level(2 * t + 1));
            let va = per_block(bl.cut(&a), bl.block, mean);
            let vb = per_block(bl.cut(&b), bl.block, mean);
            let (ma, sa) = mean_se(&va);
            let (mb, sb) = mean_se(&vb);
            if (ma - mb).abs() > Z_TOL * sa.hypot(sb) {
                plain_fail += 1;
            }
            let c = level_check("bulk/x", "ke", "J", "", &a, &b, &bl).unwrap();
            if !c.pass {
                tested_fail += 1;
            }
            let (ba, bb) = (BatchMean::of(&va), BatchMean::of(&vb));
            if !ba.converged() {
                grew += 1;
                assert!(ba.se > GROWTH_LIMIT * sa && c.detail.contains("not converged"));
            }
            if !bb.converged() {
                grew += 1;
            }
        }
        // the premise: the plain error fails the same process often
        assert!(
            plain_fail * 5 > trials,
            "plain rule failed {plain_fail} of {trials}"
        );
        assert!(
            grew * 4 > 2 * trials as usize * 3,
            "only {grew} of {} errors grew",
            2 * trials
        );
        assert!(
            tested_fail * 4 < plain_fail,
            "tested {tested_fail}, plain {plain_fail}"
        );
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

    /// The stock build's wall lever is listed as not comparable; the patched build's walls
    /// take the torque where the native engine's do, so it is not. The walls' curvature and
    /// the blade's body are listed unless the native engine is given LAMMPS's.
    #[test]
    fn the_wall_lever_is_not_comparable_only_for_the_stock_build() {
        use crate::engine::native::Diagnostics;
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"))
                .unwrap();
        let w = crate::config::parse(std::path::Path::new("ci.toml"), text).unwrap();
        let p = &w.points().unwrap()[0];
        let none = Diagnostics::default();
        let curved_walls = Diagnostics {
            lammps_curvature: true,
            ..none
        };
        let lever = |v: Vec<String>| v.iter().any(|s| s.contains("lever"));
        assert!(lever(not_comparable("lammps", p, false, &none)));
        assert!(!lever(not_comparable("lammps", p, true, &none)));
        // the common line and the walls' curvature; the cone's history only when the native floor
        // is given one per part (ci.toml's floor is raised)
        assert_eq!(not_comparable("lammps", p, true, &none).len(), 2);
        let history = |v: Vec<String>| v.iter().any(|s| s.contains("one region contact"));
        assert!(!history(not_comparable("lammps", p, true, &none)));
        let per_part = Diagnostics {
            per_part_cone_history: true,
            ..none
        };
        assert!(history(not_comparable("lammps", p, true, &per_part)));
        // the walls' curvature is LAMMPS's in either build, unless the native walls are given it
        let curved = |v: Vec<String>| v.iter().any(|s| s.contains("R* = 2 rho r/(2 rho - r)"));
        for patched in [false, true] {
            assert!(curved(not_comparable("lammps", p, patched, &none)));
            assert!(!curved(not_comparable("lammps", p, patched, &curved_walls)));
        }
        assert!(not_comparable("liggghts", p, false, &curved_walls)
            .iter()
            .any(|s| s.contains("LAMMPS's curved R*")));
        // the blade: ci.toml has none; with one, its body is listed for both external engines
        // when the native blade is the box
        let blade = |v: Vec<String>| v.iter().any(|s| s.contains("fused spheres"));
        let boxed = Diagnostics {
            box_blade: true,
            ..none
        };
        assert!(!blade(not_comparable("lammps", p, false, &boxed)));
        let mut q = p.clone();
        q.config.system.blade.enabled = true;
        for engine in ["lammps", "liggghts"] {
            assert!(!blade(not_comparable(engine, &q, false, &none)));
            assert!(blade(not_comparable(engine, &q, false, &boxed)));
        }
    }

    #[test]
    fn too_short_is_an_error() {
        assert!(Blocking::new(300, 1e-4, 0.0, None).is_err());
        let bl = Blocking::new(400, 1e-4, 0.0, None).unwrap();
        assert!(bulk_checks("bulk/x", "omega", &[0.0; 399], &[0.0; 400], &bl).is_err());
    }

    /// A LAMMPS validation run resumes only from its own physics deck and initial state: the
    /// comments and the thermo cadence may differ, a physics line or the data may not.
    #[test]
    fn resume_needs_the_same_deck_and_initial_state() {
        let d = tempfile::tempdir().unwrap();
        let model = "# shaker 0.4.2\n# config hash aa\npair_style granular\nthermo      82000\n";
        std::fs::write(d.path().join("in.model"), model).unwrap();
        std::fs::write(d.path().join("initial.data"), b"by 0.4.2\natoms").unwrap();
        assert_eq!(
            resumable(d.path(), 2000, model, b"by 0.4.2\natoms").unwrap(),
            None
        );
        for step in [250, 1000, 500] {
            std::fs::write(d.path().join(format!("restart.{step}")), b"").unwrap();
        }
        // restarts but no output segment: nothing to continue
        assert_eq!(
            resumable(d.path(), 2000, model, b"by 0.4.2\natoms").unwrap(),
            None
        );
        std::fs::write(d.path().join("series.0.dat"), b"").unwrap();
        let later = "# shaker 0.4.3\n# config hash bb\npair_style granular\nthermo      42000\n";
        assert_eq!(
            resumable(d.path(), 2000, later, b"by 0.4.3\natoms").unwrap(),
            Some(1000)
        );
        // the newest restart before the run's end, the one LAMMPS continues from
        assert_eq!(
            resumable(d.path(), 1000, later, b"by 0.4.3\natoms").unwrap(),
            Some(500)
        );
        let other = "# shaker 0.4.2\npair_style granular/other\nthermo      82000\n";
        assert!(resumable(d.path(), 2000, other, b"by 0.4.2\natoms").is_err());
        assert!(resumable(d.path(), 2000, model, b"by 0.4.2\nother atoms").is_err());
    }
}

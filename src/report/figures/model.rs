//! Curves of a Langevin model from given parameters (the paper's Fig. 6 tool, `shaker model`):
//! the spectrum of the observable in the paper's convention,
//! `S(f) = (1/2 pi) c^T (A + i w)^-1 B B^T (A^T - i w)^-1 c` (Eq. A2; Eq. 8b for two-ou, Eq. A7
//! for tracer3), or, with a sampling step `dt`, the spectrum of the sampled process (aliasing
//! included, physics.md section 3); and the MSD of the integrated observable,
//! `2 c^T [t A^-1 - A^-2 (I - e^{-A t})] Sigma c`. Both come from [`crate::langevin::LinearSde`].

use crate::langevin::Model;
use anyhow::{bail, Result};

/// `n` log-spaced values from `lo` to `hi` (both included; `n >= 2`, `0 < lo < hi`).
pub fn log_grid(lo: f64, hi: f64, n: usize) -> Result<Vec<f64>> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        bail!("a log grid needs 0 < lo < hi, got lo = {lo}, hi = {hi}");
    }
    if n < 2 {
        bail!("a grid needs at least 2 points, got {n}");
    }
    let (a, b) = (lo.ln(), hi.ln());
    Ok((0..n)
        .map(|i| {
            if i == 0 {
                lo
            } else if i + 1 == n {
                hi
            } else {
                (a + (b - a) * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect())
}

/// The observable's spectrum at the frequencies `f` [Hz] for parameters `p` (checked by
/// [`Model::build`]); the sampled process's spectrum when `dt` is given.
pub fn spectrum(model: &dyn Model, p: &[f64], f: &[f64], dt: Option<f64>) -> Result<Vec<f64>> {
    let sde = model.build(p)?;
    let c = model.observable();
    if let Some(dt) = dt {
        if !(dt.is_finite() && dt > 0.0) {
            bail!("the sampling step dt = {dt} must be a positive number of seconds");
        }
    }
    Ok(f.iter()
        .map(|&f| match dt {
            Some(dt) => sde.sampled_spectrum(c, dt, f),
            None => sde.spectrum(c, f),
        })
        .collect())
}

/// The MSD of the integrated observable at the lags `t` [s] for parameters `p`.
pub fn msd(model: &dyn Model, p: &[f64], t: &[f64]) -> Result<Vec<f64>> {
    let sde = model.build(p)?;
    let c = model.observable();
    Ok(t.iter().map(|&t| sde.msd(c, t)).collect())
}

//! Data-driven starting points. Each model proposes a grid of its rate parameters
//! ([`Model::start_grid`]); the spectrum is linear in the noise intensities, so for every grid
//! point the free intensities are set by a non-negative least squares of the model's
//! amplitude basis spectra to the smoothed data (relative residuals), and the candidates are
//! ranked by the fit objective.

use super::objective::Problem;
use crate::langevin::{Model, ParamKind, SpectrumScales};
use nalgebra::{DMatrix, DVector};

/// Candidate full parameter vectors, best first (at most `n`).
pub fn starts(p: &Problem, scales: &SpectrumScales, n: usize) -> Vec<Vec<f64>> {
    let model = p.model;
    let info = model.params();
    let free_amp: Vec<usize> = p
        .free
        .iter()
        .copied()
        .filter(|&i| info[i].kind == ParamKind::Amplitude)
        .collect();
    let mut cands: Vec<(f64, Vec<f64>)> = vec![];
    for mut v in model.start_grid(scales) {
        // fixed values win over the grid
        for (i, x) in v.iter_mut().enumerate() {
            if !p.free.contains(&i) {
                *x = p.base[i];
            }
        }
        if v.iter()
            .enumerate()
            .any(|(i, x)| p.free.contains(&i) && !(x.is_finite() && *x > 0.0))
        {
            continue;
        }
        if !free_amp.is_empty() {
            let Some(a) = amplitudes(model, &v, &free_amp, scales) else {
                continue;
            };
            for (k, &i) in free_amp.iter().enumerate() {
                v[i] = a[k];
            }
        }
        let c = p.centred_full(&v);
        if c.is_finite() && c < super::objective::PENALTY {
            cands.push((c, v));
        }
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    // keep distinct starts: skip one that differs from a kept one by more than 30% in at
    // most one of its rates (a start that only moves a parameter the data hardly see, such
    // as the time of a slow mode below the band, is no new start)
    let mut out: Vec<Vec<f64>> = vec![];
    for (_, v) in cands {
        let close = out.iter().any(|o| {
            o.iter()
                .zip(&v)
                .enumerate()
                .filter(|(i, (a, b))| {
                    info[*i].kind != ParamKind::Amplitude && (*a / *b).ln().abs() >= 0.26
                })
                .count()
                <= 1
        });
        if !close {
            out.push(v);
        }
        if out.len() >= n {
            break;
        }
    }
    out
}

/// Non-negative least squares of `sum_k a_k S_k(f) + S_fixed(f) ~ S_data(f)` in relative
/// residuals over the smoothed data, by enumerating the active sets (<= 3 unknowns here).
/// Zero solutions are lifted to 1e-3 of the largest, so that a log-space search can start.
fn amplitudes(
    model: &dyn Model,
    v: &[f64],
    free_amp: &[usize],
    s: &SpectrumScales,
) -> Option<Vec<f64>> {
    let basis = |which: Option<usize>| -> Option<Vec<f64>> {
        let mut q = v.to_vec();
        for &i in free_amp {
            q[i] = if Some(i) == which { 1.0 } else { 0.0 };
        }
        let sde = model.build(&q).ok()?;
        let ev = sde.evaluator(model.observable(), None);
        Some(s.f.iter().map(|&f| ev.eval(f)).collect())
    };
    let offset = basis(None)?;
    let cols: Vec<Vec<f64>> = free_amp
        .iter()
        .map(|&i| basis(Some(i)))
        .collect::<Option<_>>()?;
    let m = s.f.len();
    let k = cols.len();
    let target: Vec<f64> = (0..m).map(|r| 1.0 - offset[r] / s.s[r]).collect();
    let mut best: Option<(f64, Vec<f64>)> = None;
    for mask in 1u32..(1 << k) {
        let act: Vec<usize> = (0..k).filter(|j| mask & (1 << j) != 0).collect();
        let a = DMatrix::from_fn(m, act.len(), |r, c| cols[act[c]][r] / s.s[r]);
        let b = DVector::from_vec(target.clone());
        let ata = a.transpose() * &a;
        let Some(sol) = ata
            .clone()
            .cholesky()
            .map(|ch| ch.solve(&(a.transpose() * &b)))
        else {
            continue;
        };
        if sol.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            continue;
        }
        let r = (&a * &sol - &b).norm_squared();
        if best.as_ref().is_none_or(|(br, _)| r < *br) {
            let mut full = vec![0.0; k];
            for (c, &j) in act.iter().enumerate() {
                full[j] = sol[c];
            }
            best = Some((r, full));
        }
    }
    let (_, mut a) = best?;
    let max = a.iter().cloned().fold(0.0, f64::max);
    for x in a.iter_mut() {
        if *x <= 0.0 {
            *x = 1e-3 * max;
        }
    }
    Some(a)
}

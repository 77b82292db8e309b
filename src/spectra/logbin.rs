//! Log-binning of a spectrum: `bins` intervals of equal width in log f between the lowest
//! positive frequency f_lo and the highest f_hi, edges e_j = f_lo (f_hi / f_lo)^(j / bins).
//! Ordinates at f = 0 are dropped; empty bins are dropped. In a bin holding the ordinates i,
//! with weights nu_i (their degrees of freedom):
//!
//! f = sum nu_i f_i / sum nu_i,   S = sum nu_i S_i / sum nu_i,   dof = sum nu_i,
//!
//! so that, for independent ordinates and S nearly constant across the bin, the binned value is
//! again S chi2(dof) / dof, the weight a Whittle likelihood needs.

use super::Spectrum;

/// Which bin each ordinate falls in (`None` for f <= 0), and the number of bins.
fn bin_index(f: &[f64], bins: usize) -> Vec<Option<usize>> {
    let lo = f
        .iter()
        .copied()
        .filter(|&v| v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi = f.iter().copied().fold(0.0, f64::max);
    let width = (hi / lo).ln() / bins as f64;
    f.iter()
        .map(|&v| {
            if v <= 0.0 || !lo.is_finite() {
                None
            } else if width <= 0.0 {
                Some(0)
            } else {
                Some((((v / lo).ln() / width) as usize).min(bins - 1))
            }
        })
        .collect()
}

/// Merge the ordinates of `spec` into `bins` logarithmic bins (see the module doc), summing
/// their degrees of freedom as if they were independent: exact for a boxcar periodogram, an
/// overestimate for tapered estimates (use [`log_bin_correlated`] there). Panics when
/// `bins == 0`.
pub fn log_bin(spec: &Spectrum, bins: usize) -> Spectrum {
    log_bin_correlated(spec, bins, &[])
}

/// As [`log_bin`], with the degrees of freedom of a bin of M adjacent ordinates corrected for
/// the correlation of neighbouring tapered ordinates, rho2[j - 1] = rho_j^2 for ordinates j
/// apart (from [`super::Window::ordinate_correlation`]): for the mean of M equally weighted
/// ordinates with nu each, Var = (Var_1 / M) (1 + 2 sum_{j=1}^{M-1} (1 - j/M) rho_j^2), so
/// dof = M nu_mean / (1 + 2 sum_{j=1}^{M-1} (1 - j/M) rho_j^2).
pub fn log_bin_correlated(spec: &Spectrum, bins: usize, rho2: &[f64]) -> Spectrum {
    assert!(bins > 0, "log_bin needs at least one bin");
    let idx = bin_index(&spec.f, bins);
    let mut w = vec![0.0; bins];
    let mut wf = vec![0.0; bins];
    let mut ws = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for (i, b) in idx.iter().enumerate() {
        if let Some(b) = *b {
            let nu = spec.dof[i];
            w[b] += nu;
            wf[b] += nu * spec.f[i];
            ws[b] += nu * spec.s[i];
            count[b] += 1;
        }
    }
    let mut out = Spectrum {
        f: vec![],
        s: vec![],
        dof: vec![],
    };
    for b in 0..bins {
        if count[b] == 0 || w[b] <= 0.0 {
            continue;
        }
        let m = count[b] as f64;
        let inflation: f64 = 1.0
            + 2.0
                * rho2
                    .iter()
                    .enumerate()
                    .take(count[b].saturating_sub(1))
                    .map(|(j, r)| (1.0 - (j + 1) as f64 / m) * r)
                    .sum::<f64>();
        out.f.push(wf[b] / w[b]);
        out.s.push(ws[b] / w[b]);
        out.dof.push(w[b] / inflation);
    }
    out
}

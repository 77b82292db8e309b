//! The three-variable tracer model (paper Eq. 17, as fitted through Eq. A7), with
//! `X = (omega, Omega_1, Omega_2)`, `mu = 1/tau`, `mu_i = 1/tau_i`:
//!
//! ```text
//! d omega   = -mu (omega - Omega_1 - Omega_2) dt + sqrt(2 mu q) dW
//! d Omega_1 = -(mu_1 Omega_1 + alpha omega) dt   + sqrt(2 mu_1 q_1) dW_1
//! d Omega_2 = -mu_2 Omega_2 dt                    + sqrt(2 mu_2 q_2) dW_2
//! A = [[mu, -mu, -mu], [alpha, mu_1, 0], [0, 0, mu_2]],  B = diag(sqrt(2 mu q), sqrt(2 mu_1 q_1), sqrt(2 mu_2 q_2))
//! ```
//!
//! Parameterisation (erratum, physics.md section 3): the paper is not self-consistent about
//! `alpha`. Its Eq. 17c implies the entry `(alpha mu_1, mu_1)`, its printed matrix A.2 has
//! `(mu_1, alpha)`; only `(alpha, mu_1)` reproduces its closed form Eq. A7, through which
//! Table I was fitted. So here `alpha` is a RATE in 1/s (Table I values as printed), and the
//! dimensionless coupling of Eq. 17c is `alpha * tau_1`. `alpha = 0` gives the collective
//! two-OU model for `(Omega_1, Omega_2)`; `alpha > 0` is needed for the back-scattering peak.

use super::{product, rates, Model, ParamInfo, ParamKind, SpectrumScales};
use crate::langevin::{LinearSde, Result};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Tracer coupled to a two-component local field (Eq. 17 / A7).
pub struct Tracer3;

const PARAMS: &[ParamInfo] = &[
    ParamInfo {
        name: "tau1",
        units: "s",
        kind: ParamKind::Positive,
        doc: "time of the local field's fast part Omega_1",
    },
    ParamInfo {
        name: "q1",
        units: "s^-2",
        kind: ParamKind::Amplitude,
        doc: "noise intensity of Omega_1",
    },
    ParamInfo {
        name: "tau2",
        units: "s",
        kind: ParamKind::Positive,
        doc: "time of the slow part Omega_2",
    },
    ParamInfo {
        name: "q2",
        units: "s^-2",
        kind: ParamKind::Amplitude,
        doc: "variance of Omega_2",
    },
    ParamInfo {
        name: "tau",
        units: "s",
        kind: ParamKind::Positive,
        doc: "tracer relaxation time",
    },
    ParamInfo {
        name: "q",
        units: "s^-2",
        kind: ParamKind::Amplitude,
        doc: "tracer noise intensity (~ its variance)",
    },
    ParamInfo {
        name: "alpha",
        units: "s^-1",
        kind: ParamKind::Coupling,
        doc:
            "back-coupling rate of omega on Omega_1 (Eq. A7 reading; Eq. 17c coupling = alpha tau1)",
    },
];

impl Model for Tracer3 {
    fn name(&self) -> &'static str {
        "tracer3"
    }
    fn about(&self) -> &'static str {
        "three-variable tracer model (Eq. 17 via Eq. A7): X = (omega, Omega_1, Omega_2), alpha a rate in 1/s"
    }
    fn params(&self) -> &'static [ParamInfo] {
        PARAMS
    }
    fn components(&self) -> &'static [&'static str] {
        &["omega", "Omega_1", "Omega_2"]
    }
    fn observable(&self) -> &'static [f64] {
        &[1.0, 0.0, 0.0]
    }
    fn sde(&self, p: &[f64]) -> Result<LinearSde> {
        let (mu1, q1, mu2, q2, mu, q, alpha) =
            (1.0 / p[0], p[1], 1.0 / p[2], p[3], 1.0 / p[4], p[5], p[6]);
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(3, 3, &[
            mu, -mu, -mu,
            alpha, mu1, 0.0,
            0.0, 0.0, mu2,
        ]);
        let b = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            (2.0 * mu * q).sqrt(),
            (2.0 * mu1 * q1).sqrt(),
            (2.0 * mu2 * q2).sqrt(),
        ]));
        LinearSde::new(a, b)
    }
    /// Paper Eq. A7 with `F = 2 pi f`:
    /// `S = (mu/pi) [F^4 q + F^2 (mu1^2 q + mu1 mu q1 + mu2^2 q + mu2 mu q2) + mu1^2 mu2^2 q
    ///  + mu1^2 mu2 mu q2 + mu1 mu2^2 mu q1] / [F^6 + F^4 (mu1^2 + mu2^2 + mu^2 - 2 mu alpha)
    ///  + F^2 (mu1^2 mu2^2 + mu1^2 mu^2 + 2 mu1 mu^2 alpha + mu2^2 mu^2 - 2 mu2^2 mu alpha + mu^2 alpha^2)
    ///  + mu2^2 mu^2 (alpha + mu1)^2]`.
    fn closed_spectrum(&self, p: &[f64], f: f64) -> Option<f64> {
        let (mu1, q1, mu2, q2, mu, q, al) =
            (1.0 / p[0], p[1], 1.0 / p[2], p[3], 1.0 / p[4], p[5], p[6]);
        let w2 = (2.0 * PI * f).powi(2);
        let num = w2 * w2 * q
            + w2 * (mu1 * mu1 * q + mu1 * mu * q1 + mu2 * mu2 * q + mu2 * mu * q2)
            + mu1 * mu1 * mu2 * mu2 * q
            + mu1 * mu1 * mu2 * mu * q2
            + mu1 * mu2 * mu2 * mu * q1;
        let den = w2 * w2 * w2
            + w2 * w2 * (mu1 * mu1 + mu2 * mu2 + mu * mu - 2.0 * mu * al)
            + w2 * (mu1 * mu1 * mu2 * mu2
                + mu1 * mu1 * mu * mu
                + 2.0 * mu1 * mu * mu * al
                + mu2 * mu2 * mu * mu
                - 2.0 * mu2 * mu2 * mu * al
                + mu * mu * al * al)
            + mu2 * mu2 * mu * mu * (al + mu1).powi(2);
        Some(mu / PI * num / den)
    }
    /// Eq. A7 is `(mu/pi) N(F^2) / D(F^2)` with a monic cubic `D` and a quadratic `N`: six
    /// coefficients for seven parameters, so one direction is not determined by the spectrum
    /// (the paper: "the number of independent parameters needed is actually smaller than the
    /// one used"). The paper holds `q` at the measured variance of omega.
    fn redundant(&self) -> Option<&'static str> {
        Some("q")
    }
    /// The flat direction of Eq. A7 in closed form. The denominator is `|det(A + iF)|^2`, fixed
    /// by the eigenvalues of `A`: `mu_2` and those of `[[mu, -mu], [alpha, mu_1]]`, i.e. the
    /// trace `mu + mu_1` and determinant `mu (mu_1 + alpha)`. The numerator times `mu` has the
    /// coefficients `m_2 = mu q`, `m_1 = mu (mu_1^2 q + mu_1 mu q_1 + mu_2^2 q + mu_2 mu q_2)`,
    /// `m_0 = mu (mu_1^2 mu_2^2 q + mu_1^2 mu_2 mu q_2 + mu_1 mu_2^2 mu q_1)`. With `q' = value`:
    /// `mu' = m_2 / q'`, `mu_1' = mu + mu_1 - mu'`, `alpha' = mu (mu_1 + alpha) / mu' - mu_1'`,
    /// `mu_2' = mu_2`, and `(q_1', q_2')` from the two linear equations for `m_1`, `m_0`.
    fn along_flat(&self, p: &[f64], value: f64) -> Option<Vec<f64>> {
        let (mu1, q1, mu2, q2, mu, q, al) =
            (1.0 / p[0], p[1], 1.0 / p[2], p[3], 1.0 / p[4], p[5], p[6]);
        let m1 = mu * (mu1 * mu1 * q + mu1 * mu * q1 + mu2 * mu2 * q + mu2 * mu * q2);
        let m0 = mu
            * (mu1 * mu1 * mu2 * mu2 * q + mu1 * mu1 * mu2 * mu * q2 + mu1 * mu2 * mu2 * mu * q1);
        let qn = value;
        let mun = mu * q / qn;
        let mu1n = mu + mu1 - mun;
        let aln = mu * (mu1 + al) / mun - mu1n;
        // a q1' + b q2' = r1, a mu2^2 q1' + b mu1'^2 q2' = r2
        let (a, b) = (mun * mun * mu1n, mun * mun * mu2);
        let r1 = m1 - mun * qn * (mu1n * mu1n + mu2 * mu2);
        let r2 = m0 - mun * qn * mu1n * mu1n * mu2 * mu2;
        let det = a * b * (mu1n * mu1n - mu2 * mu2);
        let q1n = b * (r1 * mu1n * mu1n - r2) / det;
        let q2n = a * (r2 - mu2 * mu2 * r1) / det;
        let out = vec![1.0 / mu1n, q1n, p[2], q2n, 1.0 / mun, qn, aln];
        let ok = mun > 0.0
            && mu1n > 0.0
            && q1n >= 0.0
            && q2n >= 0.0
            && out.iter().all(|v| v.is_finite());
        (ok && self.build(&out).is_ok()).then_some(out)
    }
    /// `tau < tau1 < tau2` from a log grid of corner frequencies (two per decade: with `q`
    /// held the intensities cannot make up for a `tau` far from the truth, and a coarser grid
    /// lets every start fall into the basin of a spurious slow mode), `alpha tau1` in 0.1..3.
    fn start_grid(&self, s: &SpectrumScales) -> Vec<Vec<f64>> {
        let r = rates(&s.freq_grid_per_decade(0.1, 3.0, 2.0));
        let mut out = vec![];
        for v in product(&[r.clone(), r.clone(), r]) {
            let (mu, mu1, mu2) = (v[0], v[1], v[2]);
            if !(mu > 2.0 * mu1 && mu1 > 2.0 * mu2) {
                continue;
            }
            for c in [0.1, 0.3, 1.0, 3.0] {
                out.push(vec![1.0 / mu1, 1.0, 1.0 / mu2, 1.0, 1.0 / mu, 1.0, c * mu1]);
            }
        }
        out
    }
}

//! The collective two-OU model (paper Eq. 7-8): `Omega = Omega_1 + Omega_2`, two independent
//! OU processes `(tau_1, q_1)` (fast) and `(tau_2, q_2)` (slow).
//! `S(f) = sum_i q_i tau_i / (pi [1 + (2 pi f tau_i)^2])` (Eq. 8b),
//! `MSD(t) = sum_i [2 q_i tau_i t + 2 q_i tau_i^2 (e^{-t/tau_i} - 1)]` (Eq. 8a).

use super::ou::{ou_msd, ou_spectrum};
use super::{product, rates, Model, ParamInfo, ParamKind, SpectrumScales};
use crate::langevin::{LinearSde, Result};
use nalgebra::DMatrix;

/// Two independent OU processes summed (Eq. 7 with alpha = 0).
pub struct TwoOu;

const PARAMS: &[ParamInfo] = &[
    ParamInfo {
        name: "tau1",
        units: "s",
        kind: ParamKind::Positive,
        doc: "time of the fast component Omega_1",
    },
    ParamInfo {
        name: "q1",
        units: "s^-2",
        kind: ParamKind::Amplitude,
        doc: "variance of Omega_1",
    },
    ParamInfo {
        name: "tau2",
        units: "s",
        kind: ParamKind::Positive,
        doc: "time of the slow component Omega_2",
    },
    ParamInfo {
        name: "q2",
        units: "s^-2",
        kind: ParamKind::Amplitude,
        doc: "variance of Omega_2",
    },
];

impl Model for TwoOu {
    fn name(&self) -> &'static str {
        "two-ou"
    }
    fn about(&self) -> &'static str {
        "collective two-OU model (Eq. 7-8): Omega = Omega_1 + Omega_2, independent OU (tau1, q1), (tau2, q2)"
    }
    fn params(&self) -> &'static [ParamInfo] {
        PARAMS
    }
    fn components(&self) -> &'static [&'static str] {
        &["Omega_1", "Omega_2"]
    }
    fn observable(&self) -> &'static [f64] {
        &[1.0, 1.0]
    }
    fn sde(&self, p: &[f64]) -> Result<LinearSde> {
        let (t1, q1, t2, q2) = (p[0], p[1], p[2], p[3]);
        LinearSde::new(
            DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0 / t1, 1.0 / t2])),
            DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
                (2.0 * q1 / t1).sqrt(),
                (2.0 * q2 / t2).sqrt(),
            ])),
        )
    }
    fn closed_spectrum(&self, p: &[f64], f: f64) -> Option<f64> {
        Some(ou_spectrum(p[0], p[1], f) + ou_spectrum(p[2], p[3], f))
    }
    fn closed_msd(&self, p: &[f64], t: f64) -> Option<f64> {
        Some(ou_msd(p[0], p[1], t) + ou_msd(p[2], p[3], t))
    }
    fn start_grid(&self, s: &SpectrumScales) -> Vec<Vec<f64>> {
        let r = rates(&s.freq_grid(0.1, 3.0, 9));
        product(&[r.clone(), r])
            .into_iter()
            .filter(|v| v[0] > 2.0 * v[1])
            .map(|v| vec![1.0 / v[0], 1.0, 1.0 / v[1], 1.0])
            .collect()
    }
    /// The fast component is `Omega_1`: swap the pairs when `tau1 > tau2` (only when none of
    /// the four is held fixed).
    fn canonical(&self, p: &mut [f64], fixed: &[bool]) {
        if p[0] > p[2] && !fixed.iter().any(|f| *f) {
            p.swap(0, 2);
            p.swap(1, 3);
        }
    }
}

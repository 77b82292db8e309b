//! The model of Baldovin et al. (paper Eq. 5), with `z = theta - theta_0`,
//! `X = (z, omega, omega_0)`:
//!
//! ```text
//! dz = (omega - omega_0) dt
//! d omega   = (-A_1 omega - A_2 z) dt + sqrt(2 B) dW
//! d omega_0 = -A_0 omega_0 dt         + sqrt(2 B_0) dW_0
//! ```
//!
//! Closed form (derived here, `w = 2 pi f`):
//! `S_omega(f) = (1/pi) [B w^2 + B_0 A_2^2 / (A_0^2 + w^2)] / [(A_2 - w^2)^2 + A_1^2 w^2]`.

use super::{product, rates, Model, ParamInfo, ParamKind, SpectrumScales};
use crate::langevin::{LinearSde, Result};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// Baldovin et al. (Eq. 5).
pub struct Baldovin;

const PARAMS: &[ParamInfo] = &[
    ParamInfo {
        name: "A1",
        units: "s^-1",
        kind: ParamKind::Positive,
        doc: "tracer damping rate",
    },
    ParamInfo {
        name: "A2",
        units: "s^-2",
        kind: ParamKind::Positive,
        doc: "tracer-cage stiffness",
    },
    ParamInfo {
        name: "B",
        units: "s^-3",
        kind: ParamKind::Amplitude,
        doc: "tracer diffusion",
    },
    ParamInfo {
        name: "A0",
        units: "s^-1",
        kind: ParamKind::Positive,
        doc: "cage damping rate",
    },
    ParamInfo {
        name: "B0",
        units: "s^-3",
        kind: ParamKind::Amplitude,
        doc: "cage diffusion",
    },
];

impl Model for Baldovin {
    fn name(&self) -> &'static str {
        "baldovin"
    }
    fn about(&self) -> &'static str {
        "Baldovin et al. (Eq. 5): X = (z = theta - theta_0, omega, omega_0)"
    }
    fn params(&self) -> &'static [ParamInfo] {
        PARAMS
    }
    fn components(&self) -> &'static [&'static str] {
        &["z", "omega", "omega_0"]
    }
    fn observable(&self) -> &'static [f64] {
        &[0.0, 1.0, 0.0]
    }
    fn sde(&self, p: &[f64]) -> Result<LinearSde> {
        let (a1, a2, b, a0, b0) = (p[0], p[1], p[2], p[3], p[4]);
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(3, 3, &[
            0.0, -1.0, 1.0,
            a2, a1, 0.0,
            0.0, 0.0, a0,
        ]);
        let bm = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            0.0,
            (2.0 * b).sqrt(),
            (2.0 * b0).sqrt(),
        ]));
        LinearSde::new(a, bm)
    }
    fn closed_spectrum(&self, p: &[f64], f: f64) -> Option<f64> {
        let (a1, a2, b, a0, b0) = (p[0], p[1], p[2], p[3], p[4]);
        let w2 = (2.0 * PI * f).powi(2);
        Some((b * w2 + b0 * a2 * a2 / (a0 * a0 + w2)) / (PI * ((a2 - w2).powi(2) + a1 * a1 * w2)))
    }
    fn start_grid(&self, s: &SpectrumScales) -> Vec<Vec<f64>> {
        let r = rates(&s.freq_grid(0.3, 3.0, 6));
        let k: Vec<f64> = r.iter().map(|w| w * w).collect();
        product(&[r.clone(), k, rates(&s.freq_grid(0.1, 1.0, 5))])
            .into_iter()
            .map(|v| vec![v[0], v[1], 1.0, v[2], 1.0])
            .collect()
    }
}

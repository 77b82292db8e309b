//! One Ornstein-Uhlenbeck process: `dx = -x/tau dt + sqrt(2 q / tau) dW`.
//! `S(f) = q tau / (pi [1 + (2 pi f tau)^2])`, `MSD(t) = 2 q tau t + 2 q tau^2 (e^{-t/tau} - 1)`.

use super::{rates, Model, ParamInfo, ParamKind, SpectrumScales};
use crate::langevin::{g2, LinearSde, Result};
use nalgebra::DMatrix;
use std::f64::consts::PI;

/// One OU process (`tau` [s], `q` = variance [s^-2]).
pub struct Ou;

const PARAMS: &[ParamInfo] = &[
    ParamInfo {
        name: "tau",
        units: "s",
        kind: ParamKind::Positive,
        doc: "relaxation time",
    },
    ParamInfo {
        name: "q",
        units: "s^-2",
        kind: ParamKind::Amplitude,
        doc: "stationary variance",
    },
];

impl Model for Ou {
    fn name(&self) -> &'static str {
        "ou"
    }
    fn about(&self) -> &'static str {
        "one Ornstein-Uhlenbeck process: dx = -x/tau dt + sqrt(2 q/tau) dW"
    }
    fn params(&self) -> &'static [ParamInfo] {
        PARAMS
    }
    fn components(&self) -> &'static [&'static str] {
        &["omega"]
    }
    fn observable(&self) -> &'static [f64] {
        &[1.0]
    }
    fn sde(&self, p: &[f64]) -> Result<LinearSde> {
        let (tau, q) = (p[0], p[1]);
        LinearSde::new(
            DMatrix::from_element(1, 1, 1.0 / tau),
            DMatrix::from_element(1, 1, (2.0 * q / tau).sqrt()),
        )
    }
    fn closed_spectrum(&self, p: &[f64], f: f64) -> Option<f64> {
        Some(ou_spectrum(p[0], p[1], f))
    }
    fn closed_msd(&self, p: &[f64], t: f64) -> Option<f64> {
        Some(ou_msd(p[0], p[1], t))
    }
    fn start_grid(&self, s: &SpectrumScales) -> Vec<Vec<f64>> {
        rates(&s.freq_grid(0.3, 3.0, 12))
            .into_iter()
            .map(|mu| vec![1.0 / mu, 1.0])
            .collect()
    }
}

/// OU spectrum in the paper's convention: `q tau / (pi [1 + (2 pi f tau)^2])` (Eq. 8b, one term).
pub fn ou_spectrum(tau: f64, q: f64, f: f64) -> f64 {
    let x = 2.0 * PI * f * tau;
    q * tau / (PI * (1.0 + x * x))
}

/// OU MSD of the integral: `2 q tau t + 2 q tau^2 (e^{-t/tau} - 1)` (Eq. 8a, one term),
/// evaluated as `2 q t^2 g2(t/tau)` without cancellation.
pub fn ou_msd(tau: f64, q: f64, t: f64) -> f64 {
    2.0 * q * t * t * g2(t.abs() / tau)
}

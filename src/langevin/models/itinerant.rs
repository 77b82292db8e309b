//! The itinerant oscillator of Lasanta & Puglisi (paper Eq. 1), with `z = theta - theta_0`
//! and `X = (z, omega, omega_0)`:
//!
//! ```text
//! dz = (omega - omega_0) dt
//! I   d omega   = (-gamma omega - k z) dt     + sqrt(2 gamma T) dW
//! I_0 d omega_0 = (-gamma_0 omega_0 + k z) dt + sqrt(2 gamma_0 T_0) dW_0
//! ```
//!
//! Closed form (derived here from the Fourier transform of the equations, `s = i 2 pi f`,
//! `P = I s + gamma`, `P_0 = I_0 s + gamma_0`, `D = s P P_0 + k (P + P_0)`):
//! `S_omega(f) = (1/2 pi) [2 gamma T |s P_0 + k|^2 + 2 gamma_0 T_0 k^2] / |D|^2`.
//! The spectrum of omega depends on the seven parameters only through six combinations
//! (`gamma/I, k/I, gamma_0/I_0, k/I_0, gamma T/I^2, gamma_0 T_0/I_0^2`), so a fit holds `I = 1`
//! unless told otherwise.

use super::{product, rates, Model, ParamInfo, ParamKind, SpectrumScales};
use crate::langevin::{LinearSde, Result};
use nalgebra::DMatrix;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Itinerant oscillator (Eq. 1).
pub struct Itinerant;

const PARAMS: &[ParamInfo] = &[
    ParamInfo {
        name: "I",
        units: "kg m^2",
        kind: ParamKind::Positive,
        doc: "tracer inertia",
    },
    ParamInfo {
        name: "gamma",
        units: "kg m^2/s",
        kind: ParamKind::Positive,
        doc: "tracer friction",
    },
    ParamInfo {
        name: "k",
        units: "kg m^2/s^2",
        kind: ParamKind::Positive,
        doc: "tracer-cage spring constant",
    },
    ParamInfo {
        name: "T",
        units: "kg m^2/s^2",
        kind: ParamKind::Amplitude,
        doc: "tracer temperature",
    },
    ParamInfo {
        name: "I0",
        units: "kg m^2",
        kind: ParamKind::Positive,
        doc: "cage inertia",
    },
    ParamInfo {
        name: "gamma0",
        units: "kg m^2/s",
        kind: ParamKind::Positive,
        doc: "cage friction",
    },
    ParamInfo {
        name: "T0",
        units: "kg m^2/s^2",
        kind: ParamKind::Amplitude,
        doc: "cage temperature",
    },
];

impl Model for Itinerant {
    fn name(&self) -> &'static str {
        "itinerant"
    }
    fn about(&self) -> &'static str {
        "itinerant oscillator (Eq. 1): X = (z = theta - theta_0, omega, omega_0)"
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
        let (i, g, k, t, i0, g0, t0) = (p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(3, 3, &[
            0.0, -1.0, 1.0,
            k / i, g / i, 0.0,
            -k / i0, 0.0, g0 / i0,
        ]);
        let b = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
            0.0,
            (2.0 * g * t).sqrt() / i,
            (2.0 * g0 * t0).sqrt() / i0,
        ]));
        LinearSde::new(a, b)
    }
    fn closed_spectrum(&self, p: &[f64], f: f64) -> Option<f64> {
        let (i, g, k, t, i0, g0, t0) = (p[0], p[1], p[2], p[3], p[4], p[5], p[6]);
        let s = Complex64::new(0.0, 2.0 * PI * f);
        let pp = s * i + g;
        let p0 = s * i0 + g0;
        let d = s * pp * p0 + (pp + p0) * k;
        Some(
            (2.0 * g * t * (s * p0 + k).norm_sqr() + 2.0 * g0 * t0 * k * k)
                / (2.0 * PI * d.norm_sqr()),
        )
    }
    fn default_fixed(&self) -> &'static [(&'static str, f64)] {
        &[("I", 1.0)]
    }
    /// With `I = 1`: `gamma` and `gamma0/I0` on a rate grid, `k = (2 pi f)^2`, `I0/I` in 1..1000.
    fn start_grid(&self, s: &SpectrumScales) -> Vec<Vec<f64>> {
        let r = rates(&s.freq_grid(0.3, 3.0, 6));
        let k: Vec<f64> = r.iter().map(|w| w * w).collect();
        product(&[r.clone(), k, vec![1.0, 10.0, 100.0, 1000.0], r])
            .into_iter()
            .map(|v| vec![1.0, v[0], v[1], 1.0, v[2], v[3] * v[2], 1.0])
            .collect()
    }
}

//! Shared helpers of the spectra tests: exactly sampled Ornstein-Uhlenbeck series and the OU
//! formulas (physics.md section 3, model 1), written out here so the tests do not depend on the
//! langevin module.
#![allow(dead_code)]

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

/// OU of variance q and time tau sampled exactly at step dt, stationary start:
/// x_{k+1} = phi x_k + sqrt(q (1 - phi^2)) xi_k, phi = exp(-dt / tau).
pub fn ou(tau: f64, q: f64, dt: f64, n: usize, seed: u64) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let phi = (-dt / tau).exp();
    let sd = (q * (1.0 - phi * phi)).sqrt();
    let mut x = Vec::with_capacity(n);
    let z: f64 = StandardNormal.sample(&mut rng);
    let mut v = q.sqrt() * z;
    for _ in 0..n {
        x.push(v);
        let xi: f64 = StandardNormal.sample(&mut rng);
        v = phi * v + sd * xi;
    }
    x
}

/// Gaussian random walk with unit steps (and a drift, to make the cancellation hard).
pub fn random_walk(n: usize, drift: f64, seed: u64) -> Vec<f64> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut v = 0.0;
    (0..n)
        .map(|_| {
            let xi: f64 = StandardNormal.sample(&mut rng);
            v += drift + xi;
            v
        })
        .collect()
}

/// Continuous OU spectrum in the paper's convention, S(f) = q tau / (pi [1 + (2 pi f tau)^2]).
pub fn ou_spectrum(tau: f64, q: f64, f: f64) -> f64 {
    let w = 2.0 * std::f64::consts::PI * f * tau;
    q * tau / (std::f64::consts::PI * (1.0 + w * w))
}

/// Spectrum of the OU sampled at step dt (aliasing included, physics.md section 3):
/// S_d(f) = (dt / 2 pi) q (1 - phi^2) / (1 - 2 phi cos(2 pi f dt) + phi^2).
pub fn ou_sampled_spectrum(tau: f64, q: f64, dt: f64, f: f64) -> f64 {
    let phi = (-dt / tau).exp();
    dt / (2.0 * std::f64::consts::PI) * q * (1.0 - phi * phi)
        / (1.0 - 2.0 * phi * (2.0 * std::f64::consts::PI * f * dt).cos() + phi * phi)
}

/// MSD of Theta = int Omega for an OU Omega: 2 q tau t + 2 q tau^2 (exp(-t / tau) - 1).
pub fn ou_theta_msd(tau: f64, q: f64, t: f64) -> f64 {
    2.0 * q * tau * t + 2.0 * q * tau * tau * ((-t / tau).exp() - 1.0)
}

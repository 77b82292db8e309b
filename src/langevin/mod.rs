//! Linear Langevin models: the general linear SDE `dX = -A X dt + B dW` (independent unit
//! white noises) and the named models of Plati & Puglisi built on it.
//!
//! For any such model ([`LinearSde`], formulas in `shared/spec/physics.md` section 3):
//! - spectral matrix `S(f) = (1/2 pi) (A + i w)^-1 B B^T (A^T - i w)^-1`, `w = 2 pi f`
//!   (paper Eq. A2), in the paper's convention (`S(f) = |dt sum x_n e^{-i w n dt}|^2 / (2 pi T)`);
//! - stationary covariance `Sigma` from the Lyapunov equation `A Sigma + Sigma A^T = B B^T`;
//! - autocovariance `C(t) = exp(-A t) Sigma`, `t >= 0`;
//! - MSD of the time integral of an observable `c^T X`:
//!   `2 c^T [ t A^-1 - A^-2 (I - exp(-A t)) ] Sigma c`;
//! - exact sampling at step `dt`: `X_{n+1} = Phi X_n + xi_n`, `Phi = exp(-A dt)`,
//!   `xi ~ N(0, Sigma - Phi Sigma Phi^T)`;
//! - the spectrum of the sampled process (aliasing included):
//!   `S_d(f) = (dt/2 pi) [ (I - Phi e^{-i w dt})^-1 Sigma + Sigma (I - Phi^T e^{i w dt})^-1 - Sigma ]`;
//! - the expected periodogram of a record of `N` samples ([`LinearSde::expected_periodogram`])
//!   and the exact likelihood of a sampled series ([`LinearSde::neg_log_likelihood`]).
//!
//! The named models ([`models`]) give their parameters the paper's names and provide the closed
//! forms the paper prints, which the tests compare with the matrix formulas.

mod evaluator;
mod kalman;
pub mod models;
mod sde;
mod simulate;

pub use evaluator::{SpectrumEvaluator, HANN_EXACT_ORDINATES};
pub use models::{by_name, Model, ParamInfo, ParamKind, SpectrumScales, MODEL_NAMES};
pub use sde::{integrated_propagators, lyapunov, LinearSde};

/// Errors of the Langevin module.
#[derive(Debug, thiserror::Error)]
pub enum LangevinError {
    /// `A` has an eigenvalue with a non-positive real part: no stationary state.
    #[error(
        "unstable model: the drift matrix A has eigenvalues {eigenvalues} (all real parts must be > 0 \
         for a stationary process)"
    )]
    Unstable { eigenvalues: String },
    /// Matrices of the wrong shape or with non-finite entries.
    #[error("bad linear SDE: {0}")]
    Shape(String),
    /// A parameter outside its domain.
    #[error("model {model}: parameter {name} = {value}: {why}")]
    Param {
        model: &'static str,
        name: String,
        value: f64,
        why: String,
    },
    /// Wrong number of parameters for a model.
    #[error("model {model} takes {expected} parameters ({names}), got {got}")]
    Arity {
        model: &'static str,
        expected: usize,
        got: usize,
        names: String,
    },
    /// A numerical step failed (singular system, covariance not positive semi-definite).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

pub type Result<T> = std::result::Result<T, LangevinError>;

/// `(x - 1 + e^{-x}) / x^2`, accurate for all `x >= 0` (series below 0.05). It gives the OU
/// MSD without cancellation: `2 q tau t + 2 q tau^2 (e^{-t/tau} - 1) = 2 q t^2 g2(t/tau)`.
pub fn g2(x: f64) -> f64 {
    if x.abs() < 0.05 {
        // sum_{n>=2} (-x)^(n-2) / n!
        let mut term = 0.5;
        let mut s = 0.0;
        for n in 2..20 {
            s += term;
            term *= -x / (n as f64 + 1.0);
        }
        s
    } else {
        (x + (-x).exp_m1()) / (x * x)
    }
}

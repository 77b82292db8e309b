//! Named models over [`LinearSde`], one file each, parameters named as in the paper
//! (`shared/spec/physics.md` section 3). Adding a model is adding a file and a line in
//! [`by_name`].
//!
//! Every model's spectrum is linear in its noise intensities (the parameters of kind
//! [`ParamKind::Amplitude`]: `q`, `q_1`, `T`, `B`...): the fitter uses this to turn a grid of
//! the other parameters into complete starting points by a non-negative linear least squares.

mod baldovin;
mod itinerant;
mod ou;
mod tracer3;
mod two_ou;

pub use baldovin::Baldovin;
pub use itinerant::Itinerant;
pub use ou::Ou;
pub use tracer3::Tracer3;
pub use two_ou::TwoOu;

use super::{LangevinError, LinearSde, Result};

/// The model names accepted by [`by_name`] (and by the CLI).
pub const MODEL_NAMES: &[&str] = &["ou", "two-ou", "tracer3", "itinerant", "baldovin"];

/// Look up a model by its CLI name.
pub fn by_name(name: &str) -> Option<Box<dyn Model>> {
    Some(match name {
        "ou" => Box::new(Ou),
        "two-ou" => Box::new(TwoOu),
        "tracer3" => Box::new(Tracer3),
        "itinerant" => Box::new(Itinerant),
        "baldovin" => Box::new(Baldovin),
        _ => return None,
    })
}

/// What a parameter is; it sets its domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A time, rate, inertia, friction or stiffness: must be > 0.
    Positive,
    /// A noise intensity (variance, temperature, diffusion): must be >= 0; the spectrum is
    /// linear in it.
    Amplitude,
    /// A coupling of either sign (limited only by stability).
    Coupling,
}

/// Name, units and meaning of one parameter.
#[derive(Debug, Clone, Copy)]
pub struct ParamInfo {
    pub name: &'static str,
    pub units: &'static str,
    pub kind: ParamKind,
    pub doc: &'static str,
}

/// Coarse features of a measured spectrum, from which models build their grids of
/// starting values (so a user never supplies one).
#[derive(Debug, Clone)]
pub struct SpectrumScales {
    /// Lowest and highest frequency fitted [Hz].
    pub fmin: f64,
    pub fmax: f64,
    /// `4 pi integral S df` over the fitted band: the variance of the observable seen there.
    pub variance: f64,
    /// A smoothed copy of the spectrum (a few points per decade).
    pub f: Vec<f64>,
    pub s: Vec<f64>,
}

impl SpectrumScales {
    /// `n` log-spaced frequencies from `fmin * lo` to `fmax * hi`.
    pub fn freq_grid(&self, lo: f64, hi: f64, n: usize) -> Vec<f64> {
        let (a, b) = ((self.fmin * lo).ln(), (self.fmax * hi).ln());
        (0..n)
            .map(|i| (a + (b - a) * i as f64 / (n.max(2) - 1) as f64).exp())
            .collect()
    }

    /// Log-spaced frequencies from `fmin * lo` to `fmax * hi`, `per_decade` of them per
    /// decade (at least 2): a grid as fine for a 10^7-sample series as for a short one.
    pub fn freq_grid_per_decade(&self, lo: f64, hi: f64, per_decade: f64) -> Vec<f64> {
        let decades = (self.fmax * hi / (self.fmin * lo)).log10();
        self.freq_grid(lo, hi, ((decades * per_decade).ceil() as usize + 1).max(2))
    }
}

/// A named linear Langevin model.
pub trait Model: Send + Sync {
    /// CLI name (`ou`, `two-ou`, ...).
    fn name(&self) -> &'static str;
    /// One line: the paper's equation and the variables.
    fn about(&self) -> &'static str;
    /// Parameters, in the order of every parameter slice.
    fn params(&self) -> &'static [ParamInfo];
    /// Names of the state variables (the order of `X`).
    fn components(&self) -> &'static [&'static str];
    /// The observed quantity `c^T X` (the tracer's or the collective angular velocity).
    fn observable(&self) -> &'static [f64];
    /// The SDE for valid parameters (call [`Model::build`], which checks them first).
    fn sde(&self, p: &[f64]) -> Result<LinearSde>;
    /// The paper's closed form of the observable's spectrum, where it gives one.
    fn closed_spectrum(&self, _p: &[f64], _f: f64) -> Option<f64> {
        None
    }
    /// The paper's closed form of the MSD of the integrated observable, where it gives one.
    fn closed_msd(&self, _p: &[f64], _t: f64) -> Option<f64> {
        None
    }
    /// Starting points for a fit: full parameter vectors whose amplitudes are placeholders
    /// (the fitter solves for them), built from the data's scales.
    fn start_grid(&self, scales: &SpectrumScales) -> Vec<Vec<f64>>;
    /// Parameters held fixed unless the user says otherwise (a redundant parametrisation).
    fn default_fixed(&self) -> &'static [(&'static str, f64)] {
        &[]
    }
    /// A parameter the observable's spectrum does not determine when all the others are free
    /// (the model has more parameters than the spectrum has independent coefficients); the
    /// fitter warns when it is left free.
    fn redundant(&self) -> Option<&'static str> {
        None
    }
    /// For a model with a [`Model::redundant`] parameter: the parameters with the same
    /// observable spectrum and the redundant one set to `value` (a move along the flat
    /// direction), `None` where no valid such set exists. The fitter explores with the
    /// redundant parameter free (a well-posed search up to that direction) and moves each
    /// candidate onto a user's fixed value with this.
    fn along_flat(&self, _p: &[f64], _value: f64) -> Option<Vec<f64>> {
        None
    }
    /// Put fitted parameters in canonical order (e.g. the fast OU first); `fixed` marks the
    /// parameters the fit held, which must not move.
    fn canonical(&self, _p: &mut [f64], _fixed: &[bool]) {}

    /// Check the parameters (count, domain) and build the SDE; errors name the parameter.
    fn build(&self, p: &[f64]) -> Result<LinearSde> {
        let info = self.params();
        if p.len() != info.len() {
            return Err(LangevinError::Arity {
                model: self.name(),
                expected: info.len(),
                got: p.len(),
                names: info.iter().map(|i| i.name).collect::<Vec<_>>().join(" "),
            });
        }
        for (i, v) in info.iter().zip(p) {
            let (ok, why) = match i.kind {
                ParamKind::Positive => (v.is_finite() && *v > 0.0, "must be > 0"),
                ParamKind::Amplitude => (v.is_finite() && *v >= 0.0, "must be >= 0"),
                ParamKind::Coupling => (v.is_finite(), "must be finite"),
            };
            if !ok {
                return Err(LangevinError::Param {
                    model: self.name(),
                    name: i.name.into(),
                    value: *v,
                    why: why.into(),
                });
            }
        }
        self.sde(p)
    }

    /// Index of a parameter by name.
    fn param_index(&self, name: &str) -> Option<usize> {
        self.params().iter().position(|i| i.name == name)
    }
}

/// Cartesian product of per-parameter value lists.
pub(crate) fn product(lists: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut out = vec![vec![]];
    for l in lists {
        out = out
            .iter()
            .flat_map(|p| l.iter().map(move |v| [p.as_slice(), &[*v]].concat()))
            .collect();
    }
    out
}

/// Rates `2 pi f` for the frequencies `f`.
pub(crate) fn rates(f: &[f64]) -> Vec<f64> {
    f.iter().map(|f| 2.0 * std::f64::consts::PI * f).collect()
}

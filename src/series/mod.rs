//! Time series of the collective rotation: Omega(t), Omega_I(t), blade omega(t), Theta(t) and
//! the forward moving average Omega_s (physics.md section 2).

pub mod table;

/// Rule for grains on the axis: a grain with x^2 + y^2 below `AXIS_R2_MIN` [m^2] contributes zero to the paper's Omega and is
/// still counted in N. Its angular velocity about the axis is undefined (0/0); counting it as
/// zero keeps Omega finite and unbiased for a bed rotating rigidly (such a grain carries no
/// angular momentum either). LAMMPS decks use the same rule through the same threshold.
pub const AXIS_R2_MIN: f64 = 1e-12;

/// Collective angular velocity of one snapshot as the paper defines it (physics.md section 2):
/// Omega = (1/N) sum_i (x_i v_y,i - y_i v_x,i) / (x_i^2 + y_i^2), positions measured from the
/// cylinder axis (x, y already relative to it). Grains with r^2 < `AXIS_R2_MIN` count as zero.
/// Returns 0 for an empty snapshot.
pub fn omega_paper(x: &[f64], y: &[f64], vx: &[f64], vy: &[f64]) -> f64 {
    let n = x.len();
    if n == 0 {
        return 0.0;
    }
    let mut s = 0.0;
    for i in 0..n {
        let r2 = x[i] * x[i] + y[i] * y[i];
        if r2 >= AXIS_R2_MIN {
            s += (x[i] * vy[i] - y[i] * vx[i]) / r2;
        }
    }
    s / n as f64
}

/// The paper's Omega over a ring (physics.md section 2, "Omega beyond a minimum radius"):
/// Omega_ring(t) = (1/N_ring(t)) sum_{i in ring(t)} (x_i v_y,i - y_i v_x,i) / (x_i^2 + y_i^2),
/// ring(t) = { i : r_min <= r_i(t) <= r_max }, r_i = sqrt(x_i^2 + y_i^2) the distance from the
/// axis at that instant. The mean is over the grains CURRENTLY in the ring, so N_ring varies
/// from sample to sample; an empty ring gives 0. With r_min = 0, grains with r^2 <
/// [`AXIS_R2_MIN`] count zero and are counted in N_ring, as in [`omega_paper`] (which is the
/// ring [0, R] of a container of radius R). Positions are relative to the axis.
pub fn omega_ring(x: &[f64], y: &[f64], vx: &[f64], vy: &[f64], ring: [f64; 2]) -> f64 {
    let (lo2, hi2) = (ring[0] * ring[0], ring[1] * ring[1]);
    let (mut s, mut n) = (0.0, 0usize);
    for i in 0..x.len() {
        let r2 = x[i] * x[i] + y[i] * y[i];
        if (lo2..=hi2).contains(&r2) {
            n += 1;
            if r2 >= AXIS_R2_MIN {
                s += (x[i] * vy[i] - y[i] * vx[i]) / r2;
            }
        }
    }
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// Rigid-rotation estimator Omega_I = sum_i L_z,i / sum_i r_i^2 (per unit mass, equal masses):
/// sum (x v_y - y v_x) / sum (x^2 + y^2). Returns 0 when every grain is on the axis.
pub fn omega_inertia(x: &[f64], y: &[f64], vx: &[f64], vy: &[f64]) -> f64 {
    let (mut lz, mut r2) = (0.0, 0.0);
    for i in 0..x.len() {
        lz += x[i] * vy[i] - y[i] * vx[i];
        r2 += x[i] * x[i] + y[i] * y[i];
    }
    if r2 > 0.0 {
        lz / r2
    } else {
        0.0
    }
}

/// Errors of the series helpers.
#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
    /// A window or step that does not fit the series.
    #[error("moving average: {0}")]
    Window(String),
}

/// Which snapshot estimator of the collective angular velocity to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OmegaEstimator {
    /// The paper's mean of per-grain angular velocities ([`omega_paper`]).
    #[default]
    Paper,
    /// The rigid-rotation estimator sum L_z / sum r^2 ([`omega_inertia`]).
    Inertia,
}

impl OmegaEstimator {
    /// Evaluate on one snapshot (positions relative to the axis).
    pub fn eval(self, x: &[f64], y: &[f64], vx: &[f64], vy: &[f64]) -> f64 {
        match self {
            Self::Paper => omega_paper(x, y, vx, vy),
            Self::Inertia => omega_inertia(x, y, vx, vy),
        }
    }
}

/// Streaming cumulative integral Theta(t) = integral_0^t Omega dt' (physics.md section 2) by the
/// trapezoid rule on the sampling grid: Theta_0 = 0, Theta_k = Theta_{k-1} + dt (Omega_{k-1} +
/// Omega_k) / 2. Feeding a series in chunks gives the same numbers as [`theta`] on the whole.
#[derive(Debug, Clone)]
pub struct ThetaIntegrator {
    dt: f64,
    prev: Option<f64>,
    theta: f64,
}

impl ThetaIntegrator {
    pub fn new(dt: f64) -> Self {
        Self {
            dt,
            prev: None,
            theta: 0.0,
        }
    }

    /// Append Theta for the samples `omega` (one output per input) to `out`.
    pub fn push(&mut self, omega: &[f64], out: &mut Vec<f64>) {
        out.reserve(omega.len());
        for &w in omega {
            if let Some(p) = self.prev {
                self.theta += 0.5 * self.dt * (p + w);
            }
            self.prev = Some(w);
            out.push(self.theta);
        }
    }
}

/// Absolute angle Theta_k = integral_0^{k dt} Omega dt' on the sampling grid, trapezoid rule
/// (see [`ThetaIntegrator`]); same length as `omega`, Theta_0 = 0.
pub fn theta(omega: &[f64], dt: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(omega.len());
    ThetaIntegrator::new(dt).push(omega, &mut out);
    out
}

/// Forward moving average Omega_s(t) = (1/tau_f) integral_t^{t+tau_f} Omega dt' (physics.md
/// section 2; the paper's filtered slow variable). The window is m = round(tau_f / dt) steps
/// (so tau_f is used as m dt) and the integral is the trapezoid rule of [`theta`]:
/// Omega_s,k = (Theta_{k+m} - Theta_k) / (m dt), k = 0 .. n - m - 1 (n - m values; the last
/// windows would reach past the end of the series). Errors when m < 1 or m >= n.
pub fn moving_average_forward(omega: &[f64], dt: f64, tau_f: f64) -> Result<Vec<f64>, SeriesError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SeriesError::Window(format!(
            "dt = {dt} is not a positive step"
        )));
    }
    let m = (tau_f / dt).round();
    if m.is_nan() || m < 1.0 {
        return Err(SeriesError::Window(format!(
            "tau_f = {tau_f} s is shorter than one step dt = {dt} s"
        )));
    }
    let m = m as usize;
    if m >= omega.len() {
        return Err(SeriesError::Window(format!(
            "tau_f = {tau_f} s ({m} steps) is not shorter than the series ({} samples)",
            omega.len()
        )));
    }
    // Window sums kept exactly: add the new trapezoid panel, drop the old one. Recomputed from
    // scratch every 2^16 steps so rounding cannot drift on 10^8-sample series.
    let panel = |k: usize| 0.5 * (omega[k] + omega[k + 1]);
    let window = |k: usize| (k..k + m).map(panel).sum::<f64>();
    let n_out = omega.len() - m;
    let mut out = Vec::with_capacity(n_out);
    let mut s = window(0);
    for k in 0..n_out {
        if k > 0 {
            s = if k % (1 << 16) == 0 {
                window(k)
            } else {
                s + panel(k + m - 1) - panel(k - 1)
            };
        }
        out.push(s / m as f64);
    }
    Ok(out)
}

/// Unwrap an angle series sampled often enough that true steps stay below pi: jumps larger than
/// pi in absolute value are taken as wraps of 2 pi.
pub fn unwrap_angle(angle: &[f64]) -> Vec<f64> {
    let two_pi = std::f64::consts::TAU;
    let mut out = Vec::with_capacity(angle.len());
    let mut offset = 0.0;
    for (k, &a) in angle.iter().enumerate() {
        if k > 0 {
            let d = a - angle[k - 1];
            offset -= two_pi * (d / two_pi).round();
        }
        out.push(a + offset);
    }
    out
}

/// Blade angular velocity omega(t) from its (possibly wrapped) rotation angle about the axis,
/// for engines that dump an orientation rather than an angular velocity: the angle is
/// unwrapped ([`unwrap_angle`]) and differentiated by central differences (one-sided at the
/// ends), second order in dt. Needs at least two samples.
pub fn blade_omega_from_angle(angle: &[f64], dt: f64) -> Vec<f64> {
    let a = unwrap_angle(angle);
    let n = a.len();
    if n < 2 {
        return vec![0.0; n];
    }
    (0..n)
        .map(|k| match k {
            0 => (a[1] - a[0]) / dt,
            k if k == n - 1 => (a[n - 1] - a[n - 2]) / dt,
            k => (a[k + 1] - a[k - 1]) / (2.0 * dt),
        })
        .collect()
}

/// Kurtosis `<dx^4> / <dx^2>^2` of a series about its mean (3 for a Gaussian process): Omega,
/// which weights each grain by 1/r^2, has tens to thousands where grains pass near the axis.
pub fn kurtosis(x: &[f64]) -> f64 {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    let m2 = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n;
    let m4 = x.iter().map(|v| (v - m).powi(4)).sum::<f64>() / n;
    m4 / (m2 * m2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_rotation_gives_its_rate_and_axis_grain_is_finite() {
        let w = 0.7;
        let x = [0.01, -0.02, 0.0, 0.0];
        let y = [0.0, 0.01, 0.03, 0.0];
        let vx: Vec<f64> = y.iter().map(|y| -w * y).collect();
        let vy: Vec<f64> = x.iter().map(|x| w * x).collect();
        let op = omega_paper(&x, &y, &vx, &vy);
        // three grains off the axis rotate at w, the one on the axis counts 0
        assert!((op - 0.75 * w).abs() < 1e-15, "{op}");
        assert!((omega_inertia(&x, &y, &vx, &vy) - w).abs() < 1e-14);
    }

    #[test]
    fn theta_is_exact_for_linear_omega_and_chunking_does_not_matter() {
        // Omega = a + b t: the trapezoid rule is exact, Theta = a t + b t^2 / 2.
        let (a, b, dt) = (0.3, -2.0, 0.01);
        let omega: Vec<f64> = (0..1000).map(|k| a + b * k as f64 * dt).collect();
        let th = theta(&omega, dt);
        for (k, v) in th.iter().enumerate() {
            let t = k as f64 * dt;
            assert!((v - (a * t + 0.5 * b * t * t)).abs() < 1e-12, "k={k}");
        }
        let mut it = ThetaIntegrator::new(dt);
        let mut chunked = Vec::new();
        for c in omega.chunks(77) {
            it.push(c, &mut chunked);
        }
        assert_eq!(chunked, th);
    }

    #[test]
    fn forward_average_of_a_sine_matches_its_integral() {
        // (1/tau) int_t^{t+tau} sin(w t') dt' = [cos(w t) - cos(w (t + tau))] / (w tau)
        let (w, dt, tau) = (3.0, 1e-4, 0.25);
        let omega: Vec<f64> = (0..200_000).map(|k| (w * k as f64 * dt).sin()).collect();
        let s = moving_average_forward(&omega, dt, tau).unwrap();
        assert_eq!(s.len(), omega.len() - 2500);
        for k in [0usize, 1, 65_535, 65_536, 65_537, 150_000, s.len() - 1] {
            let t = k as f64 * dt;
            let exact = ((w * t).cos() - (w * (t + tau)).cos()) / (w * tau);
            // trapezoid error (dt^2 / 12) |Omega''| ~ 1e-8
            assert!((s[k] - exact).abs() < 1e-8, "k={k}: {} vs {exact}", s[k]);
        }
        assert!(moving_average_forward(&omega, dt, 1e-6).is_err());
        assert!(moving_average_forward(&omega[..10], dt, tau).is_err());
    }

    #[test]
    fn blade_omega_from_a_wrapped_angle() {
        let (w, dt) = (40.0, 1e-3);
        let angle: Vec<f64> = (0..1000)
            .map(|k| (w * k as f64 * dt).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI)
            .collect();
        let om = blade_omega_from_angle(&angle, dt);
        assert!(om.iter().all(|v| (v - w).abs() < 1e-9), "{:?}", &om[..5]);
    }
}

//! Time series of the collective rotation: Omega(t), Omega_I(t), blade omega(t), Theta(t) and
//! the forward moving average Omega_s (physics.md section 2).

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
}

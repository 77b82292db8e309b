//! Hertz normal force (LAMMPS `hertz/material`): F_ne = k_n delta with k_n = (4/3) E* a and
//! contact radius a = sqrt(R* delta), i.e. F_ne = (4/3) E* sqrt(R*) delta^(3/2)
//! (Johnson, Contact Mechanics, Eq. 4.23; physics.md section 5).

/// Contact radius a = sqrt(R* delta) [m].
#[inline(always)]
pub fn contact_radius(r_eff: f64, delta: f64) -> f64 {
    (r_eff * delta).sqrt()
}

/// Normal stiffness k_n = (4/3) E* a [N/m] and elastic force F_ne = k_n delta [N].
#[inline(always)]
pub fn hertz(e_star: f64, a: f64, delta: f64) -> (f64, f64) {
    let kn = 4.0 / 3.0 * e_star * a;
    (kn, kn * delta)
}

/// Peak overlap of an undamped head-on Hertz impact at relative speed v:
/// delta_max = (5 m* v^2 / (4 k))^(2/5), k = (4/3) E* sqrt(R*) (physics.md section 5).
pub fn peak_overlap(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> f64 {
    let k = 4.0 / 3.0 * e_star * r_eff.sqrt();
    (5.0 * m_eff * v * v / (4.0 * k)).powf(0.4)
}

/// Static overlap of a weight W pressed on a contact: W = k delta^(3/2) -> delta = (W/k)^(2/3).
pub fn static_overlap(weight: f64, r_eff: f64, e_star: f64) -> f64 {
    let k = 4.0 / 3.0 * e_star * r_eff.sqrt();
    (weight / k).powf(2.0 / 3.0)
}

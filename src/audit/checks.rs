//! The audit's checks, one for every engine: each engine builds its own deck (or native
//! simulation) for a case, and the measurement it returns is judged here against the same
//! expectation (`expect`), tolerance and meaning.

use super::expect::{self, NormalModel};

use super::thermo::Thermo;
use super::{
    angmom_change, Check, Material, ANGMOM_TOL, MEANING_ANGMOM, MEANING_MOVING_WALL,
    MEANING_RESTITUTION, MEANING_WALL_LEVER, MEANING_WALL_MODULUS,
};
use anyhow::Result;

/// Restitution used by the wall decks (strongly damped so the sphere settles quickly).
pub const WALL_E: f64 = 0.3;
/// Belt speed of the moving-region deck [m/s].
pub const BELT_V: f64 = 0.1;

/// Soft modulus of the sliding wall impact [Pa]: overlaps of a few % of R make the lever arm
/// R - delta/2 measurably different from R.
pub const SLIDE_E: f64 = 2.0e7;
/// Friction coefficient, tangential and normal speed of the sliding wall impact.
pub const SLIDE_MU: f64 = 0.1;
pub const SLIDE_VT: f64 = 1.0;
pub const SLIDE_VN: f64 = 0.5;

/// The normal damping of an engine's Hertz contacts; each check builds its own case's contact
/// (effective modulus and radius) with it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HertzDamping {
    /// LAMMPS pair granular `damping tsuji` (and the native engine's).
    Tsuji,
    /// LIGGGHTS's restitution law.
    Liggghts,
}

impl HertzDamping {
    /// The Hertz contact of effective modulus `e_star` and radius `r_eff` with this damping
    /// and input restitution `e_in`.
    fn model(self, e_star: f64, r_eff: f64, e_in: f64) -> NormalModel {
        match self {
            Self::Tsuji => NormalModel::HertzTsuji {
                e_star,
                r_eff,
                e_in,
            },
            Self::Liggghts => NormalModel::HertzLiggghts {
                e_star,
                r_eff,
                e_in,
            },
        }
    }
}

/// The sliding-impact check: the spin `spin` after the impact (sphere centre at `z_end` at the
/// end) against (mu / I) int (R - delta/2) |F_n| dt of the normal contact ODE with `damping`,
/// E = [`SLIDE_E`] and the wall's R* = R, m* = m.
pub(crate) fn slide_check(spin: f64, z_end: f64, m: &Material, damping: HertzDamping) -> Check {
    let model = damping.model(slide_e_star(m), m.radius(), m.restitution);
    let c = expect::contact_integrals(model, m.mass(), SLIDE_VN);
    let want = expect::sliding_spin(&c, SLIDE_MU, m.mass(), m.radius(), true);
    let at_r = expect::sliding_spin(&c, SLIDE_MU, m.mass(), m.radius(), false);
    // tolerance 0.5 %: the lever-arm effect here is 2.2 % (delta/2 against R); engines with a
    // tangential spring (Mindlin / LIGGGHTS history) start each contact with a short stick
    // phase and differ from the full-sliding integral by up to 0.2 %
    let mut ch = Check::new("wall/torque-lever-arm", spin, want, 5e-3 * want, "rad/s")
        .meaning(MEANING_WALL_LEVER)
        .detail(format!(
            "spin after a sliding impact (mu = {SLIDE_MU}, E = {SLIDE_E:e}); lever R would give {at_r:.5} rad/s"
        ));
    if z_end <= m.radius() {
        ch.pass = false;
        ch.detail = "the sphere did not leave the wall within the deck".into();
    }
    ch
}

/// E* of the sliding impact's soft material.
fn slide_e_star(m: &Material) -> f64 {
    expect::effective_modulus(SLIDE_E, m.poisson)
}

/// Angular momentum check of one style from its thermo block.
pub(crate) fn angmom_check(name: String, t: &Thermo, d: f64) -> Result<Check> {
    let l: Vec<Vec<f64>> = ["c_L[1]", "c_L[2]", "c_L[3]"]
        .iter()
        .map(|c| t.series(c))
        .collect::<Result<_>>()?;
    let r12 = t.series("v_r12")?;
    let n = r12.len();
    let first = [l[0][0], l[1][0], l[2][0]];
    let last = [l[0][n - 1], l[1][n - 1], l[2][n - 1]];
    let rmin = r12.iter().cloned().fold(f64::INFINITY, f64::min);
    let touched = rmin < d && r12[0] > d && r12[n - 1] > d;
    let rel = angmom_change(first, last);
    let mut c = Check::new(name, rel, 0.0, ANGMOM_TOL, "1")
        .meaning(MEANING_ANGMOM)
        .detail(format!(
            "|dL|/|L| across one contact; min r12/d = {:.5}",
            rmin / d
        ));
    if !touched {
        c.pass = false;
        c.detail = format!(
            "no complete contact in the deck (min r12/d = {:.5})",
            rmin / d
        );
    }
    Ok(c)
}

/// Restitution e = -(v2 - v1)_after / (v2 - v1)_before from a head-on thermo block.
pub(crate) fn measured_restitution(t: &Thermo, c1: &str, c2: &str) -> Result<f64> {
    let v1 = t.series(c1)?;
    let v2 = t.series(c2)?;
    let n = v1.len();
    Ok(-(v2[n - 1] - v1[n - 1]) / (v2[0] - v1[0]))
}

/// The static-overlap check: a sphere resting on a plane wall under g = 9.81 sinks to the
/// Hertz overlap delta = (3 m g / (4 E* sqrt(R)))^(2/3) with the wall of the grains' material,
/// E* = E / (2 (1 - nu^2)); `z` is the sphere's centre height, tolerance 1 %.
pub(crate) fn static_overlap(z: f64, m: &Material, detail: impl Into<String>) -> Check {
    let delta = wall_overlap(m);
    Check::new(
        "wall/static-overlap",
        m.radius() - z,
        delta,
        0.01 * delta,
        "m",
    )
    .meaning(MEANING_WALL_MODULUS)
    .detail(detail)
}

/// The Hertz overlap of a grain resting on a wall of its own material [m].
pub(crate) fn wall_overlap(m: &Material) -> f64 {
    expect::hertz_static_overlap(m.mass(), 9.81, m.e_star(), m.radius())
}

/// A head-on restitution check: `measured` against the restitution of the Hertz contact ODE
/// with `damping` for two grains (E*, R* = R/2, m* = m/2, input restitution e) meeting at
/// 1 m/s, within 2e-3; `detail` gets the expected value.
pub(crate) fn restitution(
    name: &str,
    measured: f64,
    damping: HertzDamping,
    m: &Material,
    detail: impl FnOnce(f64) -> String,
) -> Check {
    let model = damping.model(m.e_star(), m.radius() / 2.0, m.restitution);
    let want = expect::restitution(model, m.mass() / 2.0, 1.0);
    Check::new(name, measured, want, 2e-3, "1")
        .meaning(MEANING_RESTITUTION)
        .detail(detail(want))
}

/// The moving-wall check: a sphere on a belt moving at [`BELT_V`] ends rolling at 2V/7
/// (`u` its final speed), within 2 %; 0 if the engine does not see the wall's velocity.
pub(crate) fn belt(name: &str, u: f64, detail: impl Into<String>) -> Check {
    let want = expect::belt_rolling_speed(BELT_V);
    Check::new(name, u, want, 0.02 * want, "m/s")
        .meaning(MEANING_MOVING_WALL)
        .detail(detail)
}

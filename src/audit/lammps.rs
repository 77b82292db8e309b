//! The audit decks for LAMMPS (29Sep2021 syntax; stock Debian `lmp` and the patched build).

use super::checks::{
    self, angmom_check, measured_restitution, slide_check, HertzDamping, BELT_V, SLIDE_E, SLIDE_MU,
    SLIDE_VN, SLIDE_VT, WALL_E,
};
use super::deck::{num, run_deck, Deck};
use super::expect;
use super::{Check, Material, Oblique};
use anyhow::Result;
use std::path::Path;

/// Pair styles audited for angular momentum.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairStyle {
    /// `pair_style granular` with `hertz/material ... tangential mindlin NULL ... damping tsuji`.
    Granular,
    /// `pair_style gran/hertz/history`.
    HertzHistory,
    /// `pair_style gran/hooke/history`.
    HookeHistory,
    /// `pair_style gran/hooke`.
    Hooke,
}

impl PairStyle {
    pub const ALL: [PairStyle; 4] = [
        PairStyle::Granular,
        PairStyle::HertzHistory,
        PairStyle::HookeHistory,
        PairStyle::Hooke,
    ];
    pub fn name(self) -> &'static str {
        match self {
            PairStyle::Granular => "granular",
            PairStyle::HertzHistory => "gran/hertz/history",
            PairStyle::HookeHistory => "gran/hooke/history",
            PairStyle::Hooke => "gran/hooke",
        }
    }
}

/// Spring constant of the Hooke decks [N/m] (contact time pi sqrt(m*/k) ~ 0.1 ms for d = 4 mm).
pub const HOOKE_K: f64 = 1.0e5;

/// The `pair_style` / `pair_coeff` lines of a style for two grains of material `m`, with the
/// damping chosen to give restitution `m.restitution` (exactly for Hooke, at the peak overlap of
/// a 1 m/s impact for gran/hertz/history, whose damping is not a restitution input).
pub fn pair_lines(style: PairStyle, m: &Material) -> Vec<String> {
    let m_eff = m.mass() / 2.0;
    let r_eff = m.radius() / 2.0;
    match style {
        PairStyle::Granular => vec![
            "pair_style granular".into(),
            format!(
                "pair_coeff * * hertz/material {} {} {} tangential mindlin NULL 1.0 {} damping tsuji",
                num(m.young),
                num(m.restitution),
                num(m.poisson),
                num(m.friction)
            ),
        ],
        PairStyle::HertzHistory => {
            // F = kn delta sqrt(R* delta) with kn = (4/3) E*: Hertz for this material
            let kn = 4.0 / 3.0 * m.e_star();
            let k = kn * r_eff.sqrt();
            let peak = (5.0 * m_eff * 1.0 / (4.0 * k)).powf(0.4);
            let a = (r_eff * peak).sqrt();
            let gn = expect::hooke_gamma_for(m.restitution, kn * a, m_eff) / a;
            vec![
                format!(
                    "pair_style gran/hertz/history {} NULL {} NULL {} 1",
                    num(kn),
                    num(gn),
                    num(m.friction)
                ),
                "pair_coeff * *".into(),
            ]
        }
        PairStyle::HookeHistory | PairStyle::Hooke => {
            let gn = expect::hooke_gamma_for(m.restitution, HOOKE_K, m_eff);
            let name = if style == PairStyle::Hooke {
                "gran/hooke"
            } else {
                "gran/hooke/history"
            };
            vec![
                format!(
                    "pair_style {name} {} NULL {} NULL {} 1",
                    num(HOOKE_K),
                    num(gn),
                    num(m.friction)
                ),
                "pair_coeff * *".into(),
            ]
        }
    }
}

fn header(d: &mut Deck, m: &Material, positions: &[[f64; 3]]) {
    d.line("units si")
        .line("atom_style sphere")
        .line("atom_modify map array")
        .line("boundary f f f")
        .line("newton off")
        .line("comm_modify vel yes")
        .line("region box block -0.05 0.05 -0.05 0.05 -0.05 0.05 units box")
        .line("create_box 1 box");
    for p in positions {
        d.line(format!(
            "create_atoms 1 single {} {} {} units box",
            num(p[0]),
            num(p[1]),
            num(p[2])
        ));
    }
    d.line(format!(
        "set atom * diameter {} density {}",
        num(m.diameter),
        num(m.density)
    ))
    .line("neighbor 0.002 bin")
    .line("neigh_modify delay 0 every 1 check yes");
}

fn set_state(d: &mut Deck, id: usize, v: [f64; 3], w: [f64; 3]) {
    d.line(format!(
        "set atom {id} vx {} vy {} vz {} omega {} {} {}",
        num(v[0]),
        num(v[1]),
        num(v[2]),
        num(w[0]),
        num(w[1]),
        num(w[2])
    ));
}

/// The oblique collision deck for `style`: thermo prints the total angular momentum about the
/// origin (`c_L[1..3]`) and the centre distance `v_r12`.
pub fn angmom_deck(style: PairStyle, m: &Material, o: &Oblique) -> Deck {
    let mut d = Deck::default();
    header(&mut d, m, &o.x);
    for i in 0..2 {
        set_state(&mut d, i + 1, o.v[i], o.omega[i]);
    }
    for l in pair_lines(style, m) {
        d.line(l);
    }
    d.line("fix 1 all nve/sphere")
        .line("compute om all property/atom omegax omegay omegaz radius")
        .line("variable lx atom mass*(y*vz-z*vy)+0.4*mass*c_om[4]^2*c_om[1]")
        .line("variable ly atom mass*(z*vx-x*vz)+0.4*mass*c_om[4]^2*c_om[2]")
        .line("variable lz atom mass*(x*vy-y*vx)+0.4*mass*c_om[4]^2*c_om[3]")
        .line("compute L all reduce sum v_lx v_ly v_lz")
        .line("variable r12 equal sqrt((x[1]-x[2])^2+(y[1]-y[2])^2+(z[1]-z[2])^2)")
        .line(format!("timestep {}", num(o.dt)))
        .line("thermo_style custom step c_L[1] c_L[2] c_L[3] v_r12")
        .line("thermo_modify format float %.17g")
        .line("thermo 50")
        .line(format!("run {}", o.steps));
    d
}

/// Head-on collision along x at relative speed 1 m/s; thermo prints `v_v1`, `v_v2`.
pub fn headon_deck(style: PairStyle, m: &Material) -> Deck {
    let mut d = Deck::default();
    let x = m.radius() + 0.0002;
    header(&mut d, m, &[[-x, 0.0, 0.0], [x, 0.0, 0.0]]);
    set_state(&mut d, 1, [0.5, 0.0, 0.0], [0.0; 3]);
    set_state(&mut d, 2, [-0.5, 0.0, 0.0], [0.0; 3]);
    for l in pair_lines(style, m) {
        d.line(l);
    }
    d.line("fix 1 all nve/sphere")
        .line("variable v1 equal vx[1]")
        .line("variable v2 equal vx[2]")
        .line("timestep 1e-7")
        .line("thermo_style custom step v_v1 v_v2")
        .line("thermo_modify format float %.17g")
        .line("thermo 100")
        .line("run 8000");
    d
}

/// The `fix wall/gran/region` line of a `hertz/material` wall of the grains' material with
/// restitution `e`.
fn wall_fix(m: &Material, e: f64, region: &str) -> String {
    format!(
        "fix w all wall/gran/region granular hertz/material {} {} {} tangential mindlin NULL 1.0 {} damping tsuji region {region}",
        num(m.young),
        num(e),
        num(m.poisson),
        num(m.friction)
    )
}

/// A sphere put on a plane region z = 0 under gravity; `moving`: the plane moves along x at
/// [`BELT_V`] (`move v_xw NULL NULL`). Thermo prints `v_z1` and `v_vx1`.
pub fn wall_deck(m: &Material, z0: f64, moving: bool) -> Deck {
    let mut d = Deck::default();
    header(&mut d, m, &[[0.0, 0.0, z0]]);
    for l in pair_lines(PairStyle::Granular, m) {
        d.line(l);
    }
    d.line("fix 1 all nve/sphere")
        .line("fix 2 all gravity 9.81 vector 0 0 -1");
    if moving {
        d.line(format!("variable xw equal {}*time", num(BELT_V)))
            .line("region floor plane 0 0 0 0 0 1 side in move v_xw NULL NULL units box");
    } else {
        d.line("region floor plane 0 0 0 0 0 1 side in units box");
    }
    d.line(wall_fix(m, WALL_E, "floor"))
        .line("variable z1 equal z[1]")
        .line("variable vx1 equal vx[1]")
        .line("timestep 1e-6")
        .line("thermo_style custom step v_z1 v_vx1")
        .line("thermo_modify format float %.17g")
        .line("thermo 100")
        .line("run 30000");
    d
}

/// An oblique impact on a static plane wall in full sliding (`tangential linear_nohistory` with
/// a large damping, so |F_t| = mu |F_n| throughout); thermo prints the spin `v_wy`.
pub fn slide_deck(m: &Material) -> Deck {
    let soft = Material {
        young: SLIDE_E,
        friction: SLIDE_MU,
        ..*m
    };
    let mut d = Deck::default();
    header(&mut d, &soft, &[[0.0, 0.0, soft.radius() + 1.0e-4]]);
    set_state(&mut d, 1, [SLIDE_VT, 0.0, -SLIDE_VN], [0.0; 3]);
    for l in pair_lines(PairStyle::Granular, &soft) {
        d.line(l);
    }
    d.line("fix 1 all nve/sphere")
        .line("region floor plane 0 0 0 0 0 1 side in units box")
        .line(format!(
            "fix w all wall/gran/region granular hertz/material {} {} {} tangential linear_nohistory 1000.0 {} damping tsuji region floor",
            num(soft.young),
            num(soft.restitution),
            num(soft.poisson),
            num(soft.friction)
        ))
        .line("compute wy all property/atom omegay")
        .line("variable wy equal c_wy[1]")
        .line("variable z1 equal z[1]")
        .line("timestep 2e-7")
        .line("thermo_style custom step v_wy v_z1")
        .line("thermo_modify format float %.17g")
        .line("thermo 100")
        .line("run 6000");
    d
}

/// Every LAMMPS check.
pub fn audit(bin: &Path, dir: &Path, m: &Material) -> Result<Vec<Check>> {
    let mut out = Vec::new();
    let o = Oblique::default();
    for s in PairStyle::ALL {
        let t = run_deck(
            bin,
            dir,
            &format!("angmom_{}", s.name().replace('/', "_")),
            &angmom_deck(s, m, &o),
        )?;
        out.push(angmom_check(
            format!("angmom/{}", s.name()),
            &t,
            m.diameter,
        )?);
    }

    // static overlap on a hertz/material wall
    let mass = m.mass();
    let delta = checks::wall_overlap(m);
    let stock =
        expect::hertz_static_overlap(mass, 9.81, m.young / (2.0 * (1.0 - m.poisson)), m.radius());
    let t = run_deck(bin, dir, "wall_static", &wall_deck(m, m.radius(), false))?;
    out.push(checks::static_overlap(
        t.tail_mean("v_z1", 0.7)?,
        m,
        format!("Hertz with E* = E/(2(1-nu^2)); a wall with E/(2(1-nu)) gives {stock:.6e} m"),
    ));

    // head-on restitution
    let m_eff = mass / 2.0;
    let t = run_deck(
        bin,
        dir,
        "headon_granular",
        &headon_deck(PairStyle::Granular, m),
    )?;
    out.push(checks::restitution(
        "restitution/granular-hertz-tsuji",
        measured_restitution(&t, "v_v1", "v_v2")?,
        HertzDamping::Tsuji,
        m,
        |want| {
            format!(
                "input e = {}; Tsuji's alpha(e) is a fit, its contact ODE gives {want:.4}",
                m.restitution
            )
        },
    ));
    let gn = expect::hooke_gamma_for(m.restitution, HOOKE_K, m_eff);
    let hooke = expect::hooke_restitution(HOOKE_K, gn, m_eff);
    let t = run_deck(bin, dir, "headon_hooke", &headon_deck(PairStyle::Hooke, m))?;
    out.push(
        Check::new(
            "restitution/gran-hooke",
            measured_restitution(&t, "v_v1", "v_v2")?,
            hooke,
            2e-3,
            "1",
        )
        .meaning(super::MEANING_RESTITUTION)
        .detail(format!(
            "input e = {}; linear spring-dashpot: e = exp(-pi beta / w_d) exactly",
            m.restitution
        )),
    );

    // friction torque lever arm at a wall
    let t = run_deck(bin, dir, "wall_slide", &slide_deck(m))?;
    let (wy, z) = (t.series("v_wy")?, t.series("v_z1")?);
    out.push(slide_check(
        wy[wy.len() - 1],
        z[z.len() - 1],
        m,
        HertzDamping::Tsuji,
    ));

    // moving region wall: belt
    let t = run_deck(
        bin,
        dir,
        "wall_moving",
        &wall_deck(m, m.radius() - delta, true),
    )?;
    out.push(checks::belt(
        "wall/moving-region",
        t.tail_mean("v_vx1", 0.67)?,
        format!(
            "plane region moved at {BELT_V} m/s along x; rolling at 2V/7; 0 if the wall velocity is not seen"
        ),
    ));
    Ok(out)
}

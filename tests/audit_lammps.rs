//! The audit on stock Debian `lmp` (29Sep2021): the legacy pair styles and the wall modulus
//! and wall lever arm are flagged, pair granular conserves angular momentum, the damping
//! models and a moving primitive region behave as documented. Needs `lmp` (Debian `lammps`;
//! `SHAKER_LMP` overrides).

use shaker::audit::lammps::{angmom_deck, pair_lines, PairStyle};
use shaker::audit::{self, expect, Check, Material, Target, Workdir};

fn stock() -> Vec<Check> {
    let t = Target::parse("lammps").expect("lmp");
    let dir = Workdir::new(None).unwrap();
    audit::run(&t, &dir.path).expect("the audit runs on stock lmp")
}

fn get<'a>(c: &'a [Check], name: &str) -> &'a Check {
    c.iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no check {name}"))
}

#[test]
fn stock_lmp_flags_the_legacy_lever_arm_and_the_wall_mixing() {
    let c = stock();
    assert_eq!(c.len(), 9);
    // pair granular: the contact-point lever arm, L conserved to round-off
    let g = get(&c, "angmom/granular");
    assert!(g.pass && g.measured < 1e-10, "{g:?}");
    // legacy styles: the lever arm R breaks L by far more than round-off (PITFALLS: 1e-4..1e-2)
    for s in [
        "angmom/gran/hertz/history",
        "angmom/gran/hooke/history",
        "angmom/gran/hooke",
    ] {
        let x = get(&c, s);
        assert!(!x.pass && x.measured > 1e-5 && x.measured < 1e-1, "{x:?}");
    }
    // wall modulus E/(2(1-nu)): the overlap is the stock formula's, (1+nu)^(-2/3) of Hertz
    let w = get(&c, "wall/static-overlap");
    assert!(!w.pass, "{w:?}");
    let ratio = w.measured / w.expected;
    assert!((ratio - 1.3f64.powf(-2.0 / 3.0)).abs() < 2e-3, "{ratio}");
    // wall friction torque at R: the spin is the lever-R value
    let l = get(&c, "wall/torque-lever-arm");
    assert!(!l.pass && l.measured > l.expected, "{l:?}");
    // documented damping, primitive moving region: fine in stock
    for s in [
        "restitution/granular-hertz-tsuji",
        "restitution/gran-hooke",
        "wall/moving-region",
    ] {
        assert!(get(&c, s).pass, "{:?}", get(&c, s));
    }
    let t = audit::table(&c);
    assert!(t.contains("5 of 9 checks FAIL"), "{t}");
}

#[test]
fn decks_carry_the_typed_values() {
    let m = Material::default();
    let l = pair_lines(PairStyle::Granular, &m);
    assert_eq!(
        l[1],
        "pair_coeff * * hertz/material 2e9 9e-1 3e-1 tangential mindlin NULL 1.0 5e-1 damping tsuji"
    );
    // gran/hooke damping: the rate that gives e exactly
    let h = pair_lines(PairStyle::Hooke, &m)[0].clone();
    let w: Vec<&str> = h.split_whitespace().collect();
    let gn: f64 = w[4].parse().unwrap();
    let k: f64 = w[2].parse().unwrap();
    let e = expect::hooke_restitution(k, gn, m.mass() / 2.0);
    assert!((e - m.restitution).abs() < 1e-12, "{e}");
    let d = angmom_deck(PairStyle::HertzHistory, &m, &Default::default());
    assert!(d.0.contains("pair_style gran/hertz/history "));
    assert!(d.0.contains("run 12000"));
}

//! The audit on LIGGGHTS 3.8.0: contact-point lever arm (L conserved), Hertz wall modulus,
//! its own damping form, moving (shear) wall. Needs `liggghts` (`SHAKER_LIGGGHTS` overrides).

use shaker::audit::{self, Target, Workdir};

#[test]
fn liggghts_passes_every_check() {
    let t = Target::parse("liggghts").unwrap();
    let dir = Workdir::new(None).unwrap();
    let c = audit::run(&t, &dir.path).expect("the audit runs on liggghts");
    assert_eq!(c.len(), 5);
    for x in &c {
        assert!(x.pass, "{x:?}");
    }
    let l = c.iter().find(|c| c.name.starts_with("angmom/")).unwrap();
    assert!(l.measured < 1e-10, "{l:?}");
}

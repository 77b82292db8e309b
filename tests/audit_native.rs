//! The audit of the native DEM (crate::dem), in-process: every check passes.

use shaker::audit::{self, Target, Workdir};

#[test]
fn native_dem_passes_every_check() {
    let dir = Workdir::new(None).unwrap();
    let c = audit::run(&Target::Native, &dir.path).expect("native audit");
    let names: Vec<&str> = c.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "angmom/native",
            "wall/static-overlap",
            "restitution/native-hertz-tsuji",
            "wall/torque-lever-arm",
            "wall/moving-floor"
        ]
    );
    for x in &c {
        assert!(x.pass, "{x:?}");
    }
    assert!(c[0].measured < 1e-10, "{:?}", c[0]);
}

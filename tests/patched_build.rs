//! The patched LAMMPS: built from Debian's source with `patches/` (cached in
//! `$XDG_CACHE_HOME/shaker` / `~/.cache/shaker`: a cold build takes ~10 min on 2 cores, a
//! cached one is skipped), registered, and every audit check passes on it.

use shaker::audit::{self, Target, Workdir};
use shaker::engine::patched::{self, BuildOptions};

#[test]
fn patched_build_is_cached_registered_and_passes_the_audit() {
    let opts = BuildOptions {
        progress: false,
        ..Default::default()
    };
    let b = patched::build(&opts).expect("patched LAMMPS build");
    assert!(b.binary.is_file());
    assert_eq!(b.patches.len(), 3);
    // a second call finds it and skips the build
    let again = patched::build(&opts).expect("cached build");
    assert!(
        again.reused,
        "an unchanged source and patch set must not rebuild"
    );
    assert_eq!(again.binary, b.binary);
    assert_eq!(again.key, b.key);
    // registered as the `patched` engine
    let r = patched::registered_in(&opts.cache_root)
        .unwrap()
        .expect("registered");
    assert_eq!(r.binary, b.binary);
    assert_eq!(
        patched::resolve_lammps_binary("patched").unwrap(),
        b.binary,
        "`lammps = \"patched\"` resolves to the build"
    );

    assert!(patched::is_patched(&b.binary));
    assert!(!patched::is_patched(std::path::Path::new("/usr/bin/lmp")));

    let dir = Workdir::new(None).unwrap();
    let c = audit::run(&Target::Lammps(b.binary.clone()), &dir.path).expect("audit");
    assert_eq!(c.len(), 9);
    for x in &c {
        assert!(x.pass, "{x:?}");
    }
    for x in c.iter().filter(|c| c.name.starts_with("angmom/")) {
        assert!(x.measured < 1e-10, "{x:?}");
    }
}

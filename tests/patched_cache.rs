//! The build cache of the patched LAMMPS without compiling anything: a finished build whose key
//! matches is reused and registered; a changed patch gives a new key and a new build attempt.
//! (The real build is exercised by tests/patched_build.rs.)

use shaker::engine::patched::{self, build_key, BuildOptions, BuiltEngine, PACKAGE, VERSION};
use std::path::Path;

fn fake_source(root: &Path) -> Vec<u8> {
    let src = root.join("debian-src");
    std::fs::create_dir_all(&src).unwrap();
    let dsc = b"Format: 3.0 (quilt)\nSource: lammps\n(not a real source package)\n".to_vec();
    std::fs::write(src.join(format!("{PACKAGE}_{VERSION}.dsc")), &dsc).unwrap();
    let upstream = VERSION.rsplit_once('-').unwrap().0;
    std::fs::write(src.join(format!("{PACKAGE}_{upstream}.orig.tar.xz")), b"x").unwrap();
    dsc
}

fn patches(dir: &Path, body: &str) -> Vec<(String, Vec<u8>)> {
    std::fs::create_dir_all(dir).unwrap();
    let text = format!("Patch: test\n\n--- a/src/x.cpp\n+++ b/src/x.cpp\n{body}");
    std::fs::write(dir.join("0001-x.patch"), &text).unwrap();
    vec![("0001-x.patch".into(), text.into_bytes())]
}

#[test]
fn finished_build_is_reused_and_a_changed_patch_is_not() {
    if patched::check_tools().is_err() {
        panic!(
            "build tools missing: {}",
            patched::check_tools().unwrap_err()
        );
    }
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("cache");
    let pdir = tmp.path().join("patches");
    let dsc = fake_source(&root);
    let key = build_key(&dsc, &patches(&pdir, "@@ -1 +1 @@\n-a\n+b\n"));
    // a finished build of that key
    let bdir = root.join(format!("lammps-{key}"));
    std::fs::create_dir_all(bdir.join("build")).unwrap();
    let bin = bdir.join("build").join(patched::BINARY);
    std::fs::write(&bin, b"#!/bin/sh\n").unwrap();
    let info = BuiltEngine {
        binary: bin.clone(),
        key: key.clone(),
        build_dir: bdir.clone(),
        debian_version: VERSION.into(),
        patches: vec!["0001-x.patch".into()],
        build_seconds: 1.0,
        reused: false,
    };
    std::fs::write(
        bdir.join("build-info.json"),
        serde_json::to_string(&info).unwrap(),
    )
    .unwrap();

    let opts = BuildOptions {
        cache_root: root.clone(),
        patches_dir: pdir.clone(),
        jobs: 1,
        force: false,
        progress: false,
    };
    let b = patched::build(&opts).expect("cached build");
    assert!(b.reused);
    assert_eq!(b.binary, bin);
    assert_eq!(
        patched::registered_in(&root).unwrap().map(|r| r.binary),
        Some(bin.clone())
    );
    assert!(patched::is_patched(&bin));
    assert!(!root.join("build.lock").exists(), "lock released");

    // a changed diff body: new key, so the build is attempted (and fails on the fake source)
    patches(&pdir, "@@ -1 +1 @@\n-a\n+c\n");
    let err = patched::build(&opts).expect_err("rebuild attempted on the fake source");
    assert!(format!("{err:#}").contains("dpkg-source"), "{err:#}");
    assert!(
        !root.join("build.lock").exists(),
        "lock released after a failure"
    );
}

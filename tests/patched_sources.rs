//! The pure parts of the patched LAMMPS build: apt source parsing, the private deb-src line,
//! the build key, the patch files.

use shaker::engine::patched::{
    build_key, default_patches_dir, list_patches, make_percent, parse_deb822, parse_one_line,
    patch_body, pick_mirror, AptSource,
};

const DEB822: &str = "Types: deb
# http://snapshot.mirror.example/archive/debian/20250520T000000Z
URIs: http://mirror.example/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://mirror.example/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
Enabled: no
URIs: http://example.invalid/debian
Suites: trixie
Components: main
";

#[test]
fn deb822_entries_and_the_release_mirror() {
    let e = parse_deb822(DEB822);
    let suites: Vec<&str> = e.iter().map(|s| s.suite.as_str()).collect();
    assert_eq!(
        suites,
        ["bookworm", "bookworm-updates", "bookworm-security"]
    );
    let m = pick_mirror(&e).expect("a release mirror");
    assert_eq!(m.uri, "http://mirror.example/debian");
    assert_eq!(m.suite, "bookworm");
    assert_eq!(
        m.deb_src_line(),
        "deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://mirror.example/debian bookworm main\n"
    );
}

#[test]
fn one_line_entries_with_options_comments_and_deb_src() {
    let t = "# comment\ndeb-src http://a/debian bookworm main\n\
             deb [arch=amd64 signed-by=/k.gpg] http://m/debian bookworm main contrib # tail\n\
             deb http://m/debian-security bookworm-security main\n";
    let e = parse_one_line(t);
    assert_eq!(e.len(), 2);
    assert_eq!(
        e[0],
        AptSource {
            uri: "http://m/debian".into(),
            suite: "bookworm".into(),
            components: vec!["main".into(), "contrib".into()],
            signed_by: Some("/k.gpg".into()),
        }
    );
    assert_eq!(pick_mirror(&e).map(|m| m.suite), Some("bookworm".into()));
    // only an updates suite, or no main component: nothing to fetch from
    assert!(pick_mirror(&parse_one_line(
        "deb http://m/debian bookworm-updates main\n"
    ))
    .is_none());
    assert!(pick_mirror(&parse_one_line("deb http://m/debian bookworm contrib\n")).is_none());
}

#[test]
fn build_key_follows_source_patches_and_order() {
    let dsc = b"Format: 3.0 (quilt)\nSource: lammps\n".to_vec();
    let p = vec![("0001.patch".to_string(), b"--- a\n+++ b\n".to_vec())];
    let k = build_key(&dsc, &p);
    assert_eq!(k.len(), 16);
    assert_eq!(k, build_key(&dsc, &p), "deterministic");
    let mut p2 = p.clone();
    p2[0].1.push(b' ');
    assert_ne!(k, build_key(&dsc, &p2), "a changed patch byte");
    let mut d2 = dsc.clone();
    d2.push(b'x');
    assert_ne!(k, build_key(&d2, &p), "a changed source");
    // the header above the diff is documentation: editing it keeps the build
    let mut p3 = p.clone();
    p3[0].1 = b"Patch: explained again\n\n--- a\n+++ b\n".to_vec();
    assert_eq!(k, build_key(&dsc, &p3), "header-only edit");
    assert_eq!(patch_body(&p3[0].1), b"--- a\n+++ b\n");
    let two = vec![p[0].clone(), ("0002.patch".into(), b"x".to_vec())];
    let rev = vec![two[1].clone(), two[0].clone()];
    assert_ne!(build_key(&dsc, &two), build_key(&dsc, &rev), "patch order");
}

#[test]
fn the_repository_patches_have_headers_and_touch_only_granular() {
    let v = list_patches(&default_patches_dir()).expect("patches/");
    let names: Vec<String> = v
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "0001-pair-gran-torque-at-contact-point.patch",
            "0002-fix-wall-gran-torque-at-contact-point.patch",
            "0003-fix-wall-gran-material-mixing.patch"
        ]
    );
    for p in &v {
        let t = std::fs::read_to_string(p).unwrap();
        let first = t.find("\n--- a/").expect("a unified diff");
        let header = &t[..first];
        assert!(
            header.contains("What it changes") && header.contains("Why"),
            "{}",
            p.display()
        );
        for l in t
            .lines()
            .filter(|l| l.starts_with("--- ") || l.starts_with("+++ "))
        {
            let path = &l[4..];
            assert!(
                path.starts_with("a/src/GRANULAR/") || path.starts_with("b/src/GRANULAR/"),
                "{}: {l}",
                p.display()
            );
        }
    }
}

#[test]
fn make_progress_lines() {
    assert_eq!(make_percent("[ 42%] Building CXX object x.o"), Some(42));
    assert_eq!(make_percent("[100%] Built target lmp"), Some(100));
    assert_eq!(make_percent("-- Configuring done"), None);
}

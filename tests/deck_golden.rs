//! The decks `shaker deck` writes, against golden files in tests/golden/decks/: every point of
//! workflows/ci.toml and workflows/plati2020.toml for LAMMPS (stock and patched walls, resume
//! decks before, at and after the end of settling) and LIGGGHTS, and variants of ci.toml that
//! take the other branches of the renderers (lab frame, funnel and flat floors, the other
//! damping laws, text dumps, omega_ring, a given initial state). Input files are compared
//! whole; data and STL files by their blake3 hash and length (tests/golden/decks/*/hashes.txt).
//! The tool version and the initial state's path are masked as `<VERSION>` and `<DATA>`.
//!
//! A deliberate change of the decks: bump `deck::VERSION`, run with `SHAKER_BLESS=1`, and say
//! in the commit why the decks changed.

use shaker::config::{self, Point};
use shaker::deck::{lammps, liggghts, Deck};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The points of a repository workflow whose text is edited by `(from, to)` replacements.
fn points(file: &str, edits: &[(&str, &str)]) -> Vec<Point> {
    let path = root().join("workflows").join(file);
    let mut text = std::fs::read_to_string(&path).unwrap();
    for (from, to) in edits {
        assert!(text.contains(from), "{file}: no {from:?}");
        text = text.replacen(from, to, 1);
    }
    let w = config::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
    w.points().unwrap_or_else(|e| panic!("{e}"))
}

/// The deck's files with the version and `data` masked.
fn masked(deck: &Deck, data: Option<&Path>) -> Vec<(String, String)> {
    let version = format!("shaker {}", env!("CARGO_PKG_VERSION"));
    deck.files
        .iter()
        .map(|(name, text)| {
            let mut t = text.replace(&version, "shaker <VERSION>");
            if let Some(d) = data {
                t = t.replace(&d.display().to_string(), "<DATA>");
            }
            (name.clone(), t)
        })
        .collect()
}

/// Compare (or with SHAKER_BLESS=1 write) the files of one variant; returns the differences.
fn check(variant: &str, files: &[(String, String)]) -> Vec<String> {
    let dir = root().join("tests/golden/decks").join(variant);
    let bless = std::env::var("SHAKER_BLESS").is_ok_and(|v| v == "1");
    let mut hashes = String::new();
    let mut wrong = vec![];
    for (name, text) in files {
        if name.starts_with("in.") {
            let path = dir.join(name);
            if bless {
                std::fs::create_dir_all(&dir).unwrap();
                std::fs::write(&path, text).unwrap();
            } else {
                match std::fs::read_to_string(&path) {
                    Ok(want) if &want == text => {}
                    Ok(want) => {
                        let line = want
                            .lines()
                            .zip(text.lines())
                            .position(|(a, b)| a != b)
                            .unwrap_or(want.lines().count().min(text.lines().count()));
                        wrong.push(format!(
                            "{variant}/{name}: differs from line {}:\n  golden: {:?}\n  now:    {:?}",
                            line + 1,
                            want.lines().nth(line),
                            text.lines().nth(line)
                        ));
                    }
                    Err(e) => wrong.push(format!("{}: {e}", path.display())),
                }
            }
        } else {
            let _ = writeln!(
                hashes,
                "{name} {} {}",
                text.len(),
                blake3::hash(text.as_bytes()).to_hex()
            );
        }
    }
    let path = dir.join("hashes.txt");
    if bless {
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(&path, &hashes).unwrap();
    } else if std::fs::read_to_string(&path).unwrap_or_default() != hashes {
        wrong.push(format!(
            "{variant}: data or mesh files differ from hashes.txt:\n{hashes}"
        ));
    }
    wrong
}

/// LAMMPS: the fresh start (stock, and patched for the first point) and the resume decks.
fn lammps_variants(tag: &str, pts: &[Point], wrong: &mut Vec<String>) {
    assert!(!pts.is_empty(), "{tag}: no point");
    for (k, p) in pts.iter().enumerate() {
        let d = lammps::render(p, &Default::default()).unwrap();
        let mut files = masked(&d, None);
        let plan = lammps::plan(p).unwrap();
        for (seg, step) in [
            (1, plan.settle_steps / 2),
            (2, plan.settle_steps),
            (3, plan.total_steps - plan.output_every),
        ] {
            let resume = Deck {
                files: vec![(
                    format!("in.resume.{seg}"),
                    lammps::render_resume(p, step, seg).unwrap(),
                )],
            };
            files.extend(masked(&resume, None));
        }
        wrong.extend(check(&format!("{tag}-lammps-{}", p.id), &files));
        if k == 0 {
            let opts = lammps::Options {
                patched_walls: true,
                text_dump: true,
                ..Default::default()
            };
            let d = lammps::render(p, &opts).unwrap();
            wrong.extend(check(
                &format!("{tag}-lammps-patched-text-{}", p.id),
                &masked(&d, None),
            ));
        }
    }
}

fn liggghts_variants(tag: &str, pts: &[Point], text_dump: bool, wrong: &mut Vec<String>) {
    for p in pts {
        let opts = liggghts::Options {
            text_dump,
            ..Default::default()
        };
        let d = liggghts::render(p, &opts).unwrap();
        wrong.extend(check(
            &format!("{tag}-liggghts-{}", p.id),
            &masked(&d, None),
        ));
    }
}

#[test]
fn decks_equal_their_golden_files() {
    let mut wrong = vec![];
    let lmp = [("engine = \"native\"", "engine = \"lammps\"")];
    let lig = [("engine = \"native\"", "engine = \"liggghts\"")];
    for (tag, file) in [("ci", "ci.toml"), ("paper", "plati2020.toml")] {
        lammps_variants(tag, &points(file, &lmp), &mut wrong);
        liggghts_variants(tag, &points(file, &lig), false, &mut wrong);
    }
    // the other branches, on the CI system's first point
    let frame = ("frame = \"container\"", "frame = \"lab\"");
    let ring = ("[analysis]\n", "[analysis]\nomega_ring = [0.005, 0.012]\n");
    let variants: [(&str, Vec<(&str, &str)>); 5] = [
        ("lab-ring", vec![frame, ring]),
        (
            "down",
            vec![("orientation = \"up\"", "orientation = \"down\"")],
        ),
        (
            "flat",
            vec![("orientation = \"up\"", "orientation = \"flat\""), frame],
        ),
        (
            "restitution",
            vec![(
                "friction = 0.3\n",
                "friction = 0.3\ndamping = \"restitution\"\n",
            )],
        ),
        (
            "viscoelastic",
            vec![(
                "friction = 0.3\n",
                "friction = 0.3\ndamping = \"viscoelastic\"\nviscoelastic_eta = 0.5\n",
            )],
        ),
    ];
    for (tag, edits) in &variants {
        let with = |engine: (&'static str, &'static str)| {
            let mut e = edits.clone();
            e.push(engine);
            points("ci.toml", &e)
        };
        let l = with(lmp[0]);
        lammps_variants(tag, &l[..1], &mut wrong);
        if *tag != "viscoelastic" {
            liggghts_variants(tag, &with(lig[0])[..1], true, &mut wrong);
        }
    }
    // dumps (text dumps with them), with and without the blade
    let dumps = ("seed = 2020\n", "seed = 2020\ndump_interval = 0.01\n");
    let with_blade = |engine| -> Vec<Point> {
        points("plati2020.toml", &[dumps, engine])
            .into_iter()
            .filter(|p| p.config.system.blade.enabled)
            .take(1)
            .collect()
    };
    lammps_variants("dumps", &with_blade(lmp[0]), &mut wrong);
    liggghts_variants("dumps", &with_blade(lig[0]), true, &mut wrong);
    let dumps = ("seed = 7\n", "seed = 7\ndump_interval = 1e-3\n");
    lammps_variants(
        "dumps-ci",
        &points("ci.toml", &[dumps, lmp[0]])[..1],
        &mut wrong,
    );
    // a given initial state (the native engine's bed), for both engines
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("bed.data");
    let p = &points("ci.toml", &lmp)[0];
    let params = shaker::engine::native::dem_params(p).unwrap();
    let st = shaker::engine::native::initial_state(p, &params).unwrap();
    let plan = lammps::plan(p).unwrap();
    let rho = p.config.system.grains.density;
    shaker::deck::data::write_lammps_data(&data, &st, rho, plan.box_lo, plan.box_hi).unwrap();
    let opts = lammps::Options {
        initial_state: Some(data.clone()),
        ..Default::default()
    };
    let d = lammps::render(p, &opts).unwrap();
    wrong.extend(check("initial-lammps", &masked(&d, Some(&data))));
    let opts = liggghts::Options {
        initial_state: Some(data.clone()),
        ..Default::default()
    };
    let d = liggghts::render(&points("ci.toml", &lig)[0], &opts).unwrap();
    wrong.extend(check("initial-liggghts", &masked(&d, Some(&data))));
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // every section of every template went into some deck above
    let unused = shaker::deck::template::unused_sections();
    assert!(unused.is_empty(), "sections no deck uses: {unused:?}");
}

/// Every file of lammps_inputs/ is a template the binary carries (or its README).
#[test]
fn every_file_of_lammps_inputs_is_a_template_in_use() {
    let dir = root().join("lammps_inputs");
    let mut files = vec![];
    for sub in ["", "lammps", "liggghts"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let e = e.unwrap();
            if e.file_type().unwrap().is_file() && e.file_name() != "README.md" {
                let name = e.file_name().to_string_lossy().to_string();
                files.push(if sub.is_empty() {
                    name
                } else {
                    format!("{sub}/{name}")
                });
            }
        }
    }
    files.sort();
    let mut carried: Vec<String> = shaker::deck::template::all()
        .iter()
        .map(|t| t.path.to_string())
        .collect();
    carried.sort();
    assert_eq!(files, carried);
    for t in shaker::deck::template::all() {
        let text = std::fs::read_to_string(dir.join(t.path)).unwrap();
        for name in t.section_names() {
            assert!(text.contains(&format!("#: {name}\n")), "{}: {name}", t.path);
        }
    }
}

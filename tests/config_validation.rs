//! Every class of workflow error, with the exact message shape `FILE:LINE:COL: field `F`: reason`.

use shaker::config::{self, ErrorKind};
use std::path::Path;

fn err(src: &str) -> config::ConfigError {
    let path = Path::new("wf.toml");
    match config::parse(path, src.to_string()) {
        Err(e) => e,
        Ok(w) => w.points().expect_err("the workflow should be refused"),
    }
}

#[test]
fn syntax_error_is_located() {
    let e = err("[run]\nn_grains = = 3\n");
    assert_eq!(e.kind, ErrorKind::Syntax);
    assert_eq!((e.line, e.column), (2, 12), "{e}");
    assert!(e.to_string().starts_with("wf.toml:2:12: "), "{e}");
}

#[test]
fn unknown_key_names_the_nearest_valid_one() {
    let e = err("[system.grains]\ndiameter = 4e-3\ndiamter = 3e-3\n");
    assert_eq!(e.kind, ErrorKind::UnknownKey);
    assert_eq!((e.line, e.column), (3, 1));
    let s = e.to_string();
    assert!(s.starts_with("wf.toml:3:1: field `system.grains"), "{s}");
    assert!(
        s.contains("unknown key `diamter`; did you mean `diameter`?"),
        "{s}"
    );
}

#[test]
fn unknown_table_is_refused() {
    let e = err("[sytem.grains]\ndiameter = 4e-3\n");
    assert_eq!(e.kind, ErrorKind::UnknownKey);
    assert!(e.to_string().contains("did you mean `system`?"), "{e}");
}

#[test]
fn wrong_type_and_variant_are_located() {
    let e = err("[run]\nn_grains = \"many\"\n");
    assert_eq!(e.kind, ErrorKind::Type);
    assert_eq!(e.line, 2);
    assert_eq!(e.field, "run.n_grains");
    let e = err("[system.container]\norientation = \"sideways\"\n");
    assert_eq!(e.kind, ErrorKind::Type);
    assert_eq!(e.field, "system.container.orientation");
    assert!(e.to_string().contains("sideways"), "{e}");
}

#[test]
fn negative_size_is_refused_with_reason() {
    let e = err("[system.grains]\ndiameter = -4e-3\n");
    assert_eq!(e.kind, ErrorKind::Physics);
    assert_eq!(
        e.to_string(),
        "wf.toml:2:1: field `system.grains.diameter`: the grain diameter must be positive and finite, got -0.004"
    );
}

#[test]
fn too_many_grains_for_the_container() {
    let e = err("[system.container]\nradius = 0.02\nheight = 0.03\n[run]\nn_grains = 100000\n");
    assert_eq!(e.kind, ErrorKind::Physics);
    assert_eq!((e.line, e.field.as_str()), (5, "run.n_grains"));
    assert!(e.message.contains("100000 grains cannot fit"), "{e}");
    assert!(e.message.contains("random close packing"), "{e}");
}

#[test]
fn time_step_above_the_contact_limit() {
    let e = err("[run]\ntimestep = 1e-4\n");
    assert_eq!(e.field, "run.timestep");
    assert!(e.message.contains("exceeds the limit"), "{e}");
    assert!(e.message.contains("Hertz contact time"), "{e}");
    assert!(
        e.to_string()
            .starts_with("wf.toml:2:1: field `run.timestep`: at point `gamma-39.8`: "),
        "{e}"
    );
}

#[test]
fn blade_too_low_over_the_floor() {
    let src = "[system.blade]\nenabled = true\ninertia = 3.7e-7\nclearance = 0.003\n";
    let e = err(src);
    assert_eq!(e.field, "system.blade.clearance");
    assert_eq!(e.line, 4);
    assert!(
        e.message
            .contains("clear the highest floor position by more than one grain diameter"),
        "{e}"
    );
    // In the lab frame the amplitude adds: 4.5 mm clears a 4 mm grain in the container frame
    // but not when the floor rises by A = 0.247 mm (Gamma 39.8 at 200 Hz) towards a fixed blade.
    let ok = "[system.blade]\nenabled = true\ninertia = 3.7e-7\nclearance = 0.0041\n";
    config::parse(Path::new("wf.toml"), ok.into())
        .unwrap()
        .points()
        .unwrap();
    let lab = format!("{ok}[drive]\nframe = \"lab\"\n");
    let e = err(&lab);
    assert!(e.message.contains("plus the amplitude"), "{e}");
}

#[test]
fn insertion_lattice_above_the_lid() {
    // 150 grains fit the 12 mm cylinder at random close packing (422), but the LAMMPS deck's
    // insertion lattice (1.05 d spacing, 15 % spare sites, 16 sites a layer) needs layers
    // above 50 mm
    let src = "[system.container]\nradius = 0.012\nheight = 0.05\ncone_apex_height = 0.002\ncap_radius = 0.003\n[run]\nengine = \"lammps\"\nn_grains = 150\n";
    let e = err(src);
    assert_eq!(e.kind, ErrorKind::Physics);
    assert_eq!((e.line, e.field.as_str()), (3, "system.container.height"));
    assert!(e.message.contains("above the lid at 5e-2 m"), "{e}");
    assert!(
        e.to_string()
            .starts_with("wf.toml:3:1: field `system.container.height`: at point `gamma-39.8`: 150 grains need lattice layers"),
        "{e}"
    );
    config::parse(Path::new("wf.toml"), src.replace("0.05", "0.08"))
        .unwrap()
        .points()
        .unwrap();
    // the native engine inserts from a lattice of its own (`config check`'s preflight)
    config::parse(
        Path::new("wf.toml"),
        src.replace("engine = \"lammps\"\n", ""),
    )
    .unwrap()
    .points()
    .unwrap();
}

#[test]
fn cap_radius_below_grain_radius() {
    let e = err("[system.container]\ncap_radius = 0.001\n");
    assert_eq!(e.field, "system.container.cap_radius");
    assert!(e.message.contains("PITFALLS item 3"), "{e}");
}

#[test]
fn swept_value_is_located_at_its_axis() {
    let src = "[sweep]\naxes = { \"run.n_grains\" = [100, 10000000] }\n";
    let e = err(src);
    assert_eq!(e.field, "sweep.axes.run.n_grains");
    assert_eq!(e.line, 2);
    assert!(
        e.message
            .starts_with("at point `gamma-39.8_n_grains-10000000`"),
        "{e}"
    );
    let e = err("[sweep]\naxes = { \"run.n_grain\" = [1, 2] }\n");
    assert_eq!(e.kind, ErrorKind::UnknownKey);
    assert!(e.message.contains("`run.n_grain` is not a field"), "{e}");
}

#[test]
fn viscoelastic_needs_its_coefficient() {
    let e = err("[system.grains]\ndamping = \"viscoelastic\"\n");
    assert_eq!(e.field, "system.grains.damping");
    assert!(e.message.contains("viscoelastic_eta"), "{e}");
}

#[test]
fn unreadable_file_names_it() {
    let e = config::load(Path::new("/nonexistent/wf.toml")).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Io);
    assert!(
        e.to_string()
            .starts_with("/nonexistent/wf.toml: cannot read"),
        "{e}"
    );
}

/// Every workflow shipped in workflows/ loads and expands into points (the studies' beds and
/// sweeps included), and the three the README names are among them.
#[test]
fn shipped_workflows_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("workflows");
    let mut names = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "toml") {
            let w = config::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let points = w.points().unwrap_or_else(|e| panic!("{e}"));
            assert!(!points.is_empty(), "{}", path.display());
            names.push(path.file_stem().unwrap().to_string_lossy().into_owned());
        }
    }
    for name in ["demo", "ci", "plati2020"] {
        assert!(
            names.iter().any(|n| n == name),
            "workflows/{name}.toml: {names:?}"
        );
    }
}

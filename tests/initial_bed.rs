//! `[run] initial_bed` and `shaker bed`: every point of a workflow starts from the bed it
//! names (native and LAMMPS read the same grains), and a bed that is not the workflow's (its
//! hash, its grains, its geometry) is refused, naming the file and the field; no text of the
//! bed file reaches a deck.

use shaker::store;
use std::path::{Path, PathBuf};
use std::process::Output;

/// A tiny bed: 30 grains in a 12 mm cylinder with a raised cone, two Gamma points.
fn workflow(dir: &Path, name: &str, engine: &str, run_extra: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "[workflow]\nname = \"t\"\nworkspace = \"ws-{name}\"\n\
         [system.container]\nradius = 0.012\nheight = 0.05\ncone_apex_height = 0.002\ncap_radius = 0.003\n\
         [drive]\ngamma = [30.0, 40.0]\n\
         [run]\nengine = \"{engine}\"\nn_grains = 30\ntimestep = 1e-6\nrun_time = 0.002\noutput_interval = 1e-4\nseed = 11\n{run_extra}\n\
         [analysis]\nseries = [\"omega\", \"omega_i\"]\nnperseg = 8\nlog_bins = 4\ntau_f = [0.001]\n\
         [fit]\nmodels = [\"ou\"]\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn shaker(args: &[&str]) -> Output {
    shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .args(args)
        .output()
        .unwrap()
}

fn text(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr)
}

fn ok(out: Output) -> String {
    let s = text(&out);
    assert!(out.status.success(), "{s}");
    s
}

/// `shaker bed` of a 4 ms settling into `dir/bed.data`; returns the `initial_bed = ...` line
/// it prints.
fn make_bed(dir: &Path) -> String {
    let wf = workflow(dir, "settle.toml", "native", "settle_time = 0.004");
    bed_line(&shaker_bed(&wf, &dir.join("bed.data"))).to_string()
}

/// `shaker bed WF -o BED`'s output.
fn shaker_bed(wf: &Path, bed: &Path) -> String {
    ok(shaker(&[
        "bed",
        wf.to_str().unwrap(),
        "-o",
        bed.to_str().unwrap(),
    ]))
}

/// The `initial_bed = ...` line of `shaker bed`'s output `s` (a bed.data beside the workflow).
fn bed_line(s: &str) -> &str {
    let line = s
        .lines()
        .find(|l| l.starts_with("initial_bed = "))
        .unwrap_or_else(|| panic!("no initial_bed line:\n{s}"));
    assert!(line.contains("path = \"bed.data\""), "{line}");
    line
}

fn first(ws: &Path, id: &str, series: &str) -> f64 {
    store::read_series(&ws.join("points").join(id).join("run/series.h5"), series)
        .unwrap()
        .values[0]
}

/// Omega and Omega_I of a state (the series' own formulas).
fn omegas(st: &shaker::dem::State) -> [f64; 2] {
    let col = |k: usize, v: bool| -> Vec<f64> {
        (0..st.len())
            .map(|i| if v { st.v[i][k] } else { st.x[i][k] })
            .collect()
    };
    let (x, y, vx, vy) = (col(0, false), col(1, false), col(0, true), col(1, true));
    [
        shaker::series::omega_paper(&x, &y, &vx, &vy),
        shaker::series::omega_inertia(&x, &y, &vx, &vy),
    ]
}

#[test]
fn every_point_and_both_engines_start_from_the_named_bed() {
    let tmp = tempfile::tempdir().unwrap();
    let line = make_bed(tmp.path());
    let bed = shaker::deck::data::read_lammps_data(&tmp.path().join("bed.data")).unwrap();
    assert_eq!(bed.len(), 30);
    // a settled bed: every grain below 5 diameters, nearly at rest
    let top = bed.x.iter().map(|x| x[2]).fold(f64::MIN, f64::max);
    let vmax = bed
        .v
        .iter()
        .map(|v| v.iter().map(|c| c * c).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    assert!(top < 0.02 && vmax < 0.1, "top {top} m, vmax {vmax} m/s");
    let expect = omegas(&bed);
    assert!(
        expect[0].abs() > 1e-9,
        "the bed's Omega {} is no test",
        expect[0]
    );
    let ids = ["gamma-30", "gamma-40"];
    // shaking from t = 0 at both points and in both engines
    let mut runs = vec![];
    for engine in ["native", "lammps"] {
        let wf = workflow(
            tmp.path(),
            &format!("{engine}.toml"),
            engine,
            &format!("settle_time = 0.0\n{line}"),
        );
        ok(shaker(&["make", wf.to_str().unwrap(), "run"]));
        let ws = tmp.path().join(format!("ws-{engine}.toml"));
        runs.push(ids.map(|id| {
            ["omega", "omega_i"].map(|s| {
                store::read_series(&ws.join("points").join(id).join("run/series.h5"), s).unwrap()
            })
        }));
    }
    for (k, id) in ids.iter().enumerate() {
        for (c, name) in ["omega", "omega_i"].iter().enumerate() {
            let (nat, lmp) = (&runs[0][k][c], &runs[1][k][c]);
            // the native series starts at t_s with the bed's own state, exactly
            assert_eq!(nat.meta.t0, 0.0);
            assert_eq!(nat.values[0], expect[c], "native {id} {name}");
            // LAMMPS's starts one interval later (its fix ave/time rows after t_s): at the
            // common times the two engines follow the same grains, to LAMMPS's last digits
            let shift = ((lmp.meta.t0 - nat.meta.t0) / nat.meta.dt).round() as usize;
            assert_eq!(shift, 1, "{id} {name}: LAMMPS t0 {}", lmp.meta.t0);
            for j in 0..3 {
                let (a, b) = (nat.values[j + shift], lmp.values[j]);
                assert!(
                    (a - b).abs() <= 1e-7 * a.abs(),
                    "{id} {name} at sample {j}: native {a}, LAMMPS {b}"
                );
            }
        }
    }
    // settling first: both points settle the same bed alike, bit for bit; without the bed
    // each point inserts its own grains from its own seed
    let with = workflow(
        tmp.path(),
        "with.toml",
        "native",
        &format!("settle_time = 0.001\n{line}"),
    );
    let without = workflow(tmp.path(), "without.toml", "native", "settle_time = 0.001");
    for wf in [&with, &without] {
        ok(shaker(&["make", wf.to_str().unwrap(), "run"]));
    }
    let at = |name: &str, id: &str| first(&tmp.path().join(format!("ws-{name}")), id, "omega");
    assert_eq!(
        at("with.toml", ids[0]).to_bits(),
        at("with.toml", ids[1]).to_bits()
    );
    assert_ne!(at("without.toml", ids[0]), at("without.toml", ids[1]));
    // the bed is part of the configuration: its hash changes the points' config hash
    let hash = |wf: &Path| {
        let w = shaker::config::load(wf).unwrap();
        w.points().unwrap()[0].config_hash()
    };
    assert_ne!(hash(&with), hash(&without));
}

/// `wf` with its bed replaced by `text` (and the hash the workflow names updated to it).
fn with_bed_text(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("edited.data");
    std::fs::write(&path, text).unwrap();
    let hash = blake3::hash(text.as_bytes()).to_hex().to_string();
    let edited = format!("initial_bed = {{ path = \"edited.data\", blake3 = \"{hash}\" }}");
    workflow(
        dir,
        "edited.toml",
        "native",
        &format!("settle_time = 0.0\n{edited}"),
    )
}

#[test]
fn a_bed_that_is_not_the_workflows_is_refused_and_none_of_its_text_reaches_a_deck() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let line = make_bed(dir);
    let good = std::fs::read_to_string(dir.join("bed.data")).unwrap();
    // the file changed after the workflow named it: located at the hash
    let wf = workflow(
        dir,
        "hash.toml",
        "native",
        &format!("settle_time = 0.0\n{line}"),
    );
    std::fs::write(
        dir.join("bed.data"),
        good.replace("Velocities", "Velocities # edited"),
    )
    .unwrap();
    let e = text(&shaker(&["config", "check", wf.to_str().unwrap()]));
    let at_line = std::fs::read_to_string(&wf)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("initial_bed"))
        .unwrap()
        + 1;
    assert!(
        e.contains(&format!("hash.toml:{at_line}:"))
            && e.contains("run.initial_bed.blake3")
            && e.contains("bed.data"),
        "line {at_line}: {e}"
    );
    std::fs::write(dir.join("bed.data"), &good).unwrap();
    ok(shaker(&["config", "check", wf.to_str().unwrap()]));
    // a missing file
    std::fs::rename(dir.join("bed.data"), dir.join("gone.data")).unwrap();
    let e = text(&shaker(&["config", "check", wf.to_str().unwrap()]));
    assert!(
        e.contains("run.initial_bed.path") && e.contains("bed.data"),
        "{e}"
    );
    std::fs::rename(dir.join("gone.data"), dir.join("bed.data")).unwrap();
    // its grains: one too few, another diameter, one outside, two on top of each other
    let lines: Vec<&str> = good.lines().collect();
    let atom = |id: u64| {
        lines
            .iter()
            .position(|l| {
                l.split_whitespace().next() == Some(&id.to_string())
                    && l.split_whitespace().count() == 7
            })
            .unwrap()
    };
    let edit = |f: &dyn Fn(&mut Vec<String>)| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        f(&mut l);
        l.join("\n") + "\n"
    };
    let set_col = |l: &mut Vec<String>, id: u64, col: usize, v: &str| {
        let k = atom(id);
        let mut f: Vec<String> = l[k].split_whitespace().map(String::from).collect();
        f[col] = v.into();
        l[k] = f.join(" ");
    };
    let xyz_of = |id: u64| -> Vec<String> {
        lines[atom(id)]
            .split_whitespace()
            .skip(4)
            .map(String::from)
            .collect()
    };
    let cases: Vec<(String, &str)> = vec![
        (
            edit(&|l| {
                let k = atom(30);
                l[k] = "30 2 4e-3 7.85e3 0 0 0.03".into(); // a type-2 atom is not a grain
            }),
            "29 grains",
        ),
        (edit(&|l| set_col(l, 3, 2, "4.1e-3")), "diameter"),
        (
            edit(&|l| set_col(l, 4, 4, "0.0125")),
            "outside the container",
        ),
        (
            edit(&|l| {
                let p = xyz_of(6);
                for (c, v) in p.iter().enumerate() {
                    set_col(l, 5, 4 + c, v);
                }
            }),
            "overlaps grain",
        ),
    ];
    for (bed, what) in &cases {
        let wf = with_bed_text(dir, bed);
        let e = text(&shaker(&["config", "check", wf.to_str().unwrap()]));
        assert!(
            e.contains(what) && e.contains("run.initial_bed") && e.contains("edited.data"),
            "{what}: {e}"
        );
    }
    // text in the bed file never reaches a deck: LAMMPS's copy (initial.data) and LIGGGHTS's
    // grains.data are written anew from the parsed numbers
    let hostile = good.replacen('\n', "\nshell touch pwned\n", 1);
    let wf = with_bed_text(dir, &hostile);
    let orig = shaker::deck::data::read_lammps_data(&dir.join("bed.data")).unwrap();
    let native = std::fs::read_to_string(&wf).unwrap();
    for (engine, data) in [("lammps", "initial.data"), ("liggghts", "grains.data")] {
        let text = native.replace("engine = \"native\"", &format!("engine = \"{engine}\""));
        std::fs::write(&wf, text).unwrap();
        let out = dir.join(format!("deck-{engine}"));
        ok(shaker(&[
            "deck",
            wf.to_str().unwrap(),
            "--point",
            "gamma-30",
            "-o",
            out.to_str().unwrap(),
        ]));
        let copy = std::fs::read_to_string(out.join(data)).unwrap();
        assert!(
            !copy.contains("shell") && !copy.contains("pwned"),
            "{engine}"
        );
        let main = std::fs::read_to_string(out.join("in.shaker")).unwrap();
        assert!(
            main.contains("read_data") && !main.contains("create_atoms"),
            "{main}"
        );
        let back = shaker::deck::data::read_lammps_data(&out.join(data)).unwrap();
        assert_eq!(
            (back.x, back.v, back.omega),
            (orig.x.clone(), orig.v.clone(), orig.omega.clone()),
            "{engine}"
        );
    }
}

#[test]
fn a_sweep_over_beds_names_its_points_by_the_beds_and_locates_a_wrong_one_at_its_axis() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let line = make_bed(dir);
    let settle = dir.join("settle.toml");
    let other = dir.join("other.data");
    let s = ok(shaker(&[
        "bed",
        settle.to_str().unwrap(),
        "--seed",
        "5",
        "-o",
        other.to_str().unwrap(),
    ]));
    let line2 = s.lines().find(|l| l.starts_with("initial_bed = ")).unwrap();
    assert_ne!(
        std::fs::read(dir.join("bed.data")).unwrap(),
        std::fs::read(&other).unwrap(),
        "another seed, another bed"
    );
    let table = |l: &str| l.trim_start_matches("initial_bed = ").to_string();
    let sweep = |second: &str| {
        let wf = workflow(dir, "sweep.toml", "native", "settle_time = 0.0");
        let text = std::fs::read_to_string(&wf)
            .unwrap()
            .replace("gamma = [30.0, 40.0]", "gamma = 30.0")
            + &format!(
                "[sweep]\naxes = {{ \"run.initial_bed\" = [{}, {}] }}\n",
                table(&line),
                second
            );
        std::fs::write(&wf, text).unwrap();
        wf
    };
    let wf = sweep(&table(line2));
    let w = shaker::config::load(&wf).unwrap();
    let points = w.points().unwrap();
    let ids: Vec<&str> = points.iter().map(|p| p.id.as_str()).collect();
    assert_eq!(
        ids,
        ["gamma-30_initial_bed-bed", "gamma-30_initial_bed-other"]
    );
    assert_eq!(points[1].initial_bed.as_deref(), Some(other.as_path()));
    let params = shaker::engine::native::dem_params(&points[1]).unwrap();
    let st = shaker::engine::native::initial_state(&points[1], &params).unwrap();
    assert_eq!(
        st.x,
        shaker::deck::data::read_lammps_data(&other).unwrap().x
    );
    // the second bed's hash wrong: located at the sweep axis
    let wrong = table(line2).replace("blake3 = \"", "blake3 = \"0");
    let wf = sweep(&wrong);
    let e = text(&shaker(&["config", "check", wf.to_str().unwrap()]));
    assert!(
        e.contains("sweep.axes.run.initial_bed")
            && e.contains("other.data")
            && e.contains("blake3"),
        "{e}"
    );
    // the second bed with a grain outside the container (its hash right): config check judges
    // every bed of the sweep, not only the first
    let text_b = std::fs::read_to_string(&other).unwrap();
    let moved: Vec<String> = text_b
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            if f.len() == 7 && f[0] == "4" && f[1] == "1" {
                format!("4 1 {} {} 0.0125 {} {}", f[2], f[3], f[5], f[6])
            } else {
                l.to_string()
            }
        })
        .collect();
    let moved = moved.join("\n") + "\n";
    std::fs::write(dir.join("outside.data"), &moved).unwrap();
    let hash = blake3::hash(moved.as_bytes()).to_hex().to_string();
    let wf = sweep(&format!(
        "{{ path = \"outside.data\", blake3 = \"{hash}\" }}"
    ));
    let e = text(&shaker(&["config", "check", wf.to_str().unwrap()]));
    assert!(
        e.contains("outside.data") && e.contains("outside the container"),
        "{e}"
    );
}

/// A light blade (I = 1e-10 kg m^2) in a 12 mm cylinder over 60 grains: the grains settling
/// on it push it round.
fn blade_workflow(dir: &Path, name: &str, run_extra: &str) -> PathBuf {
    let path = dir.join(name);
    let text = format!(
        "[workflow]\nname = \"t\"\nworkspace = \"ws-{name}\"\n\
         [system.container]\nradius = 0.012\nheight = 0.08\ncone_apex_height = 0.002\ncap_radius = 0.003\n\
         [system.blade]\nenabled = true\nlength = 0.012\nthickness = 0.002\nheight = 0.004\ninertia = 1e-10\nclearance = 0.006\n\
         [drive]\ngamma = [30.0]\n\
         [run]\nengine = \"native\"\nn_grains = 60\ntimestep = 1e-6\nrun_time = 0.002\noutput_interval = 1e-4\nseed = 11\n{run_extra}\n\
         [analysis]\nseries = [\"omega\", \"omega_i\", \"blade\"]\nnperseg = 8\nlog_bins = 4\ntau_f = [0.001]\n\
         [fit]\nmodels = [\"ou\"]\n"
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_bed_settled_on_the_blade_is_turned_back_to_the_blade_at_rest() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let wf = blade_workflow(dir, "settle.toml", "settle_time = 0.1");
    let bed = dir.join("bed.data");
    let s = shaker_bed(&wf, &bed);
    let theta: f64 = s
        .lines()
        .find_map(|l| l.strip_prefix("the blade turned by "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap_or_else(|| panic!("no blade angle:\n{s}"))
        .parse()
        .unwrap();
    assert!(
        theta.abs() > 0.1,
        "the blade turned by {theta} rad: no test"
    );
    let line = bed_line(&s);
    // a run from the bed starts: the bed fits the blade at rest at theta = 0
    let run = blade_workflow(dir, "run.toml", &format!("settle_time = 0.0\n{line}"));
    ok(shaker(&["make", run.to_str().unwrap(), "run"]));
    // the grains as they lay around the turned blade (the bed turned by +theta) are refused:
    // they overlap the blade at rest
    let mut st = shaker::deck::data::read_lammps_data(&bed).unwrap();
    st.rotate_about_axis(theta);
    let w = shaker::config::load(&run).unwrap();
    let plan = shaker::deck::lammps::plan(&w.points().unwrap()[0]).unwrap();
    let density = w.points().unwrap()[0].config.system.grains.density;
    let text_turned =
        shaker::deck::data::lammps_data_titled(&st, density, plan.box_lo, plan.box_hi, "turned");
    std::fs::write(dir.join("turned.data"), &text_turned).unwrap();
    let hash = blake3::hash(text_turned.as_bytes()).to_hex().to_string();
    let turned = blade_workflow(
        dir,
        "turned.toml",
        &format!(
            "settle_time = 0.0\ninitial_bed = {{ path = \"turned.data\", blake3 = \"{hash}\" }}"
        ),
    );
    let out = shaker(&["make", turned.to_str().unwrap(), "run"]);
    let e = text(&out);
    assert!(
        !out.status.success() && e.contains("overlaps the blade"),
        "{e}"
    );
}

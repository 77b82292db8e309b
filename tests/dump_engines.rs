//! The readers on dumps and logs written by the real engines, unedited: LAMMPS's own granular
//! example (`lammps-examples`: examples/granular/in.pour.flatwall, with its dump line enabled
//! and a shorter run) and a LIGGGHTS 3.8 deck (text dump with trailing spaces, binary dump with
//! the old header).

use shaker::dump::{read_bytes, read_file, read_log};
use std::path::Path;

const EXAMPLE: &str = "/usr/share/lammps/examples/granular/in.pour.flatwall";

#[test]
fn lammps_granular_example_dump_and_log() {
    let src = std::fs::read_to_string(EXAMPLE).unwrap_or_else(|e| {
        panic!("{EXAMPLE}: {e} (apt-get install --no-install-recommends lammps-examples)")
    });
    let tmp = tempfile::tempdir().unwrap();
    let deck = src
        .replace("#dump", "dump")
        .replace("run             5000", "run             1000");
    assert_ne!(deck, src);
    std::fs::write(tmp.path().join("in.example"), &deck).unwrap();
    let st = shaker::spawn::command("lmp")
        .args(["-in", "in.example"])
        .current_dir(tmp.path())
        .output()
        .expect("lmp");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stdout)
    );
    let p = read_file(&tmp.path().join("pour_two_types.dump"), None);
    assert!(p.error.is_none(), "{:?}", p.error);
    assert_eq!(p.snapshots.len(), 11);
    let log = read_log(&std::fs::read(tmp.path().join("log.lammps")).unwrap());
    assert!(
        log.version.as_deref().unwrap_or("").contains("2021"),
        "{:?}",
        log.version
    );
    assert_eq!(log.timestep, Some(0.001));
    let sec = log.sections.last().unwrap();
    assert!(sec.complete);
    assert_eq!(sec.columns, ["Step", "Atoms", "KinEng"]);
    let atoms = sec.column("Atoms").unwrap();
    for (s, n) in p.snapshots.iter().zip(&atoms) {
        assert_eq!(s.columns, ["id", "type", "radius", "mass", "x", "y", "z"]);
        assert_eq!(s.natoms() as f64, *n, "step {}", s.timestep);
        let r = s.column("radius").unwrap();
        assert!(r.iter().all(|r| (0.25..=0.5).contains(r)));
        assert!(s
            .coordinate(2)
            .unwrap()
            .iter()
            .all(|z| (0.0..=30.0).contains(z)));
    }
}

fn liggghts(dir: &Path) {
    let deck = "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\nunits si\n\
region reg block -0.05 0.05 -0.05 0.05 0 0.1 units box\ncreate_box 1 reg\nneighbor 0.002 bin\nneigh_modify delay 0\n\
fix m1 all property/global youngsModulus peratomtype 5.e6\nfix m2 all property/global poissonsRatio peratomtype 0.45\n\
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.9\nfix m4 all property/global coefficientFriction peratomtypepair 1 0.3\n\
pair_style gran model hertz tangential history\npair_coeff * *\ntimestep 1e-5\nfix gravi all gravity 9.81 vector 0.0 0.0 -1.0\n\
fix zwall all wall/gran model hertz tangential history primitive type 1 zplane 0.0\n\
create_atoms 1 single 0.01 0 0.01 units box\ncreate_atoms 1 single -0.01 0.005 0.02 units box\ncreate_atoms 1 single 0.0 -0.01 0.03 units box\n\
set atom * diameter 0.004 density 2500 vx 0.1 vy 0.05\nfix integr all nve/sphere\n\
dump d1 all custom 100 dump.txt id type x y z vx vy vz\ndump d2 all custom 100 dump.bin id type x y z vx vy vz\nrun 3000\n";
    std::fs::write(dir.join("in.lg"), deck).unwrap();
    // not -screen none (PITFALLS: it can segfault)
    let st = shaker::spawn::command("liggghts")
        .args(["-in", "in.lg"])
        .current_dir(dir)
        .output()
        .expect("liggghts is installed");
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stdout)
    );
}

#[test]
fn liggghts_text_and_old_binary_dumps_agree_and_feed_shaker_series() {
    let tmp = tempfile::tempdir().unwrap();
    liggghts(tmp.path());
    let text = read_file(&tmp.path().join("dump.txt"), None)
        .into_result()
        .unwrap();
    let cols: Vec<String> = ["id", "type", "x", "y", "z", "vx", "vy", "vz"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let bin = read_bytes(
        &std::fs::read(tmp.path().join("dump.bin")).unwrap(),
        Some(&cols),
    )
    .into_result()
    .unwrap();
    assert_eq!(text.len(), 31);
    assert_eq!(bin.len(), text.len());
    for (t, b) in text.iter().zip(&bin) {
        assert_eq!(t.timestep, b.timestep);
        assert_eq!(t.columns, b.columns);
        for (x, y) in t.data.iter().zip(&b.data) {
            // LIGGGHTS text dumps print %g: 6 significant digits
            assert!(
                (x - y).abs() <= 5e-6 * y.abs() + 1e-12,
                "step {}: {x} vs {y}",
                t.timestep
            );
        }
    }
    let log = read_log(&std::fs::read(tmp.path().join("log.liggghts")).unwrap());
    assert_eq!(log.timestep, Some(1e-5));
    // shaker series on the binary dump, time step from the log
    let out = tmp.path().join("s.h5");
    let st = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .arg("series")
        .arg(tmp.path().join("dump.bin"))
        .args(["--columns", "id,type,x,y,z,vx,vy,vz", "--log"])
        .arg(tmp.path().join("log.liggghts"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let om = shaker::store::read_series(&out, "omega").unwrap();
    assert_eq!(om.values.len(), 31);
    assert!((om.meta.dt - 1e-3).abs() < 1e-15);
    let s = &bin[5];
    let (x, y, vx, vy) = (
        s.column("x").unwrap(),
        s.column("y").unwrap(),
        s.column("vx").unwrap(),
        s.column("vy").unwrap(),
    );
    assert_eq!(om.values[5], shaker::series::omega_paper(&x, &y, &vx, &vy));
    assert!(om.values[5] != 0.0);

    // a truncated copy: the complete snapshots are used, the warning names offset and snapshot
    let bytes = std::fs::read(tmp.path().join("dump.bin")).unwrap();
    let cut = tmp.path().join("cut.bin");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out2 = tmp.path().join("cut.h5");
    let st = shaker::spawn::command(env!("CARGO_BIN_EXE_shaker"))
        .arg("series")
        .arg(&cut)
        .args(["--columns", "id,type,x,y,z,vx,vy,vz", "--dt", "1e-5", "-o"])
        .arg(&out2)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let warn = String::from_utf8_lossy(&st.stderr);
    assert!(
        warn.contains("cut.bin: byte ") && warn.contains("snapshot 15"),
        "{warn}"
    );
    let part = shaker::store::read_series(&out2, "omega").unwrap();
    assert_eq!(part.values[..], om.values[..15]);
}

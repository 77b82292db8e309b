//! A small vibrated bed (150 grains, Gamma = 40, f = 200 Hz, container frame) in the native
//! engine and in the real LAMMPS from the same initial state: the mean translational kinetic
//! energy, the bed height (mean z) and the variance of Omega over the shaken interval agree
//! within their statistical errors (block averages). The runs are chaotic, so trajectories
//! decorrelate; only statistics are compared.
//!
//! Alignment: same time step (2e-6 s) and step numbering, the same tsuji alpha
//! (LAMMPS input e_in = `tsuji_input_for(0.9)`), rigid-wall moduli given to LAMMPS explicitly,
//! full-radius wall torque lever in both (LAMMPS `fix wall/gran` convention).

mod dem_support;
use shaker::dem::contact::damping::{tsuji_input_for, Damping};
use shaker::dem::{
    ConeHistory, ContactLaw, Container, Drive, Floor, Frame, Guards, Params, Simulation, State,
    WallCurvature,
};

const N: usize = 150;
const DT: f64 = 2e-6;
const EVERY: u64 = 100;
const SETTLE: u64 = 15_000;
const SHAKE: u64 = 60_000;
/// Shaken samples discarded as transient.
const SKIP: usize = 100;

struct Stats {
    ke: Vec<f64>,
    z: Vec<f64>,
    om: Vec<f64>,
}

/// Mean and standard error from `nb` block means.
fn block(v: &[f64], nb: usize, f: impl Fn(&[f64]) -> f64) -> (f64, f64) {
    let m = v.len() / nb;
    let b: Vec<f64> = (0..nb).map(|k| f(&v[k * m..(k + 1) * m])).collect();
    let mean = b.iter().sum::<f64>() / nb as f64;
    let var = b.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (nb - 1) as f64;
    (mean, (var / nb as f64).sqrt())
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}
fn variance(v: &[f64]) -> f64 {
    let m = mean(v);
    v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64
}

#[test]
fn vibrated_bed_statistics_match_lammps() {
    let (e_young, nu, mu, e) = (2e9, 0.3, 0.3, 0.9);
    let (rc, hc, h, cap) = (0.015, 0.06, 0.002, 0.003);
    let (gam, f) = (40.0, 200.0);
    let w = 2.0 * std::f64::consts::PI * f;
    let ts = SETTLE as f64 * DT;
    let damping = Damping::tsuji_from_input(tsuji_input_for(e));
    let container = Container {
        radius: rc,
        height: hc,
        floor: Floor::Up { h, cap },
        side_and_lid: true,
        has_floor: true,
    };
    let params = Params {
        dt: DT,
        pair: ContactLaw::pair(e_young, nu, mu, damping),
        wall: ContactLaw::rigid_wall(e_young, nu, mu, damping),
        wall_lever_overlap: 0.0,
        wall_curvature: WallCurvature::Flat,
        cone_history: ConeHistory::Continuous,
        container,
        drive: Drive {
            gravity: 9.81,
            amplitude: gam * 9.81 / (w * w),
            omega: w,
            start: ts,
            frame: Frame::Container,
        },
        blade: None,
        skin: 4e-4,
        threads: 1,
        reorder: true,
        guards: Guards {
            max_overlap_fraction: 0.1,
            escape_margin: 0.004,
        },
    };
    let state =
        State::lattice_in_container(&container, None, N, 0.002, 7800.0, 0.05, 11).expect("insert");
    // ---- LAMMPS
    let dir = tempfile::tempdir().expect("tmp");
    let mut data = String::new();
    for i in 0..N {
        let (x, v) = (state.x[i], state.v[i]);
        data += &format!(
            "create_atoms 1 single {:.17e} {:.17e} {:.17e} units box\n",
            x[0], x[1], x[2]
        );
        data += &format!(
            "set atom {} vx {:.17e} vy {:.17e} vz {:.17e}\n",
            i + 1,
            v[0],
            v[1],
            v[2]
        );
    }
    data += "set atom * diameter 0.004\nset atom * density 7800\n";
    std::fs::write(dir.path().join("atoms.in"), data).expect("write");
    let deck = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/lammps/bed.in");
    let vars: Vec<(&str, String)> = vec![
        ("data", "atoms.in".into()),
        ("E", format!("{e_young:e}")),
        ("e", format!("{:.12}", tsuji_input_for(e))),
        ("mu", format!("{mu}")),
        ("dt", format!("{DT:e}")),
        ("Rc", format!("{rc}")),
        ("Hc", format!("{hc}")),
        ("h", format!("{h}")),
        ("rcap", format!("{cap}")),
        ("ts", format!("{ts:e}")),
        ("Gam", format!("{gam}")),
        ("f", format!("{f}")),
        ("every", format!("{EVERY}")),
        ("nrun", format!("{}", SETTLE + SHAKE)),
    ];
    let lmp = std::env::var("SHAKER_LMP").unwrap_or_else(|_| "lmp".into());
    let mut cmd = shaker::spawn::command(&lmp);
    cmd.current_dir(dir.path()).arg("-in").arg(&deck).args([
        "-log",
        "log.lammps",
        "-screen",
        "none",
    ]);
    for (k, v) in &vars {
        cmd.args(["-var", k, v]);
    }
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {lmp} ({e}); install LAMMPS or set SHAKER_LMP"));
    let log = std::fs::read_to_string(dir.path().join("log.lammps")).unwrap_or_default();
    assert!(
        out.status.success(),
        "lmp failed: {}",
        log.lines().rev().take(5).collect::<Vec<_>>().join("\n")
    );
    let mut lmp_stats = Stats {
        ke: vec![],
        z: vec![],
        om: vec![],
    };
    let mut in_thermo = false;
    for line in log.lines() {
        if line.trim_start().starts_with("Step") {
            in_thermo = true;
            continue;
        }
        if line.starts_with("Loop time") {
            in_thermo = false;
        }
        if !in_thermo {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
        if v.len() == 5 && v[0] as u64 > SETTLE {
            assert_eq!(v[4] as usize, N, "LAMMPS lost grains");
            lmp_stats.ke.push(v[1] / N as f64);
            lmp_stats.z.push(v[2]);
            lmp_stats.om.push(v[3]);
        }
    }
    // ---- native
    let mut sim = Simulation::new(params, state, 0.0).expect("setup");
    sim.run(SETTLE).expect("settle");
    let mut nat = Stats {
        ke: vec![],
        z: vec![],
        om: vec![],
    };
    for _ in 0..SHAKE / EVERY {
        sim.run(EVERY).expect("shake");
        let s = &sim.state;
        let ke: f64 = (0..N)
            .map(|i| 0.5 * s.mass[i] * s.v[i].iter().map(|a| a * a).sum::<f64>())
            .sum();
        nat.ke.push(ke / N as f64);
        nat.z.push(s.x.iter().map(|x| x[2]).sum::<f64>() / N as f64);
        let (x, y): (Vec<f64>, Vec<f64>) = s.x.iter().map(|p| (p[0], p[1])).unzip();
        let (vx, vy): (Vec<f64>, Vec<f64>) = s.v.iter().map(|p| (p[0], p[1])).unzip();
        nat.om.push(shaker::series::omega_paper(&x, &y, &vx, &vy));
    }
    assert_eq!(nat.ke.len(), lmp_stats.ke.len());
    let nb = 10;
    for (name, a, b, fun) in [
        (
            "mean kinetic energy [J]",
            &nat.ke,
            &lmp_stats.ke,
            mean as fn(&[f64]) -> f64,
        ),
        ("bed height [m]", &nat.z, &lmp_stats.z, mean),
        ("Omega variance [1/s^2]", &nat.om, &lmp_stats.om, variance),
    ] {
        let (ma, sa) = block(&a[SKIP..], nb, fun);
        let (mb, sb) = block(&b[SKIP..], nb, fun);
        let z = (ma - mb).abs() / (sa * sa + sb * sb).sqrt();
        eprintln!("{name}: native {ma:.4e} +- {sa:.1e}, LAMMPS {mb:.4e} +- {sb:.1e}, |diff| = {z:.2} sigma");
        assert!(ma > 0.0 && mb > 0.0);
        assert!(z < 3.5, "{name} differs by {z:.2} standard errors");
    }
}

//! Rotational symmetry of the faceted side wall (deck::stl), measured in the real LIGGGHTS: a
//! frictionless grain without gravity bounces around inside an n-segment cylinder mesh. On a
//! true cylinder every wall force is radial (and L_z = m (x v_y - y v_x) is conserved); on the
//! polygon the force is along the normal of the facet(s) touched, which is off radial by up to
//! pi/n (the facet's angular half-width). For each impact the test takes the velocity change
//! dv between two snapshots out of contact and the impact azimuth phi (straight flight from the
//! earlier snapshot to the circle R - r), and measures the deflection alpha = angle(-dv) - phi:
//! |alpha| <= pi/n for every impact, and for n = 16 the deflection is really there. Prints, per
//! n, the largest |alpha| n / pi, |dL_z| / L_z over the run and LIGGGHTS's wall time
//! (`cargo test --release --test liggghts_mesh -- --nocapture`).

use shaker::deck::stl::Mesh;
use shaker::dump;
use std::f64::consts::PI;

const R_CYL: f64 = 0.015;
const RAD: f64 = 0.002;
const E_REST: f64 = 0.9;

struct Measured {
    /// largest |alpha| over the impacts [rad]
    alpha_max: f64,
    impacts: u32,
    lz_rel: f64,
    secs: f64,
}

/// (relative L_z change, impacts, wall seconds) of one run with `n` segments.
/// One run with `n` segments.
fn run(n: u32) -> Measured {
    let dir = tempfile::tempdir().expect("tempdir");
    let side = Mesh::cylinder(R_CYL, -0.01, 0.01, n).expect("mesh");
    std::fs::write(dir.path().join("side.stl"), side.to_stl("side")).expect("stl");
    let (x0, v0) = ([0.005, 0.0, 0.0], [1.2, 1.6, 0.0]);
    let data = format!(
        "one\n\n1 atoms\n1 atom types\n\n-2e-2 2e-2 xlo xhi\n-2e-2 2e-2 ylo yhi\n-2e-2 2e-2 zlo zhi\n\n\
         Atoms\n\n1 1 4e-3 7850 {:e} {:e} {:e}\n\nVelocities\n\n1 {:e} {:e} {:e} 0 0 0\n",
        x0[0], x0[1], x0[2], v0[0], v0[1], v0[2]
    );
    std::fs::write(dir.path().join("one.data"), data).expect("data");
    let deck = format!(
        "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\n\
         communicate single vel yes\nunits si\nhard_particles yes\nread_data one.data\n\
         fix m1 all property/global youngsModulus peratomtype 2e9\n\
         fix m2 all property/global poissonsRatio peratomtype 0.3\n\
         fix m3 all property/global coefficientRestitution peratomtypepair 1 {E_REST:e}\n\
         fix m4 all property/global coefficientFriction peratomtypepair 1 0.0\n\
         pair_style gran model hertz tangential history\npair_coeff * *\n\
         neighbor 1e-3 bin\nneigh_modify delay 0\ntimestep 2e-6\n\
         fix side all mesh/surface file side.stl type 1\n\
         fix walls all wall/gran model hertz tangential history mesh n_meshes 1 meshes side\n\
         fix integr all nve/sphere\n\
         dump d all custom 100 dump.bin id x y z vx vy vz\nrun 100000\n"
    );
    std::fs::write(dir.path().join("in.mesh"), deck).expect("deck");
    let t = std::time::Instant::now();
    let out = shaker::spawn::command(
        std::env::var("SHAKER_LIGGGHTS").unwrap_or_else(|_| "liggghts".into()),
    )
    .current_dir(dir.path())
    .args(["-in", "in.mesh", "-log", "log.mesh"])
    .output()
    .expect("cannot run liggghts");
    let secs = t.elapsed().as_secs_f64();
    let log = std::fs::read_to_string(dir.path().join("log.mesh")).unwrap_or_default();
    assert!(out.status.success() && !log.contains("ERROR"), "{log}");
    let cols: Vec<String> = ["id", "x", "y", "z", "vx", "vy", "vz"]
        .iter()
        .map(|c| c.to_string())
        .collect();
    let snaps = dump::read_file(&dir.path().join("dump.bin"), Some(&cols))
        .into_result()
        .expect("dump");
    assert_eq!(snaps.len(), 1001);
    let row = |s: &dump::Snapshot| -> [f64; 6] {
        let mut r = [0.0; 6];
        r.copy_from_slice(&s.data[1..7]);
        r
    };
    let lz = |r: [f64; 6]| r[0] * r[4] - r[1] * r[3];
    // out of contact: inside the polygon's inscribed circle by more than the grain radius
    let free_r = R_CYL * (PI / n as f64).cos() - RAD - 1e-7;
    let free: Vec<[f64; 6]> = snaps
        .iter()
        .map(row)
        .filter(|r| (r[0] * r[0] + r[1] * r[1]).sqrt() < free_r)
        .collect();
    let (mut impacts, mut alpha_max) = (0, 0.0f64);
    for w in free.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dv = [b[3] - a[3], b[4] - a[4]];
        if (dv[0] * dv[0] + dv[1] * dv[1]).sqrt() < 1e-6 {
            continue; // no impact between these snapshots
        }
        impacts += 1;
        // the wall pushes inward: -dv points along +r at phi on a true cylinder; straight flight from a to |x + v t| = R - r
        let (px, py, vx, vy) = (a[0], a[1], a[3], a[4]);
        let rr = R_CYL - RAD;
        let (qa, qb, qc) = (
            vx * vx + vy * vy,
            2.0 * (px * vx + py * vy),
            px * px + py * py - rr * rr,
        );
        let t = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        let phi = (py + vy * t).atan2(px + vx * t);
        let mut alpha = (-dv[1]).atan2(-dv[0]) - phi;
        while alpha > PI {
            alpha -= 2.0 * PI;
        }
        while alpha < -PI {
            alpha += 2.0 * PI;
        }
        alpha_max = alpha_max.max(alpha.abs());
    }
    let l0 = lz(row(&snaps[0]));
    let l1 = lz(row(snaps.last().expect("snap")));
    Measured {
        alpha_max,
        impacts,
        lz_rel: (l1 - l0).abs() / l0.abs(),
        secs,
    }
}

#[test]
fn faceted_side_wall_deflects_impacts_by_at_most_half_a_facet() {
    let mut table = vec![];
    for n in [16u32, 64, 128] {
        let m = run(n);
        eprintln!(
            "n = {n:3}: max |alpha| n/pi = {:.3} over {} impacts, |dL_z|/L_z = {:.3e}, liggghts {:.2} s",
            m.alpha_max * n as f64 / PI,
            m.impacts,
            m.lz_rel,
            m.secs
        );
        assert!(m.impacts >= 8, "only {} wall impacts", m.impacts);
        // half a facet, plus the straight-flight estimate of phi (contact at R cos(pi/n) - r)
        assert!(
            m.alpha_max <= PI / n as f64 * 1.05 + 2e-3,
            "n = {n}: deflection {} above pi/n",
            m.alpha_max
        );
        table.push(m);
    }
    // 16 segments: the impacts are deflected measurably off radial
    assert!(
        table[0].alpha_max > 0.2 * PI / 16.0,
        "n = 16: max deflection {}",
        table[0].alpha_max
    );
}

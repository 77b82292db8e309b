//! The audit decks for LIGGGHTS 3.8.0 (`pair_style gran model hertz tangential history`,
//! material through `fix property/global`, primitive walls). Atoms come from a generated data
//! file (atom_style granular: id type diameter density x y z; velocities with omega).

use super::checks::{
    self, angmom_check, measured_restitution, slide_check, HertzDamping, BELT_V, SLIDE_E, SLIDE_MU,
    SLIDE_VN, SLIDE_VT, WALL_E,
};
use super::deck::{num, run_deck, Deck};

use super::{Check, Material, Oblique};
use anyhow::{Context, Result};
use std::path::Path;

/// Data file text for spheres at `x` with velocities `v` and spins `w`, box `lo..hi` per axis.
pub fn data_file(
    m: &Material,
    x: &[[f64; 3]],
    v: &[[f64; 3]],
    w: &[[f64; 3]],
    lo: [f64; 3],
    hi: [f64; 3],
) -> String {
    let mut s = format!("shaker audit\n\n{} atoms\n1 atom types\n\n", x.len());
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        s += &format!("{} {} {ax}lo {ax}hi\n", num(lo[k]), num(hi[k]));
    }
    s += "\nAtoms\n\n";
    for (i, p) in x.iter().enumerate() {
        s += &format!(
            "{} 1 {} {} {} {} {}\n",
            i + 1,
            num(m.diameter),
            num(m.density),
            num(p[0]),
            num(p[1]),
            num(p[2])
        );
    }
    s += "\nVelocities\n\n";
    for i in 0..x.len() {
        s += &format!(
            "{} {} {} {} {} {} {}\n",
            i + 1,
            num(v[i][0]),
            num(v[i][1]),
            num(v[i][2]),
            num(w[i][0]),
            num(w[i][1]),
            num(w[i][2])
        );
    }
    s
}

fn header(d: &mut Deck, m: &Material, e: f64, data: &str) {
    d.line("atom_style granular")
        .line("atom_modify map array")
        .line("boundary f f f")
        .line("newton off")
        .line("communicate single vel yes")
        .line("units si")
        .line("hard_particles yes")
        .line(format!("read_data {data}"))
        .line(format!(
            "fix m1 all property/global youngsModulus peratomtype {}",
            num(m.young)
        ))
        .line(format!(
            "fix m2 all property/global poissonsRatio peratomtype {}",
            num(m.poisson)
        ))
        .line(format!(
            "fix m3 all property/global coefficientRestitution peratomtypepair 1 {}",
            num(e)
        ))
        .line(format!(
            "fix m4 all property/global coefficientFriction peratomtypepair 1 {}",
            num(m.friction)
        ))
        .line("pair_style gran model hertz tangential history")
        .line("pair_coeff * *")
        .line("neighbor 0.002 bin")
        .line("neigh_modify delay 0")
        .line("fix integr all nve/sphere");
}

fn write(dir: &Path, name: &str, text: &str) -> Result<()> {
    let p = dir.join(name);
    std::fs::write(&p, text).with_context(|| p.display().to_string())
}

/// Every LIGGGHTS check.
pub fn audit(bin: &Path, dir: &Path, m: &Material) -> Result<Vec<Check>> {
    let mut out = Vec::new();
    let big = ([-0.05; 3], [0.05; 3]);

    // angular momentum
    let o = Oblique::default();
    write(
        dir,
        "data_angmom",
        &data_file(m, &o.x, &o.v, &o.omega, big.0, big.1),
    )?;
    let mut d = Deck::default();
    header(&mut d, m, m.restitution, "data_angmom");
    d.line("compute om all property/atom omegax omegay omegaz radius")
        .line("variable lx atom mass*(y*vz-z*vy)+0.4*mass*c_om[4]*c_om[4]*c_om[1]")
        .line("variable ly atom mass*(z*vx-x*vz)+0.4*mass*c_om[4]*c_om[4]*c_om[2]")
        .line("variable lz atom mass*(x*vy-y*vx)+0.4*mass*c_om[4]*c_om[4]*c_om[3]")
        .line("compute L all reduce sum v_lx v_ly v_lz")
        .line("variable r12 equal sqrt((x[1]-x[2])^2+(y[1]-y[2])^2+(z[1]-z[2])^2)")
        .line(format!("timestep {}", num(o.dt)))
        .line("thermo_style custom step c_L[1] c_L[2] c_L[3] v_r12")
        .line("thermo_modify format float %.17g norm no")
        .line("thermo 50")
        .line(format!("run {}", o.steps));
    let t = run_deck(bin, dir, "angmom", &d)?;
    out.push(angmom_check(
        "angmom/gran-hertz-history".into(),
        &t,
        m.diameter,
    )?);

    // head-on restitution
    let x = m.radius() + 0.0002;
    write(
        dir,
        "data_headon",
        &data_file(
            m,
            &[[-x, 0.0, 0.0], [x, 0.0, 0.0]],
            &[[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]],
            &[[0.0; 3]; 2],
            big.0,
            big.1,
        ),
    )?;
    let mut d = Deck::default();
    header(&mut d, m, m.restitution, "data_headon");
    d.line("variable v1 equal vx[1]")
        .line("variable v2 equal vx[2]")
        .line("timestep 1e-7")
        .line("thermo_style custom step v_v1 v_v2")
        .line("thermo_modify format float %.17g norm no")
        .line("thermo 100")
        .line("run 8000");
    let t = run_deck(bin, dir, "headon", &d)?;
    out.push(checks::restitution(
        "restitution/hertz-liggghts",
        measured_restitution(&t, "v_v1", "v_v2")?,
        HertzDamping::Liggghts,
        m,
        |want| format!(
            "input e = {}; LIGGGHTS's damping gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), its contact ODE gives {want:.4}",
            m.restitution
        ),
    ));

    // static overlap and belt on a primitive plane wall
    let delta = checks::wall_overlap(m);
    let wall = |name: &str, z0: f64, shear: bool| -> Result<super::thermo::Thermo> {
        let data = format!("data_{name}");
        write(
            dir,
            &data,
            &data_file(
                m,
                &[[0.0, 0.0, z0]],
                &[[0.0; 3]],
                &[[0.0; 3]],
                [-0.01, -0.01, -0.01],
                [0.01, 0.01, 0.05],
            ),
        )?;
        let mut d = Deck::default();
        header(&mut d, m, WALL_E, &data);
        let extra = if shear {
            format!(" shear x {}", num(BELT_V))
        } else {
            String::new()
        };
        d.line("fix grav all gravity 9.81 vector 0.0 0.0 -1.0")
            .line(format!(
                "fix w all wall/gran model hertz tangential history primitive type 1 zplane 0.0{extra}"
            ))
            .line("variable z1 equal z[1]")
            .line("variable vx1 equal vx[1]")
            .line("timestep 1e-6")
            .line("thermo_style custom step v_z1 v_vx1")
            .line("thermo_modify format float %.17g norm no")
            .line("thermo 100")
            .line("run 30000");
        run_deck(bin, dir, name, &d)
    };
    let t = wall("wall_static", m.radius(), false)?;
    out.push(checks::static_overlap(
        t.tail_mean("v_z1", 0.7)?,
        m,
        "Hertz with E* = E/(2(1-nu^2)) (primitive plane wall)",
    ));
    // friction torque lever arm: sliding impact on a soft plane wall
    let soft = Material {
        young: SLIDE_E,
        friction: SLIDE_MU,
        ..*m
    };
    write(
        dir,
        "data_wall_slide",
        &data_file(
            &soft,
            &[[0.0, 0.0, m.radius() + 1e-4]],
            &[[SLIDE_VT, 0.0, -SLIDE_VN]],
            &[[0.0; 3]],
            [-0.01, -0.01, -0.01],
            [0.01, 0.01, 0.05],
        ),
    )?;
    let mut d = Deck::default();
    header(&mut d, &soft, m.restitution, "data_wall_slide");
    d.line("fix w all wall/gran model hertz tangential history primitive type 1 zplane 0.0")
        .line("compute wy all property/atom omegay")
        .line("variable wy equal c_wy[1]")
        .line("variable z1 equal z[1]")
        .line("timestep 2e-7")
        .line("thermo_style custom step v_wy v_z1")
        .line("thermo_modify format float %.17g norm no")
        .line("thermo 100")
        .line("run 6000");
    let t = run_deck(bin, dir, "wall_slide", &d)?;
    let (wy, z) = (t.series("v_wy")?, t.series("v_z1")?);
    out.push(slide_check(
        wy[wy.len() - 1],
        z[z.len() - 1],
        m,
        HertzDamping::Liggghts,
    ));

    let t = wall("wall_moving", m.radius() - delta, true)?;
    out.push(checks::belt(
        "wall/moving-shear",
        t.tail_mean("v_vx1", 0.67)?,
        format!(
            "primitive plane with `shear x {BELT_V}`; rolling at 2V/7; 0 if the wall velocity is not seen"
        ),
    ));
    Ok(out)
}

//! The decks' insertion lattice (LAMMPS's and LIGGGHTS's `create_atoms` of a point's grains)
//! and whether it fits the container: a workflow can fail it by its geometry alone, so
//! `validate` checks it, located at the field to change.

use super::Point;

/// The insertion lattice: a simple cubic lattice of spacing a = 1.05 d with sites at
/// (i + 1/2) a in x and y (none on the axis) inside radius R - 0.6 d, outside the blade's slot,
/// from one diameter above the floor top; 15 % more sites than grains plus one layer, all
/// below the lid. Returns (a, radius, [z_lo, z_hi]), or the field that does not fit and why.
pub fn insertion_lattice(point: &Point) -> Result<(f64, f64, [f64; 2]), (&'static str, String)> {
    let cfg = &point.config;
    let g = &cfg.system.grains;
    let c = &cfg.system.container;
    let run = &cfg.run;
    let d = point.derived();
    // insertion: simple cubic lattice of spacing 1.05 d above the floor, off the axis
    let lattice = 1.05 * g.diameter;
    let ins_radius = c.radius - 0.6 * g.diameter;
    let slot = cfg.system.blade.enabled.then(|| {
        let b = &cfg.system.blade;
        (
            0.5 * b.length + 0.6 * g.diameter,
            0.5 * b.thickness + 0.6 * g.diameter,
        )
    });
    let z0 = d.floor_top + g.diameter;
    let k0 = (z0 / lattice).ceil();
    let per_layer = sites_per_layer(lattice, ins_radius, slot);
    if per_layer == 0 {
        return Err((
            "system.container.radius",
            format!(
                "the container radius {:e} m holds no grain of diameter {:e} m",
                c.radius, g.diameter
            ),
        ));
    }
    // 15 % more sites than grains, plus one layer: create_atoms picks a random subset
    let layers = ((1.15 * run.n_grains as f64) / per_layer as f64).ceil() + 1.0;
    let ins_z = [(k0 - 0.5) * lattice, (k0 + layers - 0.5) * lattice];
    if ins_z[1] + 0.5 * g.diameter > c.height {
        return Err((
            "system.container.height",
            format!(
                "{} grains need lattice layers up to z = {:e} m at insertion, above the lid at {:e} m: raise system.container.height",
                run.n_grains, ins_z[1], c.height
            ),
        ));
    }
    Ok((lattice, ins_radius, ins_z))
}

/// Lattice sites x = (i + 1/2) a, y = (j + 1/2) a inside radius r, outside the blade slot.
fn sites_per_layer(a: f64, r: f64, slot: Option<(f64, f64)>) -> u64 {
    let n = (r / a).ceil() as i64 + 1;
    let mut count = 0;
    for i in -n..n {
        for j in -n..n {
            let (x, y) = ((i as f64 + 0.5) * a, (j as f64 + 0.5) * a);
            let in_slot = slot.is_some_and(|(hx, hy)| x.abs() <= hx && y.abs() <= hy);
            if x * x + y * y <= r * r && !in_slot {
                count += 1;
            }
        }
    }
    count
}

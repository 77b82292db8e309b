//! Derived values against hand calculations, and sweep resolution.

use shaker::config::{self, Orientation};
use std::path::Path;

fn points(src: &str) -> Vec<config::Point> {
    config::parse(Path::new("wf.toml"), src.to_string())
        .unwrap()
        .points()
        .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

#[test]
fn amplitude_mass_contact_time_by_hand() {
    // Real steel, Gamma = 40, f = 200 Hz.
    let p = &points(
        "[system.grains]\nyoung_modulus = 2e11\n[drive]\ngamma = 40.0\n[run]\ntimestep = 1e-7\n",
    )[0];
    let d = p.derived();
    // A = 40 * 9.81 / (2 pi 200)^2 = 392.4 / 1579136.704 = 2.48490e-4 m
    assert!(rel(d.amplitude, 2.484902e-4) < 1e-6, "{}", d.amplitude);
    // m = 7850 * pi/6 * (4e-3)^3 = 7850 * 3.351032e-8 = 2.630560e-4 kg
    assert!(rel(d.grain_mass, 2.630560e-4) < 1e-6, "{}", d.grain_mass);
    // E* = 2e11 / (2 * 0.91) = 1.0989011e11 Pa
    assert!(rel(d.effective_modulus, 1.0989011e11) < 1e-7);
    // t_c at 2 m/s: 2.87 (m*^2/(R* E*^2 v))^(1/5) with m* = 1.315280e-4 kg, R* = 1e-3 m:
    // (1.729962e-8 / (1e-3 * 1.207584e22 * 2))^(1/5) = 3.724070e-6, t_c = 1.068808e-5 s
    // (physics.md: about 11 us)
    let tc2 = config::hertz_contact_time(&p.config.system.grains, 2.0);
    assert!(rel(tc2, 1.068808e-5) < 1e-6, "{tc2}");
    // t_c ~ v^(-1/5): 0.3 m/s gives 1.068808e-5 * (2/0.3)^0.2 = 1.562002e-5 s (physics.md: 16 us)
    let tc03 = config::hertz_contact_time(&p.config.system.grains, 0.3);
    assert!(rel(tc03, 1.562002e-5) < 1e-6, "{tc03}");
    // impact speed 2 A w = 2 * 2.484902e-4 * 1256.637 = 0.624524 m/s
    assert!(rel(d.impact_speed, 0.624524) < 1e-5, "{}", d.impact_speed);
    assert!(rel(d.recommended_timestep, d.contact_time / 50.0) < 1e-15);
    assert!(rel(d.max_timestep, d.contact_time / 20.0) < 1e-15);
    // Softened E = 2e9 lengthens t_c by 100^(2/5) = 6.3096
    let soft = &points("[drive]\ngamma = 40.0\n")[0];
    assert!(
        rel(
            soft.derived().contact_time / d.contact_time,
            100f64.powf(0.4)
        ) < 1e-12
    );
}

#[test]
fn container_volume_and_floor_by_hand() {
    // Up-cone R = 45 mm, h = 6 mm, cap 3 mm, lid 200 mm.
    let c = config::Container {
        radius: 0.045,
        height: 0.2,
        cone_apex_height: 0.006,
        cap_radius: 0.003,
        orientation: Orientation::Up,
    };
    // Solid under the floor: pi a^2 h + int_a^R 2 pi r (h - s (r - a)) dr, s = h/R.
    let (r, h, a) = (0.045f64, 0.006f64, 0.003f64);
    let s = h / r;
    let n = 200_000;
    let mut solid = std::f64::consts::PI * a * a * h;
    for i in 0..n {
        let rr = a + (r - a) * (i as f64 + 0.5) / n as f64;
        solid += 2.0 * std::f64::consts::PI * rr * (h - s * (rr - a)) * (r - a) / n as f64;
    }
    let cyl = std::f64::consts::PI * r * r * 0.2;
    assert!(rel(config::container_volume(&c), cyl - solid) < 1e-8);
    assert_eq!(config::floor_top(&c), 0.006);
    let down = config::Container {
        orientation: Orientation::Down,
        ..c.clone()
    };
    assert!(rel(config::floor_top(&down), 0.006 * (1.0 - 0.003 / 0.045)) < 1e-15);
    let flat = config::Container {
        orientation: Orientation::Flat,
        ..c
    };
    assert_eq!(config::container_volume(&flat), cyl);
}

#[test]
fn blade_inertia_from_density() {
    let p = &points("[system.blade]\nenabled = true\ndensity = 1200.0\nlength = 0.06\nthickness = 0.008\nheight = 0.015\n")[0];
    // M = 1200 * 0.06 * 0.008 * 0.015 = 8.64e-3 kg; I = M (L^2 + t^2)/12 = 2.6381e-6 kg m^2
    let i = p.derived().blade_inertia.unwrap();
    assert!(rel(i, 8.64e-3 * (0.0036 + 0.000064) / 12.0) < 1e-12, "{i}");
}

#[test]
fn sweep_ids_seeds_and_modes() {
    let ps = points(
        "[drive]\ngamma = [20.0, 40.0]\n[sweep]\naxes = { \"run.n_grains\" = [100, 200] }\n",
    );
    let ids: Vec<&str> = ps.iter().map(|p| p.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "gamma-20_n_grains-100",
            "gamma-20_n_grains-200",
            "gamma-40_n_grains-100",
            "gamma-40_n_grains-200"
        ]
    );
    assert_eq!(ps[3].config.run.n_grains, 200);
    assert_eq!(ps[3].gamma, 40.0);
    // seeds differ per point and are stable across runs and unrelated edits
    let seeds: std::collections::HashSet<u64> = ps.iter().map(|p| p.seed).collect();
    assert_eq!(seeds.len(), 4);
    let again = points("# edited comment\n[drive]\ngamma = [20.0, 40.0]\n[sweep]\naxes = { \"run.n_grains\" = [100, 200] }\n[fit]\nfmin = 0.1\n");
    assert_eq!(again[2].seed, ps[2].seed);
    assert_eq!(again[2].id, ps[2].id);
    let zipped = points(
        "[drive]\ngamma = [20.0, 40.0]\n[sweep]\nmode = \"zip\"\naxes = { \"run.n_grains\" = [100, 200] }\n",
    );
    assert_eq!(zipped.len(), 2);
    assert_eq!(zipped[1].config.run.n_grains, 200);
    // the resolved config hash ignores nothing physical: n_grains changes it
    assert_ne!(ps[0].config_hash(), ps[1].config_hash());
}

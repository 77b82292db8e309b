//! The vibrated beds of `shaker bench dem`: one validated configuration (a workflow's first
//! point, or [`builtin_workflow`]: N = 2600, Gamma = 40, f = 200 Hz, E = 2e9 Pa, dt = 1e-6 s)
//! gives, for any grain count N, the same bed for the native engine and for LAMMPS:
//!
//! 1. [`scaled_point`]: the container radius scaled as R_N = R_2600 sqrt(N / 2600), so the bed
//!    depth (grain volume / floor area, at fixed packing) stays that of the paper's 2600-grain
//!    bed; the cone height and cap stay as configured. The scaled configuration is re-parsed
//!    and validated like any workflow.
//! 2. [`prepare`]: a dense start, a jittered fcc packing (nearest-neighbour distance 1.03 d,
//!    jitter +-0.008 d per component, so no two grains and no grain and wall overlap) filling the
//!    container from the floor up, relaxed under gravity and shaken for 40 drive periods by
//!    the native engine; cached as a LAMMPS data file keyed by a hash of the physics
//!    ([`bed_key`]), so later invocations read it.
//! 3. `deck::data::{write_lammps_data, read_lammps_data}`: `atom_style sphere` data files
//!    whose numbers are printed in shortest round-trip form, so both engines read the identical
//!    state bit for bit.
//! 4. [`bench_deck`]: the LAMMPS deck of the point from the tool's own `deck::lammps`
//!    generator (its `in.model`: contact law, walls, drive, outputs), with a main input that
//!    reads the data file instead of inserting grains and runs the given number of steps.
//!    [`bench_params`] are the native parameters of the same system: the drive starts at
//!    t = 0 with phase 0 in both, the walls use the full-radius torque lever of LAMMPS's
//!    `fix wall/gran` (`wall_lever_overlap = 0`) and the damping the alpha LAMMPS computes
//!    from the deck's tsuji input.

use super::native;
use crate::config::{self, LoadedWorkflow, Point, Workflow};
use crate::deck::data::{read_lammps_data, write_lammps_data};
use crate::deck::{self, Deck};
use crate::dem::contact::damping::Damping;
use crate::dem::neighbor::Neighbor;
use crate::dem::state::PermuteBuffers;
use crate::dem::team::Team;
use crate::dem::{Params, Simulation, State};
use anyhow::{bail, Context};
use rand::{Rng, SeedableRng};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Grain count of the paper's bed, whose depth the scaled containers keep.
pub const REFERENCE_N: u64 = 2600;

/// Version of the bed recipe, part of the cache key.
const RECIPE: &str = "fcc1.03-jitter0.008-v1";

/// The built-in benchmark configuration: the default workflow with N = 2600, Gamma = 40,
/// f = 200 Hz, E = 2e9 Pa, rho = 7800 kg/m^3, dt = 1e-6 s, no settling, validated.
pub fn builtin_workflow() -> anyhow::Result<LoadedWorkflow> {
    let mut w = Workflow::default();
    w.workflow.name = "bench".into();
    w.run.n_grains = REFERENCE_N;
    w.run.timestep = Some(1e-6);
    w.run.settle_time = 0.0;
    w.drive.frequency = 200.0;
    w.drive.gamma = config::OneOrMany::One(40.0);
    w.system.grains.young_modulus = 2e9;
    w.system.grains.density = 7800.0;
    let text = toml::to_string_pretty(&w).context("serialising the built-in bench config")?;
    Ok(config::parse(Path::new("<built-in bench config>"), text)?)
}

/// The benchmark point for `n` grains running `steps` steps: the base point with the grain
/// count, the container radius R sqrt(n / 2600) (bed depth of the paper's bed), no settling,
/// the run `steps` steps long with one sample at its end, one core; re-validated as a workflow.
pub fn scaled_point(base: &Point, n: u64, steps: u64) -> anyhow::Result<Point> {
    let mut c = base.config.clone();
    let dt = base.derived().timestep;
    c.run.n_grains = n;
    c.system.container.radius =
        base.config.system.container.radius * (n as f64 / REFERENCE_N as f64).sqrt();
    c.run.settle_time = 0.0;
    c.run.timestep = Some(dt);
    c.run.run_time = steps.max(1) as f64 * dt;
    c.run.output_interval = c.run.run_time;
    c.run.dump_interval = None;
    c.run.restart_interval = None;
    c.run.mpi_ranks = 1;
    c.run.initial_bed = None; // the bench makes its own bed, below
    c.drive.gamma = config::OneOrMany::One(base.gamma);
    c.sweep = Default::default();
    let name = format!("bench-N{n}.toml");
    let text = toml::to_string_pretty(&c).context("serialising the bench config")?;
    let w = config::parse(Path::new(&name), text)?;
    let mut pts = w.points()?;
    if pts.len() != 1 {
        bail!("{name}: {} points, expected one", pts.len());
    }
    Ok(pts.remove(0))
}

/// Native parameters of the benchmark system (the same contact law, walls and drive as the
/// LAMMPS deck): drive from t = 0, full-radius wall torque lever, `threads` threads.
/// Tsuji damping (and the restitution form, which the deck also renders as `damping tsuji`)
/// takes the alpha LAMMPS derives from the deck's input, alpha(e_in) (Tsuji's polynomial), so
/// the two engines do not differ by two independent root findings.
pub fn bench_params(point: &Point, threads: usize) -> anyhow::Result<Params> {
    let mut p = native::dem_params(point)?;
    p.drive.start = 0.0;
    p.wall_lever_overlap = 0.0;
    p.threads = threads.max(1);
    if point.config.system.grains.damping != config::Damping::Viscoelastic {
        let e_in = deck::lammps::plan(point)?.damping_coeff;
        p.pair.damping = Damping::tsuji_from_input(e_in);
        p.wall.damping = p.pair.damping;
    }
    Ok(p)
}

/// How a bed is made from the dense start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prep {
    /// Steps under plain gravity (the packing settles onto the floor).
    pub relax_steps: u64,
    /// Drive periods of shaking after relaxing.
    pub shake_periods: f64,
}

/// The bench's beds: 0.1 s settling (at the built-in dt = 1e-6 s) and 40 drive periods
/// (0.2 s at 200 Hz) of shaking, so the timed steps run a bed in its vibrated state, as a study
/// point's after its warm-up. A shorter preparation (5000 steps, 3 periods) left a barely
/// settled lattice: 0.3 % of the listed pairs touching and 14 list builds per 5000 steps at
/// N = 2600, where the validation point's state (LAMMPS's, at t = 27 s) has 2.0 % and 32, and
/// the native engine ran it 1.8x faster than that state (35.7 k against 19.6 k steps/s at
/// dt = 2e-6 s on one core) while LAMMPS ran both alike (4.4 k, 4.1 k): the native/LAMMPS ratio
/// was 8.0 on that bed and is 4.8 on the study's. On the built-in configuration (dt = 1e-6 s,
/// one invocation on one machine) this preparation gives 2.3 % touching and 21 list builds per
/// 5000 steps at N = 2600, and ratios 5.2 (one core) and 3.9 (two cores) where the short one gave
/// 8.8 and 7.5.
impl Default for Prep {
    fn default() -> Self {
        Self {
            relax_steps: 100_000,
            shake_periods: 40.0,
        }
    }
}

/// Cache key of a bed: blake3 of the recipe, the preparation and everything that shapes the
/// bed (grains, container, blade, drive, N, dt, seed), not the run length.
pub fn bed_key(point: &Point, prep: &Prep) -> String {
    let c = &point.config;
    let key = serde_json::json!({
        "recipe": RECIPE,
        "prep": [prep.relax_steps, prep.shake_periods],
        "system": c.system,
        "drive": c.drive,
        "gamma": point.gamma,
        "n": c.run.n_grains,
        "dt": point.derived().timestep,
        "seed": point.seed,
    });
    blake3::hash(key.to_string().as_bytes()).to_hex()[..16].to_string()
}

/// Default cache directory: `$XDG_CACHE_HOME/shaker/bench` or `~/.cache/shaker/bench`.
pub fn default_cache_dir() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("shaker")
        .join("bench")
}

/// The dense start: the lowest N sites of an fcc lattice (nearest-neighbour distance 1.03 d)
/// inside the container (centres at least 0.6 d from the side wall, 0.55 d above the floor,
/// d below the lid), each displaced by a seeded uniform jitter of +-0.008 d per component
/// (neighbours stay >= 1.002 d apart), velocities uniform in +-5 cm/s with net momentum and
/// angular momentum removed.
pub fn dense_start(point: &Point, params: &Params) -> anyhow::Result<State> {
    let g = &point.config.system.grains;
    let c = &params.container;
    let d = g.diameter;
    let n = point.config.run.n_grains as usize;
    let s = 1.03 * d;
    let a = s * std::f64::consts::SQRT_2; // cubic cell of the fcc lattice
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let r_in = c.radius - 0.6 * d;
    let z0 = c.floor_at(c.radius).min(c.floor_top()) + 0.55 * d;
    let m = (r_in / a).ceil() as i64 + 1;
    let mut sites = Vec::new();
    let mut layer = 0i64;
    while sites.len() < n {
        let zc = z0 + layer as f64 * a;
        if zc > c.height - d {
            bail!(
                "point {}: {} grains do not fit below the lid at {} m",
                point.id,
                n,
                c.height
            );
        }
        for i in -m..=m {
            for j in -m..=m {
                for b in &basis {
                    let p = [(i as f64 + b[0]) * a, (j as f64 + b[1]) * a, zc + b[2] * a];
                    let rho = p[0].hypot(p[1]);
                    if rho <= r_in && p[2] >= c.floor_at(rho) + 0.55 * d {
                        sites.push(p);
                    }
                }
            }
        }
        layer += 1;
    }
    // lowest sites first (ties broken by position, so the choice is deterministic)
    sites.sort_by(|p, q| {
        p[2].total_cmp(&q[2])
            .then(p[1].total_cmp(&q[1]))
            .then(p[0].total_cmp(&q[0]))
    });
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(point.seed);
    let mut st = State::default();
    let jit = 0.008 * d;
    for p in &sites[..n] {
        let x = [0, 1, 2].map(|k| p[k] + jit * (2.0 * rng.random::<f64>() - 1.0));
        let v = [0, 1, 2].map(|_| native::INSERT_SPEED * (2.0 * rng.random::<f64>() - 1.0));
        st.push(x, v, [0.0; 3], d / 2.0, g.density);
    }
    st.zero_momentum();
    Ok(st)
}

/// A bench bed for `point`: read from the cache (`cache`/bed-<key>-N<n>.data) or made with
/// [`dense_start`] and `prep` by the native engine (with `threads` threads) and cached.
/// Returns the data file and the state read back from it.
pub fn prepare(
    point: &Point,
    prep: &Prep,
    cache: &Path,
    threads: usize,
) -> anyhow::Result<(PathBuf, State)> {
    let n = point.config.run.n_grains;
    let path = cache.join(format!("bed-{}-N{n}.data", bed_key(point, prep)));
    if !path.is_file() {
        let params = bench_params(point, threads)?;
        let plan = deck::lammps::plan(point)?;
        let start = dense_start(point, &params)?;
        let mut relax = params.clone();
        relax.drive.start = f64::INFINITY;
        let period_steps = (prep.shake_periods * 2.0 * std::f64::consts::PI
            / (params.drive.omega * params.dt))
            .round() as u64;
        // a bar on a terminal (the N = 50 000 bed takes minutes), nothing in logs
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(prep.relax_steps + period_steps);
            b.set_style(
                indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} steps")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b.set_prefix(format!("bench bed N = {n}"));
            b
        });
        let run = |sim: &mut Simulation, steps: u64, what: &str| -> anyhow::Result<()> {
            let mut done = 0;
            while done < steps {
                let k = (steps - done).min(10_000);
                sim.run(k)
                    .map_err(|e| anyhow::anyhow!("{what} the N = {n} bed: {e}"))?;
                done += k;
                if let Some(b) = &bar {
                    b.inc(k);
                }
            }
            Ok(())
        };
        let mut sim = Simulation::new(relax, start, 0.0).map_err(anyhow::Error::msg)?;
        run(&mut sim, prep.relax_steps, "relaxing")?;
        let mut sim =
            Simulation::new(params.clone(), sim.state, 0.0).map_err(anyhow::Error::msg)?;
        run(&mut sim, period_steps, "shaking")?;
        if let Some(b) = bar {
            b.finish_and_clear();
        }
        std::fs::create_dir_all(cache).with_context(|| format!("creating {}", cache.display()))?;
        write_lammps_data(
            &path,
            &sim.state,
            point.config.system.grains.density,
            plan.box_lo,
            plan.box_hi,
        )?;
    }
    let state = read_lammps_data(&path)?;
    if state.len() as u64 != n {
        bail!(
            "{}: {} grains, the bed has {n}",
            path.display(),
            state.len()
        );
    }
    Ok((path, state))
}

/// Re-store the grains in the order the native engine sorts them to at each pair-list
/// rebuild ([`Neighbor::cell_order`] with the list's skin `skin`: slabs of cells across the
/// widest axis; ids, and so the physics, unchanged), so that a bench measures the engine as it
/// runs after its first rebuild. A data file sorted by id keeps the packing's layer order,
/// whose neighbours are far apart in memory for a large bed, and the pair-force blocks of any
/// other order are few and large (at N = 50 000 seven blocks in a Morton order, so that one of
/// two threads held 79 % of the pairs until the first rebuild); LAMMPS sorts its atoms
/// spatially itself.
pub fn spatial_order(s: &mut State, skin: f64) {
    if s.len() < 2 {
        return;
    }
    let mut perm = Vec::new();
    Neighbor::new(skin, s.max_radius()).cell_order(&s.x, &mut perm);
    let one = Team::new(1).expect("a team of one starts no thread");
    s.permute(&one, &perm, &mut PermuteBuffers::default());
}

/// Main input of the bench deck.
pub const BENCH_MAIN: &str = "in.bench";

/// The LAMMPS deck that runs `point` from the data file `data` (a name in the run
/// directory) for `steps` steps: the generator's settings and `in.model` unchanged, with
/// `read_data` in place of the box and grain insertion, and no settling.
pub fn bench_deck(point: &Point, data: &str, steps: u64) -> anyhow::Result<Deck> {
    if point.config.system.blade.enabled {
        bail!("the bench bed has no blade: disable system.blade");
    }
    let d = deck::lammps::render(point, &deck::lammps::Options::default())?;
    let main = &d
        .files
        .iter()
        .find(|f| f.0 == deck::lammps::MAIN)
        .context("the LAMMPS deck has no main input")?
        .1;
    let cut = main
        .find("\nregion      box ")
        .context("the LAMMPS deck's box definition was not found")?;
    let mut s = main[..cut + 1].to_string();
    let _ = writeln!(
        s,
        "# shaker bench: the bed is read from a data file (same state as the native engine)"
    );
    let _ = writeln!(s, "read_data   {data}");
    let _ = writeln!(s, "include     {}", deck::lammps::MODEL);
    let _ = writeln!(s, "run         {steps}");
    let mut files = vec![(BENCH_MAIN.to_string(), s)];
    files.extend(d.files.into_iter().filter(|f| f.0 == deck::lammps::MODEL));
    Ok(Deck { files })
}

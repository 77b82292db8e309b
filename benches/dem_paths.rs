//! What a fast path of the native DEM is worth, measured in one process: two simulations of
//! the bench's bed (`shaker bench dem`'s, N grains on `threads` threads), one with the
//! default paths and one with a checking path switched on, run in alternating chunks of
//! steps, so that both see the same machine (whose speed here drifts by tens of per cent over
//! minutes, more than the effects measured). Both stay on the same trajectory bit for bit
//! (checked at the end), so they time the same work.
//!
//! ```text
//! cargo bench --bench dem_paths                         # full drift, N = 2600, one thread
//! cargo bench --bench dem_paths -- full-drift 50000 1
//! cargo bench --bench dem_paths -- scalar-law 2600 2 60  # 60 rounds (default 30)
//! ```
//!
//! Paths: `full-drift` ([`Simulation::set_full_drift`]), `scalar-law`, `scalar-filter`,
//! `full-scan`, `every-face`, `four-lanes`. Prints the steps/s of each and their ratio
//! per round and the median ratio.

use shaker::dem::Simulation;
use shaker::engine::bed;
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let path = args
        .first()
        .map_or("full-drift", |s| s.as_str())
        .to_string();
    let n: u64 = args.get(1).map_or(Ok(2600), |s| s.parse())?;
    let threads: usize = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let rounds: usize = args.get(3).map_or(Ok(30), |s| s.parse())?;
    let base = bed::builtin_workflow()?.points()?.remove(0);
    let steps = (20_000.0 * bed::REFERENCE_N as f64 / n as f64)
        .round()
        .max(20.0) as u64;
    let point = bed::scaled_point(&base, n, steps)?;
    let (_, mut state) = bed::prepare(&point, &bed::Prep::default(), &bed::default_cache_dir(), 1)?;
    let p = bed::bench_params(&point, threads)?;
    bed::spatial_order(&mut state, p.skin);
    let mut sims = [
        Simulation::new(p.clone(), state.clone(), 0.0).map_err(anyhow::Error::msg)?,
        Simulation::new(p, state, 0.0).map_err(anyhow::Error::msg)?,
    ];
    match path.as_str() {
        "full-drift" => sims[1].set_full_drift(true),
        "four-lanes" => sims[1].set_four_lanes(true),
        "scalar-law" => sims[1].set_scalar_contact_law(true),
        "scalar-filter" => sims[1].set_scalar_pair_filter(true),
        "full-scan" => sims[1].set_full_pair_scan(true),
        "every-face" => sims[1].set_every_face(true),
        other => anyhow::bail!("unknown path {other}"),
    }
    let chunk = (steps / 10).max(1);
    for s in &mut sims {
        s.run(chunk).map_err(anyhow::Error::msg)?;
    }
    println!("N = {n}, {threads} thread(s), {path} against the default, chunks of {chunk} steps");
    let mut ratios = Vec::new();
    for round in 0..rounds {
        let mut rate = [0.0; 2];
        // alternate which goes first
        for k in [round % 2, 1 - round % 2] {
            let t = Instant::now();
            sims[k].run(chunk).map_err(anyhow::Error::msg)?;
            rate[k] = chunk as f64 / t.elapsed().as_secs_f64();
        }
        ratios.push(rate[0] / rate[1]);
        println!(
            "round {round:>2}: default {:.0} steps/s, {path} {:.0}, default / {path} {:.3}",
            rate[0],
            rate[1],
            rate[0] / rate[1]
        );
    }
    let (a, b) = (&sims[0].state, &sims[1].state);
    let bits = |s: &shaker::dem::State| -> Vec<u64> {
        [&s.x, &s.v, &s.omega, &s.f, &s.torque]
            .iter()
            .flat_map(|a| a.iter().flatten().map(|x| x.to_bits()))
            .collect()
    };
    anyhow::ensure!(bits(a) == bits(b), "the two paths left the trajectory");
    ratios.sort_by(|a, b| a.total_cmp(b));
    println!(
        "median default / {path}: {:.3} (range {:.3} .. {:.3}); same bits",
        ratios[ratios.len() / 2],
        ratios[0],
        ratios[ratios.len() - 1]
    );
    Ok(())
}

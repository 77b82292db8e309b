//! Wall-clock time per stage of the step (after rapier's `counters` and LAMMPS's end-of-run
//! breakdown): shows where the time goes without a profiler.

use std::time::{Duration, Instant};

#[derive(Debug, Clone, Default)]
pub struct Counters {
    pub steps: u64,
    /// The first step's initial half kick and drift (later ones are part of `grains`).
    pub integrate: Duration,
    pub neighbor: Duration,
    pub pairs: Duration,
    /// Per grain: walls, blade, gravity, the final half kick and the next step's initial
    /// half kick, drift and skin check.
    pub grains: Duration,
    pub guards: Duration,
    /// Listed pairs and touching pairs, summed over the force passes.
    pub listed_pairs: u64,
    /// Pairs of the inner list (those the pair pass tests between its builds), summed over
    /// the force passes.
    pub inner_pairs: u64,
    pub contacts: u64,
    /// Grains tested against walls (those near one), summed over the force passes.
    pub near_walls: u64,
    /// Per team member: its time inside the jobs of the neighbor (list builds), pair (with
    /// the wall masks) and per-grain stages of the step loop (waits inside a job included).
    /// Against the stage's wall time, the largest shows the fork-join and serial cost and
    /// their spread the imbalance.
    pub neighbor_busy: Vec<Duration>,
    pub pairs_busy: Vec<Duration>,
    pub grains_busy: Vec<Duration>,
}

impl Counters {
    /// Add the time since `*t` to `slot` and reset `*t`.
    #[inline(always)]
    pub fn lap(slot: &mut Duration, t: &mut Instant) {
        let now = Instant::now();
        *slot += now - *t;
        *t = now;
    }

    pub fn total(&self) -> Duration {
        self.integrate + self.neighbor + self.pairs + self.grains + self.guards
    }

    /// A LAMMPS-like table: stage, seconds, percent.
    pub fn report(&self) -> String {
        let tot = self.total().as_secs_f64().max(1e-300);
        let mut s = format!("{} steps, {:.3} s\n", self.steps, tot);
        if self.listed_pairs > 0 {
            s += &format!(
                "  {:.1} % of {} listed pairs touching\n",
                100.0 * self.contacts as f64 / self.listed_pairs as f64,
                self.listed_pairs / self.steps.max(1)
            );
            s += &format!(
                "  {} pairs in the inner list per step\n",
                self.inner_pairs / self.steps.max(1)
            );
            s += &format!(
                "  {} grains tested against walls per step\n",
                self.near_walls / self.steps.max(1)
            );
        }
        for (name, d, busy) in [
            ("integrate", self.integrate, &[][..]),
            ("neighbor", self.neighbor, &self.neighbor_busy[..]),
            ("pairs", self.pairs, &self.pairs_busy[..]),
            ("grains", self.grains, &self.grains_busy[..]),
            ("guards", self.guards, &[][..]),
        ] {
            s += &format!(
                "  {name:<13} {:>9.3} s {:>6.1} %",
                d.as_secs_f64(),
                100.0 * d.as_secs_f64() / tot
            );
            if busy.len() > 1 {
                let list: Vec<String> = busy
                    .iter()
                    .map(|b| format!("{:.3}", b.as_secs_f64()))
                    .collect();
                s += &format!("   (members busy {} s)", list.join(", "));
            }
            s += "\n";
        }
        s
    }
}

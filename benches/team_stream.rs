//! Does a second member of the DEM's team pay on a pure streaming stage? The per-grain drift
//! loop of the step (`dem::drift::run`: gravity, the two half kicks, the drift in place, the
//! skin tests) on N grains of synthetic data, timed three ways in one process:
//!
//! 1. one thread over all N grains;
//! 2. a [`Team`] of two, each member streaming its half of the same arrays, one fork-join per
//!    pass (as the step does);
//! 3. two threads with their own N/2 grains each and no synchronisation (the bound for 2).
//!
//! ```text
//! cargo bench --bench team_stream              # N = 2600
//! cargo bench --bench team_stream -- 500 50000 # other sizes
//! ```
//!
//! Prints ns per grain and the speed-ups of 2 and 3 over 1, then the cost of one fork-join of
//! the team of two (an empty job, and [`Team::reduce`] with a result per member). When 2 is
//! close to 3 the team's hand-over and the split of the arrays cost nothing, and a step whose
//! two threads gain less (`shaker bench dem`, its members' busy times) loses it elsewhere: in
//! serial stages, in the imbalance of its members, or in the work itself.

use shaker::dem::drift;
use shaker::dem::team::{Disjoint, Team};
use shaker::dem::vec3::V3;
use std::time::Instant;

/// Synthetic grain data: `k` = 0..4 for x, v, w, F, T, 5 for the reference positions.
fn array(n: usize, k: usize) -> Vec<V3> {
    (0..n).map(|i| [1e-3 * (i + k) as f64; 3]).collect()
}

/// The arrays the loop reads only, for `n` grains.
struct Grains {
    coef: Vec<[f64; 2]>,
    mass: Vec<f64>,
    x_ref: Vec<V3>,
}

impl Grains {
    fn new(n: usize) -> Self {
        Self {
            coef: vec![[1e-3, 1e-2]; n],
            mass: vec![2.6e-4; n],
            x_ref: array(n, 0),
        }
    }

    /// One pass of the drift loop over grains `lo..hi` of the state `st` (x, v, w, F, T of
    /// those grains, advanced in place).
    fn pass(&self, lo: usize, hi: usize, st: [&mut [V3]; 5]) {
        let c = drift::Consts {
            g_eff: -9.81,
            kick: true,
            dt: 2e-6,
            skin_limit: 1e9,
            inner_limit: 1e9,
            outer_implied: false,
            eight_lanes: true,
        };
        let [x, v, w, f, t] = st;
        // every grain loaded (the loop's whole traffic)
        let mut loaded = vec![1; hi - lo];
        let a = drift::Arrays {
            x,
            v,
            w,
            f,
            t,
            loaded: &mut loaded,
            factors: drift::Factors::Each {
                coef: &self.coef[lo..hi],
                mass: &self.mass[lo..hi],
            },
            x_ref: &self.x_ref[lo..hi],
            x_in: &self.x_ref[lo..hi],
        };
        std::hint::black_box(drift::run::<true>(c, a));
    }
}

/// The five state arrays of `n` grains.
fn outputs(n: usize) -> [Vec<V3>; 5] {
    std::array::from_fn(|k| array(n, k))
}

/// The whole of each array.
fn whole(o: &mut [Vec<V3>; 5]) -> [&mut [V3]; 5] {
    o.each_mut().map(|v| &mut v[..])
}

/// ns per grain of `passes` calls of `f` over `grains` grains each (after 1000 warm calls).
fn timed(passes: usize, grains: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..1000 {
        f();
    }
    let t = Instant::now();
    for _ in 0..passes {
        f();
    }
    t.elapsed().as_nanos() as f64 / (passes * grains) as f64
}

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() { vec![2600] } else { sizes };
    println!("drift stream, ns per grain (lower is better); speed-up over one thread");
    println!(
        "{:>7} {:>10} {:>16} {:>18}",
        "N", "1 thread", "team of 2", "2 own halves"
    );
    for n in sizes {
        let passes = (5e8 / n as f64) as usize;
        let h = n / 2;
        let g = Grains::new(n);
        let mut out = outputs(n);
        let one = timed(passes, n, || g.pass(0, n, whole(&mut out)));
        let team = Team::new(2).expect("team");
        let parts = out.each_mut().map(|v| Disjoint::new(v));
        let job = |m: usize| {
            let (lo, hi) = if m == 0 { (0, h) } else { (h, n) };
            // SAFETY: the members take the disjoint ranges 0..h and h..n of each array.
            g.pass(lo, hi, parts.each_ref().map(|p| unsafe { p.range(lo, hi) }));
        };
        let two = timed(passes, n, || team.run(&job));
        drop(team);
        let own: Vec<f64> = std::thread::scope(|s| {
            let runs: Vec<_> = (0..2)
                .map(|_| {
                    s.spawn(move || {
                        let (g, mut out) = (Grains::new(h), outputs(h));
                        timed(passes, h, || g.pass(0, h, whole(&mut out)))
                    })
                })
                .collect();
            runs.into_iter().map(|r| r.join().expect("run")).collect()
        });
        // two threads on N/2 each: the wall time per grain of N is half the slower one's
        let bound = 0.5 * own[0].max(own[1]);
        println!(
            "{n:>7} {one:>10.3} {two:>9.3} ({:.2}x) {bound:>11.3} ({:.2}x)",
            one / two,
            one / bound
        );
    }
    // the hand-over alone: a fork-join of an empty job, and one that returns a result per
    // member (`Team::reduce`, which each stage of the step is)
    let team = Team::new(2).expect("team");
    let rounds = 200_000;
    let per = |f: &dyn Fn()| {
        let t = Instant::now();
        for _ in 0..rounds {
            f();
        }
        t.elapsed().as_nanos() as f64 / rounds as f64
    };
    let run = per(&|| team.run(&|_| {}));
    let reduce = per(&|| {
        std::hint::black_box(team.reduce(&|m| m, |a, b| a + b));
    });
    println!(
        "team of 2, one fork-join: empty job {run:.0} ns, with a result per member {reduce:.0} ns"
    );
}

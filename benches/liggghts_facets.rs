//! LIGGGHTS 3.8.0 throughput against the wall mesh resolution (deck::stl): the same 150-grain
//! point (15 mm cylinder, raised cone, Gamma = 40, 200 Hz, dt = 1e-6) run with 16, 32, 64 and
//! 128 segments per circle; prints the facet count, the radial sag R (1 - cos(pi/n)) and the
//! shaking run's steps per second from LIGGGHTS's `Loop time`, with the ratio to 16 segments.
//! Run: cargo bench --bench liggghts_facets (needs `liggghts`; SHAKER_LIGGGHTS overrides).

use shaker::deck::liggghts::{meshes, Options};
use shaker::deck::stl::radial_sag;
use shaker::engine::{liggghts::Liggghts, Engine, RunOptions};

#[path = "../tests/fixture/mod.rs"]
mod fixture;

/// The small system of the tests on LIGGGHTS, settled 0.03 s and shaken 0.01 s.
const WF: &str = concat!(
    fixture::small_system!("liggghts", "[system.grains]\ndamping = \"restitution\"\n"),
    "settle_time = 0.03\nrun_time = 0.01\noutput_interval = 2e-4\n"
);

fn main() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (w, points) = fixture::workflow(dir.path(), WF);
    let point = points[0].clone();
    let mut base = None;
    println!("segments  facets  sag [um]  shaking steps/s  ratio to 16");
    for n in [16u32, 32, 64, 128] {
        let facets: usize = meshes(&point, n)
            .expect("meshes")
            .iter()
            .map(|m| m.1.facets.len())
            .sum();
        let mut e = Liggghts::new(&w.workflow.engines);
        e.deck = Options {
            segments: n,
            text_dump: false,
            initial_state: None,
        };
        let run_dir = dir.path().join(format!("n{n}"));
        e.run(&w, &point, &run_dir, &RunOptions::default())
            .expect("liggghts run");
        let log = std::fs::read_to_string(run_dir.join("log.liggghts")).expect("log");
        // the last `Loop time of T on P procs for N steps` is the shaking run
        let (t, steps) = log
            .lines()
            .filter_map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                (l.starts_with("Loop time of") && w.len() > 8)
                    .then(|| (w[3].parse::<f64>().ok(), w[8].parse::<f64>().ok()))
            })
            .next_back()
            .and_then(|(a, b)| Some((a?, b?)))
            .expect("no Loop time line");
        let rate = steps / t;
        let b = *base.get_or_insert(rate);
        println!(
            "{n:8}  {facets:6}  {:8.2}  {rate:15.0}  {:11.2}",
            radial_sag(0.015, n) * 1e6,
            rate / b
        );
    }
}

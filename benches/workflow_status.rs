//! `shaker status` on a synthetic 1000-point workspace (issue: under 1 s).
//! Run: cargo bench --bench workflow_status

use shaker::workflow::{self, MakeOptions, Workspace};
use std::time::Instant;

fn main() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gammas: Vec<String> = (0..1000)
        .map(|i| format!("{:.2}", 10.0 + i as f64 * 0.05))
        .collect();
    let wf = dir.path().join("wf.toml");
    std::fs::write(
        &wf,
        format!(
            "[workflow]\nname = \"bench\"\nworkspace = \"ws\"\n[drive]\ngamma = [{}]\n[run]\nn_grains = 100\n",
            gammas.join(", ")
        ),
    )
    .expect("write workflow");
    let mut ws = Workspace::open(&wf).expect("workflow");
    let t = Instant::now();
    workflow::make(
        &mut ws,
        &MakeOptions {
            targets: vec!["deck".into()],
            jobs: 2,
            ..Default::default()
        },
    )
    .expect("decks");
    println!(
        "made 1000 deck targets in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        let mut ws = Workspace::open(&wf).expect("workflow");
        let table = workflow::status_table(&mut ws);
        best = best.min(t.elapsed().as_secs_f64());
        assert_eq!(table.lines().count(), 1002);
    }
    println!("shaker status, 1000 points x 4 stages + report: {best:.3} s (best of 5, load included; target < 1 s)");
}

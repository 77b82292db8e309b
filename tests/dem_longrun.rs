//! Long native runs keep constant memory: the samples are appended to the series file as they
//! come, so a run 8x longer holds no more samples in memory and its peak resident memory
//! (VmHWM) does not grow; the long run's file starts with exactly the short run's samples.
//! (The only test of this binary, so no other test shares the process's memory.)

use shaker::engine::native;
use shaker::engine::RunOptions;
use shaker::store::{read_series, Provenance};

fn vm_hwm_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .expect("status")
        .lines()
        .find(|l| l.starts_with("VmHWM"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        .expect("VmHWM")
}

#[path = "fixture/mod.rs"]
mod fixture;

/// The small system (tests/fixture) with 12 grains, one sample per step for `run_time`.
fn workflow(dir: &std::path::Path, run_time: f64) -> shaker::config::Point {
    let text = fixture::small_system!("native")
        .replace("n_grains = 150", "n_grains = 12")
        .replace("seed = 7", "seed = 3")
        + &format!("settle_time = 0.001\nrun_time = {run_time}\noutput_interval = 1e-6\n");
    let sub = dir.join(format!("wf{run_time}"));
    std::fs::create_dir_all(&sub).expect("dir");
    fixture::workflow(&sub, &text).1.remove(0)
}

#[test]
fn memory_does_not_grow_with_run_length() {
    let dir = tempfile::tempdir().expect("tmp");
    let prov = Provenance::now().with_engine("native", "test");
    let opts = RunOptions::default();
    // one sample per step: 40 000 and 320 000 samples of 3 series (0.96 and 7.7 MB as f64)
    let short = workflow(dir.path(), 0.04);
    let a = native::run_point(&short, &dir.path().join("a"), &opts, "t", &prov).expect("short");
    let hwm_short = vm_hwm_kb();
    let long = workflow(dir.path(), 0.32);
    let b = native::run_point(&long, &dir.path().join("b"), &opts, "t", &prov).expect("long");
    let hwm_long = vm_hwm_kb();
    assert_eq!(a.samples, 40_000);
    assert_eq!(b.samples, 320_000);
    assert!(a.max_buffered <= native::FLUSH_SAMPLES);
    assert!(b.max_buffered <= native::FLUSH_SAMPLES);
    let sa = read_series(a.series_file.as_ref().expect("a"), "omega_i").expect("a omega_i");
    let sb = read_series(b.series_file.as_ref().expect("b"), "omega_i").expect("b omega_i");
    assert_eq!(sb.values.len(), 320_000);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&sa.values), bits(&sb.values[..40_000]));
    drop((sa, sb));
    // kept in memory, the extra 280 000 samples x 3 series would add 6.7 MB
    let growth = hwm_long.saturating_sub(hwm_short);
    eprintln!("VmHWM short {hwm_short} kB, long {hwm_long} kB");
    assert!(growth < 1500, "peak memory grew by {growth} kB");
}

//! A killed run resumes from its newest restart file: the merged series has every sample, the
//! samples before the restart are the uninterrupted run's and the next one continues it.

mod lammps_util;

use shaker::store::read_series;

#[test]
fn resumed_run_continues_the_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!(
        "{}settle_time = 0.01\nrun_time = 0.01\noutput_interval = 2e-4\nrestart_interval = 5e-3\n",
        lammps_util::BASE
    );
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    let full = tmp.path().join("full");
    let out = lammps_util::run(&w, &points[0], &full, false).unwrap_or_else(|e| panic!("{e:#}"));
    let reference = read_series(&out.series_file, "omega_i").unwrap();

    // a run killed at step 17000: restarts up to 15000 exist, the series file stops at 17000
    let killed = tmp.path().join("killed");
    std::fs::create_dir_all(&killed).unwrap();
    let cut: String = std::fs::read_to_string(full.join("series.0.dat"))
        .unwrap()
        .lines()
        .filter(|l| {
            l.starts_with('#')
                || l.split_whitespace()
                    .next()
                    .and_then(|s| s.parse::<u64>().ok())
                    .is_some_and(|s| s <= 17000)
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(killed.join("series.0.dat"), cut).unwrap();
    for step in [5000, 10000, 15000] {
        std::fs::copy(
            full.join(format!("restart.{step}")),
            killed.join(format!("restart.{step}")),
        )
        .unwrap();
    }
    let out = lammps_util::run(&w, &points[0], &killed, true).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(killed.join("in.resume").exists() && killed.join("series.1.dat").exists());
    let resumed = read_series(&out.series_file, "omega_i").unwrap();
    assert_eq!(resumed.values.len(), reference.values.len());
    assert_eq!(resumed.meta.t0, reference.meta.t0);
    // samples up to the restart (step 15000, t = 0.015 s) are the uninterrupted run's
    let dt = reference.meta.dt;
    let at_restart = ((0.015 - reference.meta.t0) / dt).round() as usize;
    assert_eq!(
        resumed.values[..=at_restart],
        reference.values[..=at_restart]
    );
    // the next sample continues it closely. LAMMPS's continuation is not bit-exact with
    // velocity-dependent contact forces: after read_restart, `run` recomputes the forces of the
    // restart step with the full-step velocities where the uninterrupted run used the half-step
    // ones (checked by hand: with no damping and no friction the resumed run matches to every
    // printed digit). Measured: 3e-4 relative after 100 steps, amplified later by the dynamics.
    let (a, b) = (
        resumed.values[at_restart + 1],
        reference.values[at_restart + 1],
    );
    eprintln!("resume: first sample after the restart {a:e} vs {b:e}");
    assert!((a - b).abs() <= 2e-3 * b.abs(), "{a} vs {b}");
}

//! Two MPI ranks (`mpirun -np 2`, `--allow-run-as-root` when root, `processors * * 1`): the run
//! completes and the on-the-fly Omega, reduced over the ranks, equals the dump's.

mod lammps_util;

use shaker::dump;
use shaker::series::omega_paper;
use shaker::store::read_series;

#[test]
fn two_ranks_run_and_agree_with_the_dump() {
    let tmp = tempfile::tempdir().unwrap();
    let text = lammps_util::BASE.replace("seed = 7", "seed = 7\nmpi_ranks = 2");
    let text = format!("{text}settle_time = 0.02\nrun_time = 0.004\noutput_interval = 2e-4\ndump_interval = 2e-4\n");
    let (w, points) = lammps_util::workflow(tmp.path(), &text);
    let dir = tmp.path().join("p");
    let out = lammps_util::run(&w, &points[0], &dir, false).unwrap_or_else(|e| panic!("{e:#}"));
    let log = std::fs::read_to_string(dir.join("log.0.lammps")).unwrap();
    assert!(
        log.contains("2 by 1 by 1 MPI processor grid")
            || log.contains("1 by 2 by 1 MPI processor grid"),
        "not 2 ranks split in x-y"
    );
    let om = read_series(&out.series_file, "omega").unwrap();
    assert_eq!(om.values.len(), 20);
    let snaps = dump::read_file(&dir.join("dump.0.bin"), None)
        .into_result()
        .unwrap();
    for s in snaps.iter().filter(|s| s.timestep > 20_000) {
        let k = ((s.timestep - 20_000) / 200 - 1) as usize;
        let v = omega_paper(
            &s.column("x").unwrap(),
            &s.column("y").unwrap(),
            &s.column("vx").unwrap(),
            &s.column("vy").unwrap(),
        );
        assert!(
            (v - om.values[k]).abs() <= 1e-9 * om.values[k].abs(),
            "step {}",
            s.timestep
        );
    }
}

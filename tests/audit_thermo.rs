//! Thermo block parsing (LAMMPS and LIGGGHTS headers, warnings between rows, several runs).

use shaker::audit::thermo::parse_blocks;

const LOG: &str = "LAMMPS (29 Sep 2021)
Step c_L[1] v_r12
       0   1.5   0.004
WARNING: something
     100   1.25   0.0039
Loop time of 0.1 on 1 procs for 100 steps
Step L[1] r12 
       0   2   3 
      10   4   5 
Loop time of 0.1 on 1 procs
";

#[test]
fn blocks_rows_and_columns() {
    let b = parse_blocks(LOG);
    assert_eq!(b.len(), 2);
    assert_eq!(
        b[0].rows,
        vec![vec![0.0, 1.5, 0.004], vec![100.0, 1.25, 0.0039]]
    );
    assert_eq!(b[0].series("c_L[1]").unwrap(), vec![1.5, 1.25]);
    // LIGGGHTS drops the c_/v_ prefix in its header
    assert_eq!(b[1].series("c_L[1]").unwrap(), vec![2.0, 4.0]);
    assert_eq!(b[1].series("v_r12").unwrap(), vec![3.0, 5.0]);
    assert!(b[1].series("v_nope").is_err());
    assert_eq!(b[1].tail_mean("v_r12", 0.5).unwrap(), 5.0);
    assert_eq!(b[0].tail_mean("c_L[1]", 0.0).unwrap(), 1.375);
}

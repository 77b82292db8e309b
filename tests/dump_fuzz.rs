//! The dump readers never panic, keep every complete snapshot of a truncated file and name the
//! byte offset and snapshot where they stopped: exhaustive truncations and random corruption of
//! text, gzip and binary (new and old header) dumps, and random bytes.

use rand::{Rng, SeedableRng};
use shaker::dump::{read_ave_time, read_bytes, read_log, DumpError, Snapshot, Snapshots};

const COLS: [&str; 5] = ["id", "type", "x", "vx", "vy"];

fn values(snap: usize, n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|i| {
            [
                (i + 1) as f64,
                1.0,
                0.1 * i as f64 + snap as f64 * 1e-3,
                -0.25 * i as f64,
                1.5e-7 * (i + snap) as f64,
            ]
        })
        .collect()
}

/// A text dump of `ns` snapshots of `n` atoms and the end offset of each snapshot.
fn text_dump(ns: usize, n: usize) -> (Vec<u8>, Vec<usize>) {
    let mut out = String::new();
    let mut ends = vec![];
    for s in 0..ns {
        out.push_str(&format!("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n0 2\nITEM: ATOMS {}\n", 100 * s, COLS.join(" ")));
        for row in values(s, n).chunks(5) {
            let line: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
            out.push_str(&line.join(" "));
            out.push_str(" \n"); // LIGGGHTS's trailing space
        }
        ends.push(out.len());
    }
    (out.into_bytes(), ends)
}

/// A binary dump (new header with magic and columns when `new`, else the old header).
fn binary_dump(ns: usize, n: usize, new: bool) -> (Vec<u8>, Vec<usize>) {
    let mut b = vec![];
    let mut ends = vec![];
    for s in 0..ns {
        if new {
            b.extend((-10i64).to_ne_bytes());
            b.extend(b"DUMPCUSTOM");
            b.extend(1i32.to_ne_bytes());
            b.extend(2i32.to_ne_bytes());
        }
        b.extend((100 * s as i64).to_ne_bytes());
        b.extend((n as i64).to_ne_bytes());
        b.extend(0i32.to_ne_bytes());
        for _ in 0..6 {
            b.extend(1i32.to_ne_bytes());
        }
        for v in [-1.0f64, 1.0, -1.0, 1.0, 0.0, 2.0] {
            b.extend(v.to_ne_bytes());
        }
        b.extend(5i32.to_ne_bytes());
        if new {
            b.extend(0i32.to_ne_bytes());
            b.push(0);
            let cols = COLS.join(" ");
            b.extend((cols.len() as i32).to_ne_bytes());
            b.extend(cols.as_bytes());
        }
        // two chunks, as two MPI ranks write them
        let v = values(s, n);
        let half = (n / 2) * 5;
        b.extend(2i32.to_ne_bytes());
        for part in [&v[..half], &v[half..]] {
            b.extend((part.len() as i32).to_ne_bytes());
            for x in part {
                b.extend(x.to_ne_bytes());
            }
        }
        ends.push(b.len());
    }
    (b, ends)
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn cols() -> Vec<String> {
    COLS.iter().map(|s| s.to_string()).collect()
}

/// Everything a stream reader yields over `bytes` read `chunk` bytes at a time.
fn stream(
    bytes: &[u8],
    columns: Option<&[String]>,
    chunk: usize,
) -> (Vec<Snapshot>, Option<DumpError>) {
    let mut snaps = vec![];
    let mut err = None;
    for r in Snapshots::new(bytes, columns.map(|c| c.to_vec()), chunk) {
        match r {
            Ok(s) => snaps.push(s),
            Err(e) => err = Some(e),
        }
    }
    (snaps, err)
}

fn check_truncations(bytes: &[u8], ends: &[usize], columns: Option<&[String]>) {
    let full = read_bytes(bytes, columns);
    assert!(full.error.is_none(), "{:?}", full.error);
    assert_eq!(full.snapshots.len(), ends.len());
    for (k, s) in full.snapshots.iter().enumerate() {
        assert_eq!(s.timestep, 100 * k as u64);
        assert_eq!(s.columns, cols());
        assert_eq!(s.data, values(k, s.natoms()), "snapshot {k}");
    }
    for len in 0..bytes.len() {
        let p = read_bytes(&bytes[..len], columns);
        let complete = ends.iter().filter(|&&e| e <= len).count();
        assert_eq!(p.snapshots.len(), complete, "cut at {len}");
        assert_eq!(p.snapshots[..], full.snapshots[..complete], "cut at {len}");
        // the stream reader gives the same snapshots and the same error, whatever its chunk
        for chunk in [1, 7, 4096] {
            let (snaps, err) = stream(&bytes[..len], columns, chunk);
            assert_eq!(snaps, p.snapshots, "stream, cut at {len}, chunk {chunk}");
            assert_eq!(err, p.error, "stream, cut at {len}, chunk {chunk}");
        }
        let at_boundary = len == 0 || ends.contains(&len);
        match &p.error {
            None => assert!(
                at_boundary,
                "cut at {len} inside snapshot {complete} not reported"
            ),
            Some(e) => {
                assert!(!at_boundary, "cut at {len} on a boundary reported: {e}");
                assert_eq!(e.snapshot, complete);
                assert!(
                    e.offset as usize <= len,
                    "offset {} past the cut {len}",
                    e.offset
                );
                assert!(e.to_string().contains(&format!("byte {}", e.offset)));
            }
        }
    }
}

#[test]
fn text_dump_truncated_anywhere_keeps_the_complete_snapshots() {
    let (b, ends) = text_dump(3, 4);
    check_truncations(&b, &ends, None);
}

#[test]
fn binary_dumps_truncated_anywhere_keep_the_complete_snapshots() {
    let (b, ends) = binary_dump(3, 4, true);
    check_truncations(&b, &ends, None);
    let (b, ends) = binary_dump(3, 4, false);
    let c = cols();
    check_truncations(&b, &ends, Some(&c));
    // without names the old header gives c1..c5
    let p = read_bytes(&b, None);
    assert_eq!(p.snapshots[0].columns, ["c1", "c2", "c3", "c4", "c5"]);
}

#[test]
fn gzip_text_dump_truncated_keeps_a_prefix() {
    let (b, _) = text_dump(20, 50);
    let full = read_bytes(&b, None).snapshots;
    let z = gz(&b);
    assert_eq!(read_bytes(&z, None).snapshots, full);
    for len in (0..z.len()).step_by(7) {
        let p = read_bytes(&z[..len], None);
        assert!(
            p.error.is_some() || len == 0,
            "cut gzip at {len} not reported"
        );
        assert_eq!(p.snapshots[..], full[..p.snapshots.len()]);
        let dec = flate2::read::MultiGzDecoder::new(&z[..len]);
        let snaps: Vec<Snapshot> = Snapshots::new(dec, None, 100)
            .map_while(|r| r.ok())
            .collect();
        assert_eq!(snaps, p.snapshots, "gzip stream cut at {len}");
    }
}

#[test]
fn random_corruption_and_random_bytes_never_panic() {
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(5);
    let inputs = [
        text_dump(3, 6).0,
        binary_dump(3, 6, true).0,
        binary_dump(3, 6, false).0,
        gz(&text_dump(3, 6).0),
    ];
    for (k, base) in inputs.iter().enumerate() {
        for _ in 0..3000 {
            let mut b = base.clone();
            for _ in 0..rng.random_range(1..6) {
                let i = rng.random_range(0..b.len());
                b[i] = rng.random();
            }
            let len = rng.random_range(0..=b.len());
            let p = read_bytes(&b[..len], None);
            // (offsets in gzip input count decompressed bytes)
            if let (Some(e), true) = (&p.error, k < 3) {
                assert!(e.offset as usize <= len);
            }
            let _ = read_log(&b[..len]);
            let _ = read_ave_time(&b[..len]);
        }
    }
    for _ in 0..3000 {
        let n = rng.random_range(0..400);
        let mut b: Vec<u8> = (0..n).map(|_| rng.random()).collect();
        if rng.random_bool(0.3) {
            b.splice(0..0, b"ITEM: TIMESTEP\n".iter().copied());
        }
        if rng.random_bool(0.3) {
            b.splice(
                0..0,
                (-10i64).to_ne_bytes().into_iter().chain(*b"DUMPCUSTOM"),
            );
        }
        let _ = read_bytes(&b, None);
        let _ = read_log(&b);
        let _ = read_ave_time(&b);
    }
}

#[test]
fn huge_announced_sizes_are_errors_not_allocations() {
    let (mut b, _) = binary_dump(1, 4, true);
    // natoms field of the new header: after 8 + 10 + 4 + 4 + 8 bytes
    b[34..42].copy_from_slice(&(i64::MAX / 16).to_ne_bytes());
    let p = read_bytes(&b, None);
    assert!(p.snapshots.is_empty());
    assert!(p.error.unwrap().message.contains("file ends"));
    let t = b"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n99999999999999\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS x\n1\n";
    let p = read_bytes(t, None);
    assert!(p.snapshots.is_empty() && p.error.is_some());
}

// ---- every subcommand's parser and every reader (issue 16, class 2) ---------------------------

/// Cases of the property test: `SHAKER_FUZZ_CASES` (the longer mode on demand), else `default`
/// (what `make test` runs, well within a minute).
fn fuzz_cases(default: usize) -> usize {
    std::env::var("SHAKER_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// `base` with 1 to 8 random bytes replaced, sometimes cut short, sometimes with a random
/// line repeated (a mutation keeps most of the structure, so it reaches deep into parsers).
fn mutate(rng: &mut impl Rng, base: &[u8]) -> Vec<u8> {
    let mut b = base.to_vec();
    if b.is_empty() {
        return b;
    }
    for _ in 0..rng.random_range(1..=8) {
        let i = rng.random_range(0..b.len());
        b[i] = match rng.random_range(0..4) {
            0 => rng.random(),
            1 => {
                let set = b"=[]\"'.-e0123456789\n ,:#";
                set[rng.random_range(0..set.len())]
            }
            2 => b'\n',
            _ => b' ',
        };
    }
    if rng.random_bool(0.2) {
        b.truncate(rng.random_range(0..b.len()));
    }
    b
}

/// Subcommands run in-process by the property test: every reader and writer of files, but not
/// those that simulate, build or benchmark (`make` only as `-n`, `run`, `bench`, `engine`,
/// `report` are parsed only).
fn safe_to_run(args: &[String]) -> bool {
    match args.get(1).map(String::as_str) {
        Some(
            "config" | "inspect" | "status" | "clean" | "deck" | "series" | "spectra" | "simulate"
            | "fit",
        ) => true,
        Some("make") => args.iter().any(|a| a == "-n"),
        _ => false,
    }
}

#[test]
fn every_parser_and_reader_refuses_bad_input_without_panicking() {
    use shaker::cli::Cli;
    use std::panic::{catch_unwind, AssertUnwindSafe};
    let n = fuzz_cases(400);
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(16);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ci = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/workflows/ci.toml"))
        .unwrap()
        .replace("../runs/ci", "ws");
    // one valid file of each kind, mutated anew every case
    let h5 = d.join("valid.h5");
    {
        let f = hdf5::File::create(&h5).unwrap();
        let meta = shaker::store::SeriesMeta {
            dt: 1e-3,
            ..Default::default()
        };
        let v: Vec<f64> = (0..2048).map(|i| (i as f64 * 0.05).sin()).collect();
        shaker::store::write_series(&f, "omega", &v, &meta).unwrap();
    }
    let h5_bytes = std::fs::read(&h5).unwrap();
    // The HDF5 C library itself is not robust against corrupt metadata (libhdf5 1.10 segfaults
    // in H5Aiterate on a damaged attribute message, found by this test): the HDF5 file is
    // mutated in its data (the samples, so the readers meet NaN, inf, 1e300...) only.
    let first = (0.05f64).sin().to_le_bytes();
    let at = h5_bytes
        .windows(8)
        .position(|w| w == first)
        .expect("the samples in the file")
        - 8;
    let data = at..at + 2048 * 8;
    let log = b"LAMMPS (2 Aug 2023)\ntimestep 1e-6\nStep Temp E_pair\n0 1.0 2.0\n100 1.1 2.1\nLoop time of 1\n".to_vec();
    let kinds: [(&str, Vec<u8>); 6] = [
        ("wf.toml", ci.clone().into_bytes()),
        ("d.dump", text_dump(3, 6).0),
        ("d.bin", binary_dump(3, 6, true).0),
        ("d.gz", gz(&text_dump(3, 6).0)),
        ("log.lammps", log),
        ("s.h5", h5_bytes),
    ];
    let files: Vec<String> = kinds
        .iter()
        .map(|(n, _)| d.join(n).display().to_string())
        .collect();
    let words = [
        "0", "1", "-1", "2", "0.01", "1e-300", "1e300", "nan", "inf", "-inf", "abc", "", "=",
        "q=var", "tau=var", "tau=-1", "tau=0.01", "q=1", "a=b=c", "0:10", "10:0", "nan,0", "0,0",
        "1,", "ou", "two-ou", "tracer3", "omega", "nope", "run", "deck", "gamma-20", "hann",
        "log-lsq", "whittle",
    ];
    let flags = [
        "--point",
        "--stage",
        "--json",
        "-n",
        "-j",
        "-k",
        "-o",
        "--axis",
        "--dt",
        "--log",
        "--columns",
        "--series",
        "--nperseg",
        "--overlap",
        "--window",
        "--log-bins",
        "--max-lag",
        "--param",
        "--duration",
        "--seed",
        "--model",
        "--fmin",
        "--fmax",
        "--exclude",
        "--fix",
        "--objective",
        "--continuous",
        "--engine",
        "--text-dump",
        "--segments",
        "--wait",
    ];
    let commands: [&[&str]; 19] = [
        &["config", "check"],
        &["config", "show"],
        &["inspect"],
        &["make"],
        &["status"],
        &["clean"],
        &["run"],
        &["deck"],
        &["series"],
        &["spectra"],
        &["simulate", "ou"],
        &["simulate", "tracer3"],
        &["fit"],
        &["report"],
        &["engine", "audit"],
        &["bench", "dem"],
        &["engine", "build"],
        &["report", "--validate"],
        &["nonsense"],
    ];
    let mut ran = 0;
    let mut failures = vec![];
    for case in 0..n {
        for (k, (name, base)) in kinds.iter().enumerate() {
            let b = match (rng.random_bool(0.8), k) {
                (false, _) => base.clone(),
                (true, 5) => {
                    let mut b = base.clone();
                    for _ in 0..rng.random_range(1..=8) {
                        let i = rng.random_range(data.clone());
                        b[i] = rng.random();
                    }
                    b
                }
                (true, _) => mutate(&mut rng, base),
            };
            std::fs::write(d.join(name), &b).unwrap();
            // the readers themselves, on the same bytes
            let r = catch_unwind(AssertUnwindSafe(|| match k {
                0 => {
                    let text = String::from_utf8_lossy(&b).to_string();
                    if let Err(e) = shaker::config::parse(&d.join(name), text)
                        .and_then(|w| w.points().map(|_| ()))
                    {
                        assert!(!e.to_string().is_empty());
                    }
                }
                1..=3 => {
                    let _ = shaker::dump::read_file(&d.join(name), None);
                }
                4 => {
                    let _ = read_log(&b);
                    let _ = read_ave_time(&b);
                }
                _ => {
                    if let Err(e) = shaker::store::read_series(&d.join(name), "omega") {
                        assert!(!e.to_string().is_empty());
                    }
                    let _ = shaker::store::inspect(&d.join(name));
                }
            }));
            if r.is_err() {
                failures.push(format!(
                    "case {case}: reader of {name} panicked on {:?}",
                    String::from_utf8_lossy(&b)
                ));
            }
        }
        let mut args: Vec<String> = vec!["shaker".into()];
        args.extend(
            commands[rng.random_range(0..commands.len())]
                .iter()
                .map(|s| s.to_string()),
        );
        // most subcommands take an input file first; simulate needs its settings
        if rng.random_bool(0.8) {
            args.push(files[rng.random_range(0..files.len())].clone());
        }
        if args[1] == "simulate" && rng.random_bool(0.7) {
            for a in [
                "--param",
                "tau=0.01",
                "--param",
                "q=1",
                "--dt",
                "0.01",
                "--duration",
                "2",
            ] {
                args.push(a.into());
            }
            args.extend(["-o".into(), String::new()]);
        }
        for _ in 0..rng.random_range(0..3) {
            match rng.random_range(0..4) {
                0 => args.push(files[rng.random_range(0..files.len())].clone()),
                1 => args.push(words[rng.random_range(0..words.len())].into()),
                _ => {
                    args.push(flags[rng.random_range(0..flags.len())].into());
                    args.push(match rng.random_range(0..3) {
                        0 => files[rng.random_range(0..files.len())].clone(),
                        _ => words[rng.random_range(0..words.len())].into(),
                    });
                }
            }
        }
        // outputs go into the temporary directory, never onto the inputs' kinds
        if let Some(i) = args.iter().position(|a| a == "-o") {
            if let Some(v) = args.get_mut(i + 1) {
                *v = d.join(format!("out{case}")).display().to_string();
            }
        }
        let parsed = catch_unwind(AssertUnwindSafe(|| {
            <Cli as clap::Parser>::try_parse_from(&args)
        }));
        let cli = match parsed {
            Err(_) => {
                failures.push(format!("case {case}: the parser panicked on {args:?}"));
                continue;
            }
            Ok(Err(e)) => {
                assert!(!e.to_string().trim().is_empty(), "{args:?}");
                continue;
            }
            Ok(Ok(cli)) => cli,
        };
        if !safe_to_run(&args) {
            continue;
        }
        ran += 1;
        match catch_unwind(AssertUnwindSafe(|| shaker::cli::run(cli))) {
            Err(_) => failures.push(format!("case {case}: panicked running {args:?}")),
            Ok(Err(e)) => assert!(!format!("{e:#}").trim().is_empty(), "{args:?}: empty error"),
            Ok(Ok(())) => {}
        }
    }
    eprintln!(
        "{n} cases ({} reader calls, {ran} commands run in-process)",
        n * kinds.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

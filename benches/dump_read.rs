//! Reader throughput: text-dump parsing in MB/s beside a Python/numpy reader of the same file,
//! and binary-dump reading beside a plain file read. `cargo bench --bench dump_read`.
//! Prints ratios; asserts nothing.

use std::io::Write;
use std::time::Instant;

const NUMPY_READER: &str = r#"
import sys, time, numpy as np
t = time.perf_counter(); c = time.process_time()
with open(sys.argv[1], 'rb') as f:
    lines = f.read().split(b'\n')
i, total = 0, 0
while i < len(lines) and lines[i].startswith(b'ITEM: TIMESTEP'):
    n = int(lines[i + 3]); cols = lines[i + 8].split()[2:]
    a = np.array(b' '.join(lines[i + 9:i + 9 + n]).split(), dtype=np.float64).reshape(n, len(cols))
    total += a.shape[0]; i += 9 + n
print(time.perf_counter() - t, time.process_time() - c, total)
"#;

fn main() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (n, ns) = (2600usize, 120usize);
    let text = dir.path().join("dump.txt");
    let bin = dir.path().join("dump.bin");
    let mut t = std::io::BufWriter::new(std::fs::File::create(&text).expect("create"));
    let mut b = std::io::BufWriter::new(std::fs::File::create(&bin).expect("create"));
    let cols = "id type x y z vx vy vz";
    for s in 0..ns {
        write!(t, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS ff ff ff\n-0.05 0.05\n-0.05 0.05\n-0.03 0.22\nITEM: ATOMS {cols}\n", s * 1000).unwrap();
        for k in [-10i64, 0] {
            if k < 0 {
                b.write_all(&k.to_ne_bytes()).unwrap();
                b.write_all(b"DUMPCUSTOM").unwrap();
                b.write_all(&1i32.to_ne_bytes()).unwrap();
                b.write_all(&2i32.to_ne_bytes()).unwrap();
            }
        }
        b.write_all(&(s as i64 * 1000).to_ne_bytes()).unwrap();
        b.write_all(&(n as i64).to_ne_bytes()).unwrap();
        b.write_all(&0i32.to_ne_bytes()).unwrap();
        for _ in 0..6 {
            b.write_all(&1i32.to_ne_bytes()).unwrap();
        }
        for v in [-0.05f64, 0.05, -0.05, 0.05, -0.03, 0.22] {
            b.write_all(&v.to_ne_bytes()).unwrap();
        }
        b.write_all(&8i32.to_ne_bytes()).unwrap();
        b.write_all(&0i32.to_ne_bytes()).unwrap();
        b.write_all(&[0u8]).unwrap();
        b.write_all(&(cols.len() as i32).to_ne_bytes()).unwrap();
        b.write_all(cols.as_bytes()).unwrap();
        b.write_all(&1i32.to_ne_bytes()).unwrap();
        b.write_all(&((n * 8) as i32).to_ne_bytes()).unwrap();
        for i in 0..n {
            let f = (i * 7919 + s * 104729) as f64;
            let row = [
                (i + 1) as f64,
                1.0,
                0.04 * (f * 1e-3).sin(),
                0.04 * (f * 1e-3).cos(),
                0.01 + 1e-6 * f,
                0.3 * (f * 0.37).sin(),
                -0.2 * (f * 0.11).cos(),
                1e-3 * (f * 0.5).sin(),
            ];
            // %.10g as the decks write text dumps
            let line: Vec<String> = row
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    if j < 2 {
                        format!("{v}")
                    } else {
                        format!("{:.9e}", v)
                    }
                })
                .collect();
            writeln!(t, "{}", line.join(" ")).unwrap();
            for v in row {
                b.write_all(&v.to_ne_bytes()).unwrap();
            }
        }
    }
    drop(t);
    drop(b);
    let mb = |p: &std::path::Path| {
        std::fs::metadata(p)
            .map(|m| m.len() as f64 / 1e6)
            .unwrap_or(0.0)
    };
    let best = |f: &dyn Fn() -> usize| {
        (0..3)
            .map(|_| {
                let t0 = Instant::now();
                let k = f();
                assert!(k > 0);
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    // the machine may be shared: alternate the two readers over several rounds, keep the best
    let script = dir.path().join("np_reader.py");
    std::fs::write(&script, NUMPY_READER).unwrap();
    let numpy_once = || -> Option<f64> {
        let o = shaker::spawn::command("python3")
            .arg(&script)
            .arg(&text)
            .output()
            .ok()?;
        String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .next()?
            .parse()
            .ok()
    };
    let numpy_cpu = || -> Option<f64> {
        let o = shaker::spawn::command("python3")
            .arg(&script)
            .arg(&text)
            .output()
            .ok()?;
        String::from_utf8_lossy(&o.stdout)
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()
    };
    let (mut t_text, mut t_np) = (f64::INFINITY, None::<f64>);
    for _ in 0..5 {
        t_text = t_text.min(best(&|| {
            shaker::dump::read_file(&text, None).snapshots.len()
        }));
        if let Some(t) = numpy_once() {
            t_np = Some(t_np.map_or(t, |m| m.min(t)));
        }
    }
    println!(
        "text dump {:.1} MB: shaker {:.0} MB/s (wall clock, best of 15)",
        mb(&text),
        mb(&text) / t_text
    );
    match t_np {
        Some(t_np) => println!(
            "numpy reader {:.0} MB/s (wall clock, best of 5); ratio shaker/numpy = {:.1}x",
            mb(&text) / t_np,
            t_np / t_text
        ),
        None => println!("numpy reader unavailable (python3 with numpy needed)"),
    }
    // CPU time, less sensitive to a loaded machine: this process's utime + stime
    // (/proc/self/stat, clock ticks) over 10 reads, against numpy's time.process_time()
    let cpu_ticks = || -> Option<f64> {
        let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
        let rest = stat.rsplit_once(')')?.1;
        let f: Vec<&str> = rest.split_whitespace().collect();
        Some(f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?)
    };
    if let Some(c0) = cpu_ticks() {
        let reps = 10;
        // like the numpy reader, each snapshot is dropped after parsing
        for _ in 0..reps {
            let it = shaker::dump::open(&text, None).expect("open");
            assert_eq!(it.map_while(|r| r.ok()).count(), ns);
        }
        let cpu = (cpu_ticks().unwrap_or(c0) - c0) / 100.0 / reps as f64; // USER_HZ = 100
        let np: Vec<f64> = (0..3).filter_map(|_| numpy_cpu()).collect();
        if let (true, Some(np_cpu)) = (cpu > 0.0, np.iter().copied().reduce(f64::min)) {
            println!(
                "CPU time per read: shaker {:.3} s ({:.0} MB/s), numpy {:.3} s ({:.0} MB/s); ratio = {:.1}x",
                cpu,
                mb(&text) / cpu,
                np_cpu,
                mb(&text) / np_cpu,
                np_cpu / cpu
            );
        }
    }
    let t_bin = best(&|| shaker::dump::read_file(&bin, None).snapshots.len());
    let t_raw = best(&|| std::fs::read(&bin).map(|v| v.len()).unwrap_or(0));
    let t_buf = best(&|| {
        use std::io::Read;
        let mut f = std::fs::File::open(&bin).expect("open");
        let mut buf = vec![0u8; 1 << 20];
        let mut total = 0;
        while let Ok(n) = f.read(&mut buf) {
            if n == 0 {
                break;
            }
            total += n;
        }
        total
    });
    let t_stream = best(&|| {
        shaker::dump::open(&bin, None)
            .map(|it| it.map_while(|r| r.ok()).count())
            .unwrap_or(0)
    });
    println!(
        "binary dump, streaming (one snapshot in memory): {:.0} MB/s; plain read with a 1 MiB buffer {:.0} MB/s; ratio = {:.2}",
        mb(&bin) / t_stream,
        mb(&bin) / t_buf,
        t_buf / t_stream
    );
    println!(
        "binary dump {:.1} MB, all snapshots kept (read_file): shaker {:.0} MB/s, plain std::fs::read {:.0} MB/s; ratio = {:.2}",
        mb(&bin),
        mb(&bin) / t_bin,
        mb(&bin) / t_raw,
        t_raw / t_bin
    );
}

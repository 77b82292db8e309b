//! Benchmark of the spectra module beside scipy/numpy on the same data.
//!
//! ```text
//! cargo bench --bench spectra                 # 10^7 samples
//! cargo bench --bench spectra -- --big        # also 10^8 samples (needs ~12 GB free for numpy)
//! cargo bench --bench spectra -- --no-python  # Rust only
//! ```
//!
//! Per size n: an OU series (tau = 10 dt) and its Theta. Rust runs on one thread. Timed:
//! Welch (Hann, nperseg 2^14, 50 % overlap) in memory; the streaming Welch reading the HDF5
//! series in chunks, in a child process whose peak resident memory (VmHWM) is reported; the
//! MSD of Theta at all lags (one FFT as numpy does, plus the fine level of small lags) and
//! up to a max lag of 10^5 (blocked, and streamed in a child process with its peak memory). When `python3` with numpy and
//! scipy is present, the same data go to scipy.signal.welch (same parameters) and to the
//! usual numpy FFT MSD (rfft to a power of two >= 2n, |F|^2, irfft, cumsum terms), with
//! OMP/MKL/OpenBLAS threads set to 1; ratios are python time / Rust time, and the results are
//! compared number by number (S against P / (4 pi), MSD at lags 1..1000).

use shaker::series::theta;
use shaker::spectra::{self, msd_fft, AnalysisOpts, WelchOpts};
use shaker::store::{write_series, AtomicFile, Provenance, SeriesMeta, CHUNK};
use std::io::Write;
use std::path::Path;
use std::time::Instant;

const DT: f64 = 1e-3;
const NPERSEG: usize = 1 << 14;
const MAX_LAG: usize = 100_000;

const PY: &str = r#"
import json, resource, sys, time
import numpy as np, scipy, scipy.signal as sig
xf, thf, outdir, nperseg, dt, do_msd = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4]), float(sys.argv[5]), sys.argv[6] == "1"
res = {"numpy": np.__version__, "scipy": scipy.__version__}
x = np.fromfile(xf, dtype="<f8")
t, c = time.perf_counter(), time.process_time()
f, P = sig.welch(x, fs=1 / dt, window="hann", nperseg=nperseg, noverlap=nperseg // 2, detrend="constant", scaling="density")
res["welch_s"] = time.perf_counter() - t
res["welch_cpu"] = time.process_time() - c
P.tofile(outdir + "/P.f64")
del x, f, P
def msd_fft(r):
    n = len(r)
    r = r - r.mean()
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    F = np.fft.rfft(r, nfft)
    S2 = np.fft.irfft(F.real**2 + F.imag**2, nfft)[:n]
    del F
    rsq = r * r
    cs = np.cumsum(rsq)
    m = np.arange(n)
    # sum_{k<n-m} r_k^2 + sum_{k>=m} r_k^2
    S1 = cs[n - 1 - m] + (cs[-1] - np.concatenate(([0.0], cs[:-1])))
    return (S1 - 2 * S2) / (n - m)
if do_msd:
    th = np.fromfile(thf, dtype="<f8")
    t, c = time.perf_counter(), time.process_time()
    msd = msd_fft(th)
    res["msd_s"] = time.perf_counter() - t
    res["msd_cpu"] = time.process_time() - c
    msd[:1001].tofile(outdir + "/msd.f64")
res["maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(res))
"#;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        return child(&args[i + 1..]);
    }
    let big = args.iter().any(|a| a == "--big");
    let python = !args.iter().any(|a| a == "--no-python") && python_ok();
    if !python {
        println!("python3 with numpy and scipy not found (or --no-python): Rust timings only");
    }
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR"))?;
    let mut sizes = vec![10_000_000usize];
    if big {
        sizes.push(100_000_000);
    }
    for n in sizes {
        run_size(n, dir.path(), python)?;
    }
    Ok(())
}

fn python_ok() -> bool {
    shaker::spawn::command("python3")
        .args(["-c", "import numpy, scipy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false)
}

/// MemAvailable [MB] from /proc/meminfo (0 when unknown).
fn mem_available_mb() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
        })
        .map(|kb| kb / 1024)
        .unwrap_or(0)
}

/// CPU time (user + system) of this process [s], from /proc/self/stat (10 ms ticks).
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let f: Vec<&str> = s
        .rsplit(')')
        .next()
        .unwrap_or_default()
        .split_whitespace()
        .collect();
    let tick = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    (tick(11) + tick(12)) / 100.0
}

/// Peak resident memory of this process [MB] (VmHWM).
fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

/// `--child welch FILE` or `--child analyse FILE`: one streaming pass; `--child msd FILE.f64`:
/// the all-lags MSD of a raw series. Prints "seconds cpu_seconds peak_MB".
fn child(a: &[String]) -> anyhow::Result<()> {
    let (mode, file) = (a[0].as_str(), Path::new(&a[1]));
    if mode == "msd" {
        let th = read_raw(file)?;
        let (t, c) = (Instant::now(), cpu_s());
        let m = msd_fft(&th, th.len() - 1);
        let (secs, cpu) = (t.elapsed().as_secs_f64(), cpu_s() - c);
        assert!(m.len() == th.len() && m[1..].iter().all(|v| v.is_finite() && *v > 0.0));
        println!("{secs} {cpu} {}", peak_rss_mb());
        return Ok(());
    }
    let max_lag = (mode == "analyse").then_some(MAX_LAG);
    let (t, c) = (Instant::now(), cpu_s());
    let r = spectra::analyse_hdf5(
        file,
        "omega",
        &AnalysisOpts {
            welch: WelchOpts::new(NPERSEG),
            max_lag,
            chunk: CHUNK,
        },
        |_, _| {},
    )?;
    let (secs, cpu) = (t.elapsed().as_secs_f64(), cpu_s() - c);
    assert!(r.spectrum.s.iter().all(|v| v.is_finite()) && r.n_segments > 0);
    println!("{secs} {cpu} {}", peak_rss_mb());
    Ok(())
}

/// Wall and CPU time [s] of a measurement.
#[derive(Debug, Clone, Copy)]
struct Timing {
    wall: f64,
    cpu: f64,
}

impl std::fmt::Display for Timing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "wall {:7.3} s, cpu {:7.3} s", self.wall, self.cpu)
    }
}

fn run_child(mode: &str, file: &Path) -> anyhow::Result<(Timing, f64)> {
    let out = shaker::spawn::command(std::env::current_exe()?)
        .args(["--child", mode, file.to_str().unwrap_or_default()])
        .output()?;
    anyhow::ensure!(
        out.status.success(),
        "child {mode}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8_lossy(&out.stdout);
    let v: Vec<f64> = s
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    anyhow::ensure!(v.len() == 3, "child {mode} printed `{s}`");
    Ok((
        Timing {
            wall: v[0],
            cpu: v[1],
        },
        v[2],
    ))
}

/// Best wall and CPU time of `reps` runs and the last result.
fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> (Timing, T) {
    let mut best = Timing {
        wall: f64::INFINITY,
        cpu: f64::INFINITY,
    };
    let mut out = None;
    for _ in 0..reps {
        let (t, c) = (Instant::now(), cpu_s());
        let r = f();
        best.wall = best.wall.min(t.elapsed().as_secs_f64());
        best.cpu = best.cpu.min(cpu_s() - c);
        out = Some(r);
    }
    (best, out.expect("reps >= 1"))
}

/// The direct time-averaged MSD at one lag, O(n).
fn msd_at(x: &[f64], m: usize) -> f64 {
    (0..x.len() - m)
        .map(|k| (x[k + m] - x[k]).powi(2))
        .sum::<f64>()
        / (x.len() - m) as f64
}

/// Largest relative deviation from the direct MSD at the check lags.
fn msd_dev(msd: &[f64], direct: &[(usize, f64)]) -> f64 {
    direct
        .iter()
        .map(|&(m, d)| (msd[m] / d - 1.0).abs())
        .fold(0.0, f64::max)
}

const CHECK_LAGS: [usize; 4] = [1, 10, 100, 1000];

fn write_raw(path: &Path, x: &[f64]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    for v in x {
        w.write_all(&v.to_le_bytes())?;
    }
    w.flush()
}

fn read_raw(path: &Path) -> std::io::Result<Vec<f64>> {
    Ok(std::fs::read(path)?
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().expect("8 bytes")))
        .collect())
}

/// Exactly sampled OU, tau = 10 dt, unit variance (a fast xorshift + Box-Muller generator is
/// enough for timing data).
fn ou(n: usize) -> Vec<f64> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(42);
    let phi = (-0.1f64).exp();
    let sd = (1.0 - phi * phi).sqrt();
    let mut v = 0.0;
    (0..n)
        .map(|_| {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            v = phi * v + sd * z;
            v
        })
        .collect()
}

fn run_size(n: usize, dir: &Path, python: bool) -> anyhow::Result<()> {
    let reps = if n <= 10_000_000 { 3 } else { 1 };
    println!(
        "\n== n = {n:.0e} samples (dt = {DT} s), Welch: hann, nperseg {NPERSEG}, overlap {} ==",
        NPERSEG / 2
    );
    let omega = ou(n);
    let th = theta(&omega, DT);
    let h5 = dir.join(format!("series_{n}.h5"));
    let f = AtomicFile::create(&h5, &Provenance::now())?;
    write_series(
        f.file(),
        "omega",
        &omega,
        &SeriesMeta {
            dt: DT,
            units: "rad/s".into(),
            ..Default::default()
        },
    )?;
    f.commit()?;

    let opts = WelchOpts::new(NPERSEG);
    let (t_welch, spec) = time(reps, || spectra::welch(&omega, DT, &opts));
    let (t_stream, rss_stream) = run_child("welch", &h5)?;
    let (t_analyse, rss_analyse) = run_child("analyse", &h5)?;
    let (t_lag, msd_l) = time(reps, || msd_fft(&th, MAX_LAG));
    let direct: Vec<(usize, f64)> = CHECK_LAGS.iter().map(|&m| (m, msd_at(&th, m))).collect();
    // the four-step buffer (16 M bytes, M >= n) and the output (8 n)
    let full_mb = 24.0 * n as f64 / 1e6;
    let full = (full_mb < 0.5 * mem_available_mb() as f64).then(|| {
        let (t, m) = time(reps.min(2), || msd_fft(&th, n - 1));
        (t, msd_dev(&m, &direct))
    });
    println!("Rust, one thread:");
    println!("  Welch in memory                      {t_welch}");
    println!("  Welch streamed from HDF5             {t_stream}   peak RSS {rss_stream:7.1} MB (whole process)");
    println!("  Welch + MSD(L=1e5) streamed          {t_analyse}   peak RSS {rss_analyse:7.1} MB (whole process)");
    println!("  MSD of Theta up to lag 1e5 (blocked) {t_lag}   max rel. deviation from the direct sum at lags {CHECK_LAGS:?}: {:.1e}", msd_dev(&msd_l, &direct));
    let (xf, tf) = (dir.join("x.f64"), dir.join("theta.f64"));
    write_raw(&tf, &th)?;
    match &full {
        Some((t, dev)) => {
            println!("  MSD of Theta, all lags (+ fine lvl)  {t}   (~{full_mb:.0} MB of buffers), deviation {dev:.1e}");
            let (tc, rss) = run_child("msd", &tf)?;
            println!("    the same in a child process       {tc}   peak RSS {rss:7.1} MB (whole process, the {:.0} MB input included)", 8.0 * n as f64 / 1e6);
        }
        None => println!(
            "  MSD of Theta, all lags: skipped (needs ~{full_mb:.0} MB, {} MB available)",
            mem_available_mb()
        ),
    }
    if !python {
        return Ok(());
    }
    write_raw(&xf, &omega)?;
    // numpy's full MSD at 2^ceil(log2 2n) holds ~5 arrays of that size
    let py_msd_mb = 40.0 * (2 * n).next_power_of_two() as f64 / 1e6;
    let do_msd = py_msd_mb < 0.7 * mem_available_mb() as f64;
    drop(th);
    let out = shaker::spawn::command("python3")
        .args([
            "-c",
            PY,
            xf.to_str().unwrap_or_default(),
            tf.to_str().unwrap_or_default(),
            dir.to_str().unwrap_or_default(),
        ])
        .arg(NPERSEG.to_string())
        .arg(DT.to_string())
        .arg(if do_msd { "1" } else { "0" })
        .env("OMP_NUM_THREADS", "1")
        .env("OPENBLAS_NUM_THREADS", "1")
        .env("MKL_NUM_THREADS", "1")
        .output()?;
    anyhow::ensure!(
        out.status.success(),
        "python: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let res: serde_json::Value = serde_json::from_slice(&out.stdout)?;
    let num = |k: &str| res.get(k).and_then(|v| v.as_f64());
    println!(
        "python (numpy {}, scipy {}), peak RSS {:.0} MB:",
        res["numpy"],
        res["scipy"],
        num("maxrss_MB").unwrap_or(f64::NAN)
    );
    let p = read_raw(&dir.join("P.f64"))?;
    let dev = (1..p.len() - 1)
        .map(|k| (spec.s[k] / (p[k] / (4.0 * std::f64::consts::PI)) - 1.0).abs())
        .fold(0.0, f64::max);
    let tw = Timing {
        wall: num("welch_s").unwrap_or(f64::NAN),
        cpu: num("welch_cpu").unwrap_or(f64::NAN),
    };
    println!("  scipy.signal.welch                   {tw}   max |S/(P/4pi) - 1| = {dev:.1e}");
    println!(
        "    ratio scipy/Rust: cpu {:5.2}x in memory, {:5.2}x streamed (wall {:5.2}x, {:5.2}x)",
        tw.cpu / t_welch.cpu,
        tw.cpu / t_stream.cpu,
        tw.wall / t_welch.wall,
        tw.wall / t_stream.wall
    );
    match (num("msd_s"), num("msd_cpu")) {
        (Some(wall), Some(cpu)) => {
            let tm = Timing { wall, cpu };
            let m = read_raw(&dir.join("msd.f64"))?;
            println!("  numpy FFT MSD, all lags              {tm}   max rel. deviation from the direct sum: {:.1e}", msd_dev(&m, &direct));
            if let Some((t, _)) = full {
                println!(
                    "    ratio numpy/Rust, all lags (like for like): cpu {:5.2}x (wall {:5.2}x)",
                    tm.cpu / t.cpu,
                    tm.wall / t.wall
                );
            }
            println!(
                "    ratio numpy all lags / Rust to lag 1e5: cpu {:5.2}x (wall {:5.2}x)",
                tm.cpu / t_lag.cpu,
                tm.wall / t_lag.wall
            );
        }
        _ => println!(
            "  numpy FFT MSD: skipped (needs ~{py_msd_mb:.0} MB, {} MB available)",
            mem_available_mb()
        ),
    }
    Ok(())
}

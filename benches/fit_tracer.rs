//! Benchmark: the 7-parameter tracer3 fit to a 10^6-sample series, end to end on one core
//! (HDF5 read, Hann-tapered periodogram, compression, multi-start, Nelder-Mead, L-BFGS, Fisher
//! errors, profiles where they are needed), with the default debiased Whittle objective.
//! Target: under 3 s. Beside it, once each: the debiased fit of the boxcar periodogram (the
//! default of 0.3.0), `whittle-plain` (boxcar, infinite-record spectrum), and `exact` (Kalman likelihood of the 10^6 samples from the debiased start, no profiles).
//! Run: `cargo bench --bench fit_tracer`.
//!
//! The series is the Table I tracer row Gamma = 26.8 (experiment) simulated exactly at
//! dt = 1 ms (1000 s); the simulation is timed separately.

use shaker::fit::{fit, FitOptions, Objective, SpectrumData};
use shaker::langevin::by_name;
use shaker::store::{read_series, write_series, AtomicFile, Provenance, SeriesMeta};
use std::time::Instant;

fn main() {
    let m = by_name("tracer3").expect("model");
    let truth = [1.09e-01, 1.2e-03, 2.0e+01, 4.7e-03, 3.0e-03, 6.2e-01, 3.7];
    let (dt, n) = (1e-3, 1_000_000);
    let t = Instant::now();
    let x = m
        .build(&truth)
        .expect("stable")
        .simulate(dt, n, 2026)
        .expect("simulate");
    let t_sim = t.elapsed().as_secs_f64();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("tracer.h5");
    let out = AtomicFile::create(&path, &Provenance::now()).expect("create");
    let meta = SeriesMeta {
        dt,
        units: "rad/s".into(),
        ..Default::default()
    };
    write_series(out.file(), "omega", &x[0], &meta).expect("write");
    out.commit().expect("commit");

    let opts = FitOptions {
        sampling: Some(dt),
        ..Default::default()
    };
    // (objective, boxcar data): the default Hann-tapered debiased Whittle's alternatives
    let once = |objective: Objective, boxcar: bool, values: &[f64]| {
        let t = Instant::now();
        let data = if boxcar {
            SpectrumData::raw_periodogram(values, dt)
        } else {
            SpectrumData::periodogram(values, dt)
        };
        let o = FitOptions {
            objective,
            series: (objective == Objective::Exact).then(|| values.to_vec().into()),
            profile: objective != Objective::Exact,
            ..opts.clone()
        };
        let r = fit(m.as_ref(), &data, &o).expect("fit");
        (t.elapsed().as_secs_f64(), r.n_evals)
    };
    let mut times = vec![];
    let mut last = None;
    for _ in 0..5 {
        let t = Instant::now();
        let s = read_series(&path, "omega").expect("read");
        let t_read = t.elapsed().as_secs_f64();
        let data = SpectrumData::periodogram(&s.values, s.meta.dt);
        let t_psd = t.elapsed().as_secs_f64() - t_read;
        let r = fit(m.as_ref(), &data, &opts).expect("fit");
        let total = t.elapsed().as_secs_f64();
        times.push((total, t_read, t_psd, total - t_read - t_psd, r.n_evals));
        last = Some(r);
    }
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (best, read, psd, fitt, evals) = times[0];
    let median = times[times.len() / 2].0;
    let r = last.expect("ran");
    println!("tracer3 fit, 10^6 samples, one thread (simulation {t_sim:.3} s, not counted)");
    println!("  end to end: best {best:.3} s, median {median:.3} s of 5 (read {read:.3} s, periodogram {psd:.3} s, fit {fitt:.3} s, {evals} objective evaluations)");
    println!("  ratio to the 3 s budget: {:.2}", median / 3.0);
    for (i, nm) in r.names.iter().enumerate() {
        println!(
            "  {nm:<6} {:>11.4e} {:<32}   (true {:.4e})",
            r.params[i],
            r.estimates[i].describe(),
            truth[i]
        );
    }
    for (obj, boxcar, label) in [
        (
            Objective::Whittle,
            true,
            "whittle on the boxcar periodogram (0.3.0's default)",
        ),
        (Objective::WhittlePlain, true, "whittle-plain (boxcar, S_d)"),
        (Objective::Exact, false, "exact (Kalman)"),
    ] {
        let (t, evals) = once(obj, boxcar, &x[0]);
        println!("  {label}: {t:.3} s once (periodogram and fit, {evals} objective evaluations)");
    }
}

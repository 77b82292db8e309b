//! Joint fit to the spectrum and the MSD of the integrated signal.

use shaker::fit::{fit, FitOptions, MsdData, SpectrumData};
use shaker::langevin::by_name;

#[test]
fn joint_spectrum_and_msd_fit() {
    let m = by_name("ou").unwrap();
    let (tau, q, dt, n) = (0.01, 0.3, 1e-3, 200_000);
    let x = m
        .build(&[tau, q])
        .unwrap()
        .simulate(dt, n, 21)
        .unwrap()
        .remove(0);
    let mut theta = vec![0.0; n];
    for i in 1..n {
        theta[i] = theta[i - 1] + 0.5 * dt * (x[i] + x[i - 1]);
    }
    let lags: Vec<usize> = (0..12).map(|k| (20.0 * 1.6f64.powi(k)) as usize).collect();
    let all = shaker::spectra::msd_fft(&theta, *lags.last().unwrap());
    let msd = MsdData {
        lag: lags.iter().map(|&l| l as f64 * dt).collect(),
        msd: lags.iter().map(|&l| all[l]).collect(),
        weight: 100.0,
    };
    let data = SpectrumData::periodogram(&x, dt);
    let base = FitOptions {
        sampling: Some(dt),
        ..Default::default()
    };
    let joint = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            msd: Some(msd.clone()),
            ..base.clone()
        },
    )
    .unwrap();
    let alone = fit(m.as_ref(), &data, &base).unwrap();
    for (i, t) in [tau, q].iter().enumerate() {
        assert!(
            (joint.params[i] - t).abs() < 3.0 * joint.stderr[i],
            "{:?}",
            joint.params
        );
    }
    assert!(
        joint.objective > alone.objective,
        "the MSD term adds to the objective"
    );
    // an MSD twice as large pulls the diffusivity q tau up
    let doubled = MsdData {
        msd: msd.msd.iter().map(|v| 2.0 * v).collect(),
        ..msd
    };
    let pulled = fit(
        m.as_ref(),
        &data,
        &FitOptions {
            msd: Some(doubled),
            ..base
        },
    )
    .unwrap();
    let d = |r: &shaker::fit::FitResult| r.params[0] * r.params[1];
    assert!(
        d(&pulled) > d(&joint) * 1.05,
        "q tau {} vs {}",
        d(&pulled),
        d(&joint)
    );
}

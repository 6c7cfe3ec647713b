//! Batched simulation against one `lsim` call per run, and intensities by scaling against
//! fresh simulations.

mod common;

use common::{max_diff, peak};
use faer::Mat;
use plumb_dense::Parallelism;
use plumb_lti::StateSpace;
use plumb_sim::{
    lsim, lsim_batch, lsim_batch_with, lsim_with, BatchOptions, Divergence, Hold, LsimMethod,
    LsimOptions, LsimPath, LsimPlan, Recording, SimError,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A stable 14-state system with lightly damped modes, 2 inputs, 5 outputs.
fn system() -> StateSpace {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let n = 14;
    let mut t = Mat::<f64>::zeros(n, n);
    for i in (0..n).step_by(2) {
        let w = rng.random_range(1.0..30.0);
        t[(i, i)] = -0.03 * w;
        t[(i + 1, i + 1)] = -0.03 * w;
        t[(i, i + 1)] = w;
        t[(i + 1, i)] = -w;
    }
    for j in 0..n {
        for i in 0..j {
            if t[(i, j)] == 0.0 {
                t[(i, j)] = 0.2 * rng.random_range(-1.0..1.0);
            }
        }
    }
    let q = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
        .qr()
        .compute_Q();
    StateSpace::new(
        &q * &t * q.transpose(),
        Mat::from_fn(n, 2, |_, _| rng.random_range(-1.0..1.0)),
        Mat::from_fn(5, n, |_, _| rng.random_range(-1.0..1.0)),
        Mat::from_fn(5, 2, |_, _| 0.1 * rng.random_range(-1.0..1.0)),
    )
    .unwrap()
}

/// `count` runs of white noise (seeded), of lengths 300 to 700 samples.
fn runs(count: usize, seed: u64) -> Vec<Vec<Vec<f64>>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let len = rng.random_range(300..700);
            (0..2)
                .map(|_| (0..len).map(|_| rng.random_range(-1.0..1.0)).collect())
                .collect()
        })
        .collect()
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    max_diff(a, b) / peak(b).max(f64::MIN_POSITIVE)
}

#[test]
fn a_batch_matches_one_lsim_per_run() {
    let sys = system();
    let dt = 0.01;
    let rs = runs(9, 1);
    let x0: Vec<f64> = (0..14).map(|i| 0.1 * i as f64).collect();
    for method in [LsimMethod::Dense, LsimMethod::Modal] {
        let mut opts = LsimOptions::default();
        opts.x0 = Some(x0.clone());
        opts.record = Recording::StatesAndOutputs;
        opts.method = method;
        // the thread count must not change a result (the comparison below is to 1e-12 of one
        // lsim per run, for every choice)
        for threads in [
            Parallelism::Sequential,
            Parallelism::Rayon { threads: 2 },
            Parallelism::Auto,
        ] {
            let mut batch = BatchOptions::default();
            batch.keep_histories = true;
            batch.parallelism = threads;
            let b = lsim_batch_with(&sys, &rs, dt, &opts, &batch).unwrap();
            assert_eq!(b.len(), rs.len());
            let want = if method == LsimMethod::Modal {
                LsimPath::Modal
            } else {
                LsimPath::Dense
            };
            assert_eq!(b.report.path, want);
            let hs = b.histories.as_ref().unwrap();
            for (i, r) in rs.iter().enumerate() {
                let one = lsim_with(&sys, r, dt, &opts).unwrap();
                assert_eq!(b.lengths[i], r[0].len());
                assert_eq!(hs[i].t, one.t);
                for (s, (x, y)) in hs[i].signals.iter().zip(&one.signals).enumerate() {
                    let d = rel(x, y);
                    assert!(
                        d < 1e-12,
                        "{method:?} {threads:?} run {i} signal {s}: {d:e}"
                    );
                    let p = peak(y);
                    assert!((b.peaks[i][s] - p).abs() <= 1e-12 * p);
                    let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
                    assert!((b.rms[i][s] - rms).abs() <= 1e-12 * rms);
                }
                assert!(rel(&b.final_states[i], &one.final_state) < 1e-12);
            }
        }
    }
}

#[test]
fn a_batch_without_options_takes_the_defaults() {
    let sys = system();
    let (dt, rs) = (0.01, runs(3, 4));
    let plain = lsim_batch(&sys, &rs, dt).unwrap();
    let defaults = (LsimOptions::default(), BatchOptions::default());
    assert_eq!(
        plain,
        lsim_batch_with(&sys, &rs, dt, &defaults.0, &defaults.1).unwrap()
    );
    // the defaults: FOH from rest, the outputs recorded, peaks and RMS only
    assert!(plain.histories.is_none());
    for (i, r) in rs.iter().enumerate() {
        let one = lsim(&sys, r, dt, None, Hold::Foh, &Recording::Outputs).unwrap();
        for (s, y) in one.signals.iter().enumerate() {
            assert!((plain.peaks[i][s] - peak(y)).abs() <= 1e-12 * peak(y));
        }
    }
    // the thread count is read and changes no number
    for threads in [Parallelism::Sequential, Parallelism::Rayon { threads: 2 }] {
        let batch = BatchOptions::default().with_parallelism(threads);
        let b = lsim_batch_with(&sys, &rs, dt, &defaults.0, &batch).unwrap();
        assert_eq!(
            (&b.peaks, &b.rms),
            (&plain.peaks, &plain.rms),
            "{threads:?}"
        );
        assert_eq!(b.final_states, plain.final_states, "{threads:?}");
    }
}

#[test]
fn summaries_only_by_default_and_auto_keeps_modal() {
    let sys = system();
    let plan = LsimPlan::new(&sys, 0.01, Hold::Foh, &Recording::Outputs).unwrap();
    assert_eq!(plan.report().path, LsimPath::Modal, "{:?}", plan.report());
    let rs = runs(5, 2);
    let b = plan.run_batch(&rs, None, &BatchOptions::default()).unwrap();
    assert!(b.histories.is_none());
    assert!(b.dense_runs.is_empty());
    assert_eq!(b.report.path, LsimPath::Modal);
    let bound = b.report.modal.unwrap().error_bound.unwrap();
    assert!(bound < 1e-9, "{bound:e}");
}

/// Intensities by scaling one run equal fresh simulations at each intensity.
#[test]
fn intensities_by_scaling_equal_fresh_runs() {
    let sys = system();
    let dt = 0.01;
    let r = &runs(1, 3)[0];
    let plan = LsimPlan::with_method(
        &sys,
        dt,
        Hold::Foh,
        &Recording::Outputs,
        LsimMethod::Dense,
        &Default::default(),
    )
    .unwrap();
    let scales = [0.25, 1.0, 1.7, -3.0];
    let scaled = plan
        .run_intensities(r, &scales, Divergence::default())
        .unwrap();
    for (h, &s) in scaled.iter().zip(&scales) {
        let u: Vec<Vec<f64>> = r
            .iter()
            .map(|c| c.iter().map(|x| s * x).collect())
            .collect();
        let fresh = plan
            .run(&u, None, Divergence::default(), Default::default())
            .unwrap();
        for (x, y) in h.signals.iter().zip(&fresh.signals) {
            assert!(rel(x, y) < 1e-13, "scale {s}: {:e}", rel(x, y));
        }
    }
    // the batch form
    let rs = runs(3, 4);
    let b = plan.run_batch(&rs, None, &BatchOptions::default()).unwrap();
    let s = 2.5;
    let rs2: Vec<Vec<Vec<f64>>> = rs
        .iter()
        .map(|r| {
            r.iter()
                .map(|c| c.iter().map(|x| s * x).collect())
                .collect()
        })
        .collect();
    let b2 = plan
        .run_batch(&rs2, None, &BatchOptions::default())
        .unwrap();
    let bs = b.scaled(s);
    for i in 0..3 {
        assert!(rel(&bs.peaks[i], &b2.peaks[i]) < 1e-13);
        assert!(rel(&bs.rms[i], &b2.rms[i]) < 1e-13);
    }
    // an absolute divergence bound applies to the largest intensity
    let err = plan.run_intensities(r, &[1.0, 1e12], Divergence::Bound(1e3));
    assert!(matches!(err, Err(SimError::Diverged { .. })), "{err:?}");
    assert!(matches!(
        plan.run_intensities(r, &[f64::NAN], Divergence::default()),
        Err(SimError::InvalidOption { .. })
    ));
}

/// Errors name the run at fault.
#[test]
fn batch_errors_name_the_run() {
    let sys = system();
    let plan = LsimPlan::new(&sys, 0.01, Hold::Foh, &Recording::Outputs).unwrap();
    let mut rs = runs(4, 5);
    rs[2].pop();
    match plan.run_batch(&rs, None, &BatchOptions::default()) {
        Err(SimError::Run { run: 2, source }) => {
            assert!(matches!(*source, SimError::ChannelCount { .. }))
        }
        other => panic!("{other:?}"),
    }
    let mut unstable = system();
    for i in 0..14 {
        unstable.a[(i, i)] += 10.0;
    }
    let plan = LsimPlan::new(&unstable, 0.01, Hold::Foh, &Recording::Outputs).unwrap();
    let mut rs = runs(3, 6);
    for r in &mut rs[..2] {
        for c in r.iter_mut() {
            c.truncate(20);
        }
    }
    let mut batch = BatchOptions::default();
    batch.parallelism = Parallelism::Sequential;
    match plan.run_batch(&rs, None, &batch) {
        Err(SimError::Run { run: 2, source }) => {
            assert!(matches!(*source, SimError::Diverged { .. }))
        }
        other => panic!("{other:?}"),
    }
}

//! The sampled-data loop against scalar recursions computed by hand, and against the
//! continuous loop as the sample time shrinks (first-order convergence).

mod common;

use common::*;
use faer::Mat;
use plumb_lti::{DigitalController, Discretisation, StateSpace};
use plumb_sim::{Disturbance, SampledLoop, SampledOptions, SimError};

fn m(rows: usize, cols: usize, v: &[f64]) -> Mat<f64> {
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

/// Scalar plant x' = -x + u (the ground input does nothing), z = x, y = x + d22 u; the
/// physical output is x.
fn scalar_plant(d22: f64) -> (StateSpace, StateSpace) {
    let p = StateSpace::new(
        m(1, 1, &[-1.0]),
        m(1, 2, &[0.0, 1.0]),
        m(2, 1, &[1.0, 1.0]),
        m(2, 2, &[0.0, 0.0, 0.0, d22]),
    )
    .unwrap();
    let phys = StateSpace::new(
        m(1, 1, &[-1.0]),
        m(1, 2, &[0.0, 1.0]),
        m(1, 1, &[1.0]),
        m(1, 2, &[0.0, 0.0]),
    )
    .unwrap();
    (p, phys)
}

fn digital(a: f64, b: f64, c: f64, d: f64, t: f64, delay: usize) -> DigitalController {
    DigitalController {
        a: m(1, 1, &[a]),
        b: m(1, 1, &[b]),
        c: m(1, 1, &[c]),
        d: m(1, 1, &[d]),
        sample_time_s: t,
        method: Discretisation::Zoh,
        delay_samples: delay,
        input_names: vec!["y".into()],
        output_names: vec!["u".into()],
    }
}

/// The loop by hand: over a sample interval of length T with u held, x(t_k + s) =
/// e^-s x_k + (1 - e^-s) u_k; the controller reads y_k = x_k + d22 u_(k-1).
fn by_hand(dk: &DigitalController, d22: f64, x0: f64, samples: usize, sub: usize) -> Vec<f64> {
    let (a, b, c, d) = (dk.a[(0, 0)], dk.b[(0, 0)], dk.c[(0, 0)], dk.d[(0, 0)]);
    let t = dk.sample_time_s;
    let (mut x, mut xk, mut u) = (x0, 0.0, 0.0);
    let mut queue = vec![0.0; dk.delay_samples];
    let mut out = vec![];
    for _ in 0..samples {
        let y = x + d22 * u;
        let v = c * xk + d * y;
        xk = a * xk + b * y;
        queue.push(v);
        u = queue.remove(0);
        for j in 0..sub {
            let s = t * j as f64 / sub as f64;
            out.push((-s).exp() * x + (1.0 - (-s).exp()) * u);
        }
        x = (-t).exp() * x + (1.0 - (-t).exp()) * u;
    }
    out.push(x);
    out
}

#[test]
fn scalar_loops_match_the_hand_recursion() {
    let t = 0.1;
    let cases = [
        ("static gain", digital(0.0, 0.0, 0.0, -2.0, t, 0), 0.0),
        (
            "static gain, one sample delay",
            digital(0.0, 0.0, 0.0, -2.0, t, 1),
            0.0,
        ),
        (
            "first-order controller",
            digital(0.5, 1.0, -0.3, -1.5, t, 0),
            0.0,
        ),
        (
            "first-order controller, D22",
            digital(0.5, 1.0, -0.3, -1.5, t, 2),
            0.4,
        ),
    ];
    for (name, dk, d22) in cases {
        let (p, phys) = scalar_plant(d22);
        let sl = SampledLoop::new(&p, 1, 1, &phys, &dk).unwrap();
        for sub in [1, 4] {
            // the record step is T / sub: the controller runs every `sub` steps
            let samples = 30;
            let ex = Disturbance::ground(t / sub as f64, vec![0.0; samples * sub + 1]);
            let mut opts = SampledOptions::default();
            opts.x0 = Some(vec![1.0]);
            let h = sl.simulate(&ex, &opts).unwrap();
            let want = by_hand(&dk, d22, 1.0, samples, sub);
            assert_eq!(h.len(), want.len());
            let e = max_diff(&h.signals[0], &want);
            assert!(e < 1e-14, "{name}, sub {sub}: {e:e}");
        }
    }
    // the static gain's closed form at the samples: x_k = (e^-T - K (1 - e^-T))^k
    let (p, phys) = scalar_plant(0.0);
    let sl = SampledLoop::new(&p, 1, 1, &phys, &digital(0.0, 0.0, 0.0, -2.0, t, 0)).unwrap();
    let ex = Disturbance::ground(t, vec![0.0; 11]);
    let mut opts = SampledOptions::default();
    opts.x0 = Some(vec![1.0]);
    let h = sl.simulate(&ex, &opts).unwrap();
    let lambda = (-t).exp() - 2.0 * (1.0 - (-t).exp());
    for (k, x) in h.signals[0].iter().enumerate() {
        assert!((x - lambda.powi(k as i32)).abs() < 1e-15, "k {k}");
    }
}

/// max |q5 sampled - q5 continuous| / peak on the record's samples.
fn sampled_error(t: f64, method: Discretisation) -> f64 {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.002));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1501].to_vec());
    let cont = linear_run(&p, &phys, &k, &ex);
    let dk = DigitalController::new(&k, t, method, 0).unwrap();
    let samp = SampledLoop::new(&p, 5, 5, &phys, &dk)
        .unwrap()
        .with_control_unit("MN")
        .simulate(&ex, &SampledOptions::default())
        .unwrap();
    assert_eq!(samp.units[25], "MN");
    let every = ((dt / t).round() as usize).max(1);
    let q5s: Vec<f64> = samp
        .get("q5")
        .unwrap()
        .iter()
        .step_by(every)
        .copied()
        .collect();
    let q5c = cont.get("q5").unwrap();
    let n = q5s.len().min(q5c.len());
    max_diff(&q5s[..n], &q5c[..n]) / peak(q5c)
}

#[test]
fn converges_to_the_continuous_loop_at_first_order() {
    for method in [Discretisation::Zoh, Discretisation::Tustin] {
        let ts = [0.01, 0.005, 0.0025, 0.00125];
        let errs: Vec<f64> = ts.iter().map(|&t| sampled_error(t, method)).collect();
        let orders: Vec<f64> = errs.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        println!(
            "{method:?}: errors {:?}, observed orders {orders:.3?}",
            errs.iter().map(|e| format!("{e:.3e}")).collect::<Vec<_>>()
        );
        assert!(errs[3] < 1e-2, "{method:?}: {errs:?}");
        for o in &orders {
            assert!((0.8..1.3).contains(o), "{method:?}: orders {orders:?}");
        }
    }
    // a controller slower than the record step (T = 2 dt) runs as well
    let e = sampled_error(0.02, Discretisation::Tustin);
    assert!(e < 0.2, "{e}");
}

#[test]
fn bad_sample_times_and_shapes_are_typed_errors() {
    let (p, phys) = scalar_plant(0.0);
    let dk = digital(0.0, 0.0, 0.0, -1.0, 0.015, 0);
    let sl = SampledLoop::new(&p, 1, 1, &phys, &dk).unwrap();
    let ex = Disturbance::ground(0.01, vec![0.0; 10]);
    assert!(matches!(
        sl.simulate(&ex, &SampledOptions::default()),
        Err(SimError::InvalidOption {
            what: "sample_time_s",
            ..
        })
    ));
    let mut bad = dk.clone();
    bad.sample_time_s = 0.0;
    assert!(matches!(
        SampledLoop::new(&p, 1, 1, &phys, &bad),
        Err(SimError::TimeStep { .. })
    ));
    let mut wide = dk;
    wide.b = m(1, 2, &[1.0, 1.0]);
    wide.d = m(1, 2, &[1.0, 1.0]);
    assert!(SampledLoop::new(&p, 1, 1, &phys, &wide).is_err());
}

#[test]
fn free_responses_are_the_powers_of_plumb_ltis_sampled_closed_loop() {
    // The loop's discrete state matrix (plumb-lti's `DigitalController::closed_loop`, built
    // from the block equations) applied k times to the initial state gives the plant state
    // the simulator reaches at the k-th instant: the two agree on what a sampled loop is
    // (the reading with the control held before it, the delay, the hold).
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.002));
    let x0: Vec<f64> = (0..10)
        .map(|i| if i < 5 { 1e-2 * (i + 1) as f64 } else { 0.0 })
        .collect();
    // The continuous loop is stable; sampled at 0.02 s with a sample of delay it is not.
    let continuous = plumb_sim::ClosedLoop::new(&p, 5, 5, &phys, Some(&k)).unwrap();
    assert!(continuous.system().is_stable().unwrap());
    for (t, method, delay, sub, stable) in [
        (0.02, Discretisation::Tustin, 1, 2, false),
        (0.01, Discretisation::Zoh, 0, 1, true),
        (0.005, Discretisation::Tustin, 3, 4, true),
    ] {
        let dk = DigitalController::new(&k, t, method, delay).unwrap();
        let cl = dk.closed_loop(&p, 5, 5).unwrap();
        assert_eq!(cl.nmemory, delay + 1, "D22 != 0");
        let samples = 200;
        let ex = Disturbance::ground(t / sub as f64, vec![0.0; samples * sub + 1]);
        let mut opts = SampledOptions::default();
        opts.x0 = Some(x0.clone());
        let h = SampledLoop::new(&p, 5, 5, &phys, &dk)
            .unwrap()
            .simulate(&ex, &opts)
            .unwrap();
        let n = cl.a.nrows();
        let mut s: Vec<f64> = (0..n).map(|i| if i < 10 { x0[i] } else { 0.0 }).collect();
        let mut worst = 0.0_f64;
        let names: Vec<String> = (1..=5)
            .map(|i| format!("q{i}"))
            .chain((1..=5).map(|i| format!("v{i}")))
            .collect();
        let scale: Vec<f64> = names.iter().map(|nm| peak(h.get(nm).unwrap())).collect();
        for kk in 0..=samples {
            for (i, nm) in names.iter().enumerate() {
                let x = h.get(nm).unwrap()[kk * sub];
                worst = worst.max((x - s[i]).abs() / scale[i]);
            }
            s = (0..n)
                .map(|i| (0..n).map(|j| cl.a[(i, j)] * s[j]).sum())
                .collect();
        }
        println!(
            "T = {t} s ({}, delay {delay}): SampledLoop vs powers of the sampled closed loop {worst:.2e}; spectral radius {:.6}",
            method.name(),
            cl.spectral_radius().unwrap()
        );
        assert!(worst < 1e-11, "{worst}");
        assert_eq!(cl.is_stable().unwrap(), stable);
    }
}

//! Typed errors: divergence (with its time), mismatched inputs, non-finite inputs, tolerance
//! that cannot be met, bad windows and names.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    dopri45_with, lsim, lsim_with, rk4, ClosedLoop, ClosedLoopOptions, Disturbance, Divergence,
    Dopri45Options, Hold, LinearRhs, LsimOptions, Recording, Rhs, SampledInputs, SimError,
};

fn unstable() -> StateSpace {
    // Negative damping: x'' - 0.4 x' + 4 x = u, growth e^{0.2 t}.
    let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-4.0, 0.4]][i][j]);
    let b = Mat::from_fn(2, 1, |i, _| [0.0, 1.0][i]);
    StateSpace::new(a, b, Mat::identity(2, 2), Mat::zeros(2, 1)).unwrap()
}

#[test]
fn divergence_is_reported_with_its_time() {
    let n = 20001;
    let u = vec![vec![0.0; n]];
    let err = lsim(
        &unstable(),
        &u,
        0.01,
        Some(&[1.0, 0.0]),
        Hold::Foh,
        &Recording::States,
    )
    .unwrap_err();
    match err {
        SimError::Diverged { time, norm, bound } => {
            println!("lsim: diverged at t = {time} s, norm {norm:e} > {bound:e}");
            // |x| ~ e^{0.2 t} crosses 1e6 near t = 69 s
            assert!(time > 50.0 && time < 80.0, "{time}");
            assert!(norm > bound && norm.is_finite());
        }
        e => panic!("expected Diverged, got {e}"),
    }
    // Absolute bound.
    let mut opts = LsimOptions::default().with_x0(vec![1.0, 0.0]);
    opts.divergence = Divergence::Bound(10.0);
    let err = lsim_with(&unstable(), &u, 0.01, &opts).unwrap_err();
    assert!(
        matches!(err, SimError::Diverged { time, .. } if time > 5.0 && time < 15.0),
        "{err}"
    );
    // DP45 and RK4.
    let inputs = SampledInputs::new(&u, 0.01, 0.0).unwrap();
    let mut rhs = LinearRhs::new(&unstable(), inputs).unwrap();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let mut opts = Dopri45Options::default();
    opts.divergence_bound = Some(1e3);
    let err = dopri45_with(&mut rhs, &[1.0, 0.0], &t, &opts, |_, _, _, _| {}).unwrap_err();
    assert!(
        matches!(err, SimError::Diverged { time, .. } if time > 25.0 && time < 45.0),
        "{err}"
    );
    let err = rk4(&mut rhs, &[1.0, 0.0], &t, 1, Some(1e3), |_, _, _, _| {}).unwrap_err();
    assert!(matches!(err, SimError::Diverged { .. }), "{err}");
}

#[test]
fn input_mismatches() {
    let sys = unstable();
    let two = vec![vec![0.0; 10], vec![0.0; 10]];
    assert!(matches!(
        lsim(&sys, &two, 0.01, None, Hold::Foh, &Recording::Outputs),
        Err(SimError::ChannelCount {
            expected: 1,
            found: 2,
            ..
        })
    ));
    let mut bad = vec![vec![0.0; 10]];
    bad[0][3] = f64::NAN;
    assert!(matches!(
        lsim(&sys, &bad, 0.01, None, Hold::Foh, &Recording::Outputs),
        Err(SimError::NonFinite { sample: 3, .. })
    ));
    let ok = vec![vec![0.0; 10]];
    assert!(matches!(
        lsim(&sys, &ok, -0.01, None, Hold::Foh, &Recording::Outputs),
        Err(SimError::TimeStep { .. })
    ));
    assert!(matches!(
        lsim(
            &sys,
            &ok,
            0.01,
            Some(&[1.0]),
            Hold::Foh,
            &Recording::Outputs
        ),
        Err(SimError::InitialState { expected: 2, .. })
    ));
    assert!(matches!(
        lsim(
            &sys,
            &ok,
            0.01,
            None,
            Hold::Foh,
            &Recording::OutputNames(vec!["nope".into()])
        ),
        Err(SimError::UnknownSignal { .. })
    ));
    assert!(matches!(
        lsim(
            &sys,
            &ok,
            0.01,
            None,
            Hold::Foh,
            &Recording::OutputIndices(vec![2])
        ),
        Err(SimError::Index { index: 2, .. })
    ));
    let mut opts = LsimOptions::default();
    opts.window = Some((1.0, 2.0));
    assert!(matches!(
        lsim_with(&sys, &ok, 0.01, &opts),
        Err(SimError::Window { .. })
    ));
    // Closed loop: excitation channels of different lengths.
    let b = seed_building();
    let (p, phys) = (plant(&b), physical(&b));
    let cl = ClosedLoop::new(&p, 5, 5, &phys, None).unwrap();
    let ex = Disturbance::ground(0.01, vec![0.0; 100])
        .with_channel(plumb_sim::Channel::Index(0), vec![0.0; 100]);
    assert!(matches!(
        cl.simulate(&ex, &ClosedLoopOptions::default()),
        Err(SimError::InvalidOption { .. })
    ));
    let ex = Disturbance::ground(0.01, vec![0.0; 100])
        .with_channel(plumb_sim::Channel::Name("f".into()), vec![0.0; 99]);
    assert!(matches!(
        cl.simulate(&ex, &ClosedLoopOptions::default()),
        Err(SimError::UnknownSignal { .. })
    ));
    // Controller of the wrong size.
    let k = StateSpace::gain(Mat::zeros(5, 3)).unwrap();
    assert!(matches!(
        ClosedLoop::new(&p, 5, 5, &phys, Some(&k)),
        Err(SimError::Interconnection { .. })
    ));
    // An ill-posed loop: Dk D22 = I.
    let pp = p.partition(5, 5).unwrap();
    let d22 = pp.d22.clone();
    let inv = Mat::from_fn(5, 5, |i, j| if i == j { 1.0 / d22[(i, i)] } else { 0.0 });
    // D22 is upper bidiagonal here; use its exact inverse via nalgebra.
    let dn = nalgebra::DMatrix::from_fn(5, 5, |i, j| d22[(i, j)]);
    let dinv = dn.try_inverse().unwrap();
    let dk = Mat::from_fn(5, 5, |i, j| dinv[(i, j)]);
    let _ = inv;
    let k = StateSpace::gain(dk).unwrap();
    assert!(matches!(
        ClosedLoop::new(&p, 5, 5, &phys, Some(&k)),
        Err(SimError::AlgebraicLoop { .. })
    ));
}

/// x' = x^2, x(0) = 1: x = 1 / (1 - t) blows up at t = 1, so the step size underflows.
struct Blowup;
impl Rhs for Blowup {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[0] * x[0];
    }
}

#[test]
fn tolerance_that_cannot_be_met() {
    let mut opts = Dopri45Options::default();
    opts.divergence_bound = Some(f64::MAX);
    let err = dopri45_with(&mut Blowup, &[1.0], &[0.0, 2.0], &opts, |_, _, _, _| {}).unwrap_err();
    println!("{err}");
    assert!(
        matches!(err, SimError::StepSizeUnderflow { time, .. } if (time - 1.0).abs() < 1e-6),
        "{err}"
    );
    // Tolerances out of range are typed too.
    let bad = Dopri45Options::default().with_rtol(1e-20);
    assert!(matches!(
        dopri45_with(&mut Blowup, &[1.0], &[0.0, 0.5], &bad, |_, _, _, _| {}),
        Err(SimError::InvalidOption { .. })
    ));
}

//! ROS34PW2: its order on a problem with a known solution, stiff problems that DP45 cannot
//! afford (Prothero-Robinson at lambda = -1e8, Robertson's kinetics against published
//! values), and a stiff linear loop against the exact FOH simulation.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    dopri45, dopri45_with, lsim, rosenbrock, rosenbrock_with, Dopri45Options, Hold, LinearRhs,
    Recording, Rhs, RosenbrockOptions, SampledInputs, SimError,
};

/// Prothero-Robinson: x' = lambda (x - cos t) - sin t, x(0) = 1, solution x = cos t for any
/// lambda (stiff for lambda << -1).
struct Prothero(f64);
impl Rhs for Prothero {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = self.0 * (x[0] - t.cos()) - t.sin();
    }
}

/// A nonlinear non-stiff pair with a known solution: x = (cos t, sin t) on the unit circle,
/// x' = (-x2, x1) + (1 - |x|^2) x.
struct Circle;
impl Rhs for Circle {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let r = 1.0 - x[0] * x[0] - x[1] * x[1];
        dx[0] = -x[1] + r * x[0];
        dx[1] = x[0] + r * x[1];
    }
}

fn fixed_step_error(h: f64, jacobian_age: usize) -> f64 {
    // Tolerances that accept every step: the integrator runs at h_max = h.
    let mut opts = RosenbrockOptions::default();
    opts.rtol = 1e3;
    opts.atol = 1e3;
    opts.h_max = Some(h);
    opts.jacobian_age = jacobian_age;
    let t_end = 2.0;
    let mut last = [0.0; 2];
    rosenbrock_with(
        &mut Circle,
        &[1.0, 0.0],
        &[0.0, t_end],
        &opts,
        |_, _, _, x| last.copy_from_slice(x),
    )
    .unwrap();
    ((last[0] - t_end.cos()).powi(2) + (last[1] - t_end.sin()).powi(2)).sqrt()
}

#[test]
fn order_at_fixed_steps() {
    let hs = [0.04, 0.02, 0.01, 0.005, 0.0025];
    // A fresh Jacobian every step: order 3.
    let errs: Vec<f64> = hs.iter().map(|&h| fixed_step_error(h, 1)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!(
            "fresh J: errors {:.3e} -> {:.3e}: observed order {order:.2}",
            w[0], w[1]
        );
        assert!((2.8..3.3).contains(&order), "order {order}");
    }
    // The default reuse over three steps: still order 3 as h -> 0 (a W-method); the
    // largest steps are not yet asymptotic.
    let errs: Vec<f64> = hs.iter().map(|&h| fixed_step_error(h, 3)).collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        println!(
            "J reused 3 steps: errors {:.3e} -> {:.3e}: observed order {order:.2}",
            w[0], w[1]
        );
        assert!((2.2..3.3).contains(&order), "order {order}");
    }
    let last = errs.len() - 1;
    let order = (errs[last - 1] / errs[last]).log2();
    assert!(order > 2.8, "asymptotic order {order}");
}

#[test]
fn prothero_robinson_stiff_and_not() {
    for lambda in [-1.0, -1e3, -1e8] {
        let opts = RosenbrockOptions::default().with_rtol(1e-6).with_atol(1e-9);
        let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.1).collect();
        let mut worst = 0.0_f64;
        let stats = rosenbrock_with(&mut Prothero(lambda), &[1.0], &t, &opts, |_, _, t, x| {
            worst = worst.max((x[0] - t.cos()).abs());
        })
        .unwrap();
        println!("lambda = {lambda:e}: max error {worst:.2e}, {stats:?}");
        assert!(worst < 2e-5, "{worst}");
        // Stiffness does not cost steps: the step follows the smooth solution.
        assert!(stats.accepted < 2000, "{stats:?}");
    }
    // DP45 on the stiff case stops at its step budget instead.
    let mut opts = Dopri45Options::default();
    opts.max_steps = 100_000;
    let err = dopri45_with(
        &mut Prothero(-1e8),
        &[1.0],
        &[0.0, 10.0],
        &opts,
        |_, _, _, _| {},
    )
    .unwrap_err();
    assert!(matches!(err, SimError::MaxSteps { .. }), "{err}");
}

/// Robertson's chemical kinetics (Hairer & Wanner II, sec. IV.1, eq. 1.4).
struct Robertson;
impl Rhs for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[2] = 3e7 * y[1] * y[1];
        dy[1] = -dy[0] - dy[2];
    }
}

#[test]
fn robertson_against_published_values() {
    // Reference at t = 40 (Hairer & Wanner II, sec. IV.10, the Robertson problem; also
    // Shampine & Reichelt 1997): y1 = 0.7158271, y2 = 9.185535e-6, y3 = 0.2841637.
    let reference = [0.715_827_1, 9.185_535e-6, 0.284_163_7];
    let opts = RosenbrockOptions::default()
        .with_rtol(1e-8)
        .with_atol(1e-14);
    let mut y = [0.0; 3];
    let stats = rosenbrock_with(
        &mut Robertson,
        &[1.0, 0.0, 0.0],
        &[0.0, 40.0],
        &opts,
        |_, _, _, x| y.copy_from_slice(x),
    )
    .unwrap();
    println!("Robertson at t = 40: {y:?}, {stats:?}");
    for i in 0..3 {
        let rel = (y[i] - reference[i]).abs() / reference[i];
        assert!(rel < 2e-6, "y{}: {} vs {}", i + 1, y[i], reference[i]);
    }
    assert!(stats.accepted < 5000, "{stats:?}");
}

#[test]
fn stiff_linear_loop_matches_exact_foh() {
    // The seed building with a controller whose filters are 1e-7 s fast (poles at -1e7
    // rad/s): FOH is exact; ROS34PW2 must follow it, DP45 could not afford the steps.
    let b = seed_building();
    let (p, phys) = (plant(&b), physical(&b));
    let k = controller_10(2.0, 0.0);
    let k = StateSpace::new(
        Mat::from_fn(10, 10, |i, j| {
            if i >= 5 && (i == j || j + 5 == i) {
                k.a[(i, j)] * 5e5
            } else {
                k.a[(i, j)]
            }
        }),
        k.b.clone(),
        k.c.clone(),
        k.d.clone(),
    )
    .unwrap();
    let cl = plumb_sim::ClosedLoop::new(&p, 5, 5, &phys, Some(&k)).unwrap();
    let sys = cl.system();
    let (ag, dt, _) = el_centro();
    let n = 1001;
    let ag = &ag[..n];
    let exact = lsim(sys, &[ag], dt, None, Hold::Foh, &Recording::States).unwrap();
    let mut rhs = LinearRhs::new(sys, SampledInputs::new(&[ag], dt, 0.0).unwrap()).unwrap();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let mut worst = 0.0_f64;
    let opts = RosenbrockOptions::default()
        .with_rtol(1e-8)
        .with_atol(1e-12);
    let stats = rosenbrock_with(
        &mut rhs,
        &vec![0.0; sys.nstates()],
        &t,
        &opts,
        |_, k, _, x| {
            for i in 0..5 {
                let s = &exact.signals[i];
                worst = worst.max((x[i] - s[k]).abs() / peak(s));
            }
        },
    )
    .unwrap();
    println!("stiff loop (poles to -1e7 rad/s), 10 s: ROS34PW2 vs FOH max |diff| / peak = {worst:.2e}; {stats:?}");
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn integrators_without_options_take_their_default_tolerances() {
    let t_out: Vec<f64> = (0..=20).map(|k| 0.1 * k as f64).collect();
    let run_dp = |opts: Option<&Dopri45Options>| {
        let mut xs = Vec::new();
        let observe = |_: &mut Circle, _: usize, _: f64, x: &[f64]| xs.push(x.to_vec());
        let stats = match opts {
            None => dopri45(&mut Circle, &[1.0, 0.0], &t_out, observe),
            Some(o) => dopri45_with(&mut Circle, &[1.0, 0.0], &t_out, o, observe),
        };
        (stats.unwrap(), xs)
    };
    let plain = run_dp(None);
    assert_eq!(plain, run_dp(Some(&Dopri45Options::default())));
    // rtol 1e-6: the circle to about that; a tighter tolerance takes more steps
    let err = |xs: &[Vec<f64>]| {
        xs.iter()
            .zip(&t_out)
            .map(|(x, t)| (x[0] - t.cos()).hypot(x[1] - t.sin()))
            .fold(0.0, f64::max)
    };
    assert!(err(&plain.1) < 1e-5, "{}", err(&plain.1));
    let tight = run_dp(Some(
        &Dopri45Options::default().with_rtol(1e-10).with_atol(1e-12),
    ));
    assert!(tight.0.accepted > plain.0.accepted && err(&tight.1) < err(&plain.1));
    let run_ros = |opts: Option<&RosenbrockOptions>| {
        let mut xs = Vec::new();
        let observe = |_: &mut Circle, _: usize, _: f64, x: &[f64]| xs.push(x.to_vec());
        let stats = match opts {
            None => rosenbrock(&mut Circle, &[1.0, 0.0], &t_out, observe),
            Some(o) => rosenbrock_with(&mut Circle, &[1.0, 0.0], &t_out, o, observe),
        };
        (stats.unwrap(), xs)
    };
    let plain = run_ros(None);
    assert_eq!(plain, run_ros(Some(&RosenbrockOptions::default())));
    assert!(err(&plain.1) < 1e-4, "{}", err(&plain.1));
}

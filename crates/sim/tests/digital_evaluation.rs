//! A digital controller inside the evaluation loop (plant_10w's controls are named u11..u15): against the exact sampled-data loop
//! (`SampledLoop`) on the linear seed building, against a scalar loop whose samples are known
//! in closed form, with an actuator's dynamics against the recursion of the augmented system
//! (nalgebra's matrix exponential), and on the yielding building in its elastic limit.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use nalgebra::{DMatrix, DVector};
use plumb_lti::{DigitalController, Discretisation, StateSpace};
use plumb_sim::{
    ActuatorModel, BoucWenShape, Device, Disturbance, EvaluationLoop, EvaluationOptions, Histories,
    Integrator, SampledLoop, SampledOptions, SimError,
};

/// Tight tolerances: DP45 at 1e-10, the third-order Rosenbrock method at 1e-9 (its error
/// over the 800 restarts of a sampled run is some 300 times its rtol).
fn tight(integrator: Integrator) -> EvaluationOptions {
    let rosenbrock = integrator == Integrator::Rosenbrock;
    EvaluationOptions::default()
        .with_rtol(if rosenbrock { 1e-9 } else { 1e-10 })
        .with_atol(1e-13)
        .with_integrator(integrator)
}

fn worst_rel(a: &Histories, b: &Histories, names: &[&str]) -> f64 {
    names
        .iter()
        .map(|n| {
            let (x, y) = (a.get(n).unwrap(), b.get(n).unwrap());
            max_diff(x, y) / peak(x)
        })
        .fold(0.0, f64::max)
}

#[test]
fn digital_controllers_in_the_evaluation_loop_match_the_sampled_loop() {
    // The seed building with acceleration feedback (D22 != 0) and a controller feedthrough,
    // Tustin and ZOH, sample times above, at and below the record's step, with delays.
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller(2.0, 0.002));
    let ex = every_channel_driven(801);
    for (t, method, delay) in [
        (0.02, Discretisation::Tustin, 1),
        (0.01, Discretisation::Zoh, 0),
        (0.005, Discretisation::Tustin, 2),
    ] {
        let dc = DigitalController::new(&k, t, method, delay).unwrap();
        let exact = SampledLoop::new(&p, 5, 5, &phys, &dc)
            .unwrap()
            .simulate(&ex, &SampledOptions::default())
            .unwrap();
        let lp = EvaluationLoop::digital(&p, 5, 5, &phys, &dc, vec![Device::ideal(); 5]).unwrap();
        assert!(lp.digital_controller().is_some());
        for integrator in [Integrator::Dopri45, Integrator::Rosenbrock] {
            let run = lp.simulate(&ex, &tight(integrator)).unwrap();
            let h = &run.histories;
            assert_eq!(h.t.len(), exact.t.len(), "outputs at min(T, dt)");
            let e = worst_rel(&exact, h, &["q5", "v2", "a3", "drift1", "F4", "u12", "u15"]);
            println!(
                "T = {t} s ({}, delay {delay}), {}: evaluation loop vs SampledLoop {e:.2e}; {:?}",
                method.name(),
                integrator.name(),
                run.stats
            );
            assert!(e < 1e-6, "{e}");
            // The held desired force is the applied one (ideal, unlimited).
            assert_eq!(h.get("u12").unwrap(), h.get("u12 desired").unwrap());
            // The final state carries the controller's, after its last update.
            assert_eq!(
                h.final_state.len(),
                exact.final_state.len(),
                "[x; xk] for ideal devices"
            );
            let fe = exact
                .final_state
                .iter()
                .zip(&h.final_state)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / exact
                    .final_state
                    .iter()
                    .fold(0.0_f64, |m, v| m.max(v.abs()));
            assert!(fe < 1e-6, "{fe}");
        }
    }
}

/// Scalar plant x' = -a x + b u (w enters nowhere), y = x; physical output x.
fn scalar(a: f64, b: f64) -> (StateSpace, StateSpace) {
    let m = |r, c, v: &[f64]| Mat::from_fn(r, c, |i, j| v[i * c + j]);
    let p = StateSpace::new(
        m(1, 1, &[-a]),
        m(1, 2, &[0.0, b]),
        m(2, 1, &[1.0, 1.0]),
        m(2, 2, &[0.0, 0.0, 0.0, 0.0]),
    )
    .unwrap();
    let phys = StateSpace::new(
        m(1, 1, &[-a]),
        m(1, 2, &[0.0, b]),
        m(1, 1, &[1.0]),
        m(1, 2, &[0.0, 0.0]),
    )
    .unwrap();
    (p, phys)
}

fn static_digital(kk: f64, t: f64, delay: usize) -> DigitalController {
    DigitalController::new(
        &StateSpace::gain(Mat::from_fn(1, 1, |_, _| -kk)).unwrap(),
        t,
        Discretisation::Zoh,
        delay,
    )
    .unwrap()
}

#[test]
fn a_scalar_loop_follows_its_closed_form_between_and_at_the_samples() {
    // u held at -k x_(k-d) over [t_k, t_(k+1)): x(t_k + s) = e^(-a s) x_k + (1 - e^(-a s)) b u_k / a.
    let (a, b, kk, x0) = (2.0, 3.0, 1.5, 0.7);
    let (p, phys) = scalar(a, b);
    let ex = Disturbance::ground(0.01, vec![0.0; 301]);
    for (t, delay) in [(0.05, 0), (0.05, 2), (0.01, 1), (0.0025, 0)] {
        let dc = static_digital(kk, t, delay);
        let lp = EvaluationLoop::digital(&p, 1, 1, &phys, &dc, vec![Device::ideal()]).unwrap();
        let mut opts = tight(Integrator::Dopri45);
        opts.integration.x0 = Some(vec![x0]);
        let run = lp.simulate(&ex, &opts).unwrap();
        let h = &run.histories;
        let (x, u) = (&h.signals[0], &h.signals[1]);
        let step = h.t[1] - h.t[0];
        let per = (t / step).round() as usize;
        // The closed form, sample by sample: the controller reads x_k, its output enters the
        // queue of the delay, the oldest is held.
        let nsamples = (h.t.last().unwrap() / t).round() as usize;
        let mut expect = vec![0.0; h.t.len()];
        let mut held = vec![0.0; h.t.len()];
        let (mut xk, mut queue) = (x0, vec![0.0; delay]);
        let mut worst = 0.0_f64;
        for k in 0..=nsamples {
            queue.push(-kk * xk);
            let uk = queue.remove(0);
            for i in 0..per {
                let j = k * per + i;
                if j >= h.t.len() {
                    break;
                }
                let s = i as f64 * step;
                expect[j] = (-a * s).exp() * xk + (1.0 - (-a * s).exp()) * b * uk / a;
                held[j] = uk;
            }
            xk = (-a * t).exp() * xk + (1.0 - (-a * t).exp()) * b * uk / a;
        }
        for j in 0..h.t.len() {
            worst = worst.max((x[j] - expect[j]).abs() / x0);
            assert!(
                (u[j] - held[j]).abs() <= 1e-9 * kk * x0,
                "t = {}: u {} vs {}",
                h.t[j],
                u[j],
                held[j]
            );
        }
        println!(
            "scalar loop, T = {t} s, delay {delay}: max |x - closed form| / x0 = {worst:.2e}; {:?}",
            run.stats
        );
        assert!(worst < 1e-8, "{worst}");
    }
}

#[test]
fn through_a_first_order_actuator_the_loop_follows_the_augmented_recursion() {
    // x' = -a x + b f, f' = (u - f) / tau with u held: the sampled recursion of the augmented
    // system [x; f] by nalgebra's matrix exponential of [[A, B], [0, 0]] T.
    let (a, b, kk, x0, tau, t) = (2.0, 3.0, 1.5, 0.7, 0.02, 0.05);
    let (p, phys) = scalar(a, b);
    let ex = Disturbance::ground(0.01, vec![0.0; 301]);
    let dc = static_digital(kk, t, 1);
    let device = Device::Actuator {
        model: ActuatorModel::FirstOrder { time_constant: tau },
        capacity: Some(0.5),
    };
    let lp = EvaluationLoop::digital(&p, 1, 1, &phys, &dc, vec![device]).unwrap();
    let mut opts = tight(Integrator::Dopri45);
    opts.integration.x0 = Some(vec![x0]);
    let run = lp.simulate(&ex, &opts).unwrap();
    let h = &run.histories;
    let per = (t / 0.01_f64).round() as usize;
    let big = DMatrix::from_row_slice(
        3,
        3,
        &[-a, b, 0.0, 0.0, -1.0 / tau, 1.0 / tau, 0.0, 0.0, 0.0],
    );
    let step = (&big * 0.01).exp();
    let mut s = DVector::from_vec(vec![x0, 0.0, 0.0]);
    let mut queue = vec![0.0];
    let mut worst = 0.0_f64;
    let mut clipped = false;
    for j in 0..h.t.len() {
        if j % per == 0 {
            queue.push(-kk * s[0]);
            let v: f64 = queue.remove(0);
            // the command clipped at the capacity
            clipped |= v.abs() > 0.5;
            s[2] = v.clamp(-0.5, 0.5);
        }
        worst = worst.max((h.signals[0][j] - s[0]).abs() / x0);
        worst = worst.max((h.signals[1][j] - s[1]).abs() / 0.5);
        s = &step * &s;
    }
    println!(
        "digital loop through a first-order actuator (clipped): max error {worst:.2e}; {:?}",
        run.stats
    );
    assert!(clipped, "the capacity acts");
    assert!(worst < 1e-8, "{worst}");
    // the controller's state is empty (a static gain): the final state is [x; f]
    assert_eq!(h.final_state.len(), 2);
}

#[test]
fn on_the_yielding_building_in_its_elastic_limit_it_is_the_sampled_loop() {
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller(2.0, 0.002));
    let ex = every_channel_driven(601);
    let dc = DigitalController::new(&k, 0.02, Discretisation::Tustin, 1).unwrap();
    let exact = SampledLoop::new(&p, 5, 5, &phys, &dc)
        .unwrap()
        .simulate(&ex, &SampledOptions::default())
        .unwrap();
    let peaks: Vec<f64> = (1..=5)
        .map(|j| exact.peak(&format!("drift{j}")).unwrap())
        .collect();
    let dy: Vec<f64> = peaks.iter().map(|p| 1e4 * p).collect();
    let lp = EvaluationLoop::digital(&p, 5, 5, &phys, &dc, vec![Device::ideal(); 5])
        .unwrap()
        .with_stories(maps(&b, stories(&dy, 0.1, BoucWenShape::default())))
        .unwrap();
    let run = lp.simulate(&ex, &tight(Integrator::Dopri45)).unwrap();
    let e = worst_rel(
        &exact,
        &run.histories,
        &["q5", "drift1", "drift3", "a2", "F1", "u13"],
    );
    println!(
        "digital, yielding building (elastic limit) vs SampledLoop: {e:.2e}; {:?}",
        run.stats
    );
    assert!(e < 1e-6, "{e}");
    // and yielding stories that do yield run too, the controller sampled
    let dy: Vec<f64> = peaks.iter().map(|p| 0.3 * p).collect();
    let lp = EvaluationLoop::digital(&p, 5, 5, &phys, &dc, vec![Device::ideal(); 5])
        .unwrap()
        .with_stories(maps(&b, stories(&dy, 0.1, BoucWenShape::default())))
        .unwrap();
    let run = lp.simulate(&ex, &EvaluationOptions::default()).unwrap();
    assert!(run.hysteretic_energy.iter().all(|&e| e > 0.0));
}

#[test]
fn sample_times_off_the_output_grid_are_refused() {
    let (p, phys) = scalar(2.0, 3.0);
    let ex = Disturbance::ground(0.01, vec![0.0; 11]);
    let lp = EvaluationLoop::digital(
        &p,
        1,
        1,
        &phys,
        &static_digital(1.0, 0.015, 0),
        vec![Device::ideal()],
    )
    .unwrap();
    let err = lp.simulate(&ex, &EvaluationOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::InvalidOption {
                what: "sample_time_s",
                ..
            }
        ),
        "{err}"
    );
}

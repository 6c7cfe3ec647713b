//! The evaluation loop on the seed building (built by hand): ideal devices against the exact
//! linear loop, linear actuators inside the loop against the same actuators appended to the
//! plant (exact FOH), the hydraulic actuator's control-structure interaction against its
//! closed form, capacities, MR dampers under clipped-optimal control, and the typed errors.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    actuated_plant, inter_story_drift, inter_story_velocity, ActuatorModel, ClosedLoop,
    ClosedLoopOptions, Device, Disturbance, EvaluationLoop, EvaluationOptions, HydraulicActuator,
    IntegrationFailure, Integrator, MrDamper, SimError,
};

fn stories() -> Vec<usize> {
    (1..=5).collect()
}

fn with_kinematics(lp: EvaluationLoop) -> EvaluationLoop {
    lp.with_kinematics(
        inter_story_drift(5, &stories()).unwrap(),
        inter_story_velocity(5, &stories()).unwrap(),
    )
    .unwrap()
    .with_unit_newtons(UNIT)
    .unwrap()
}

/// Tight tolerances (the third-order Rosenbrock method one digit looser, for its step count).
fn tight(integrator: Integrator) -> EvaluationOptions {
    let rosenbrock = integrator == Integrator::Rosenbrock;
    EvaluationOptions::default()
        .with_rtol(if rosenbrock { 1e-8 } else { 1e-9 })
        .with_atol(if rosenbrock { 1e-12 } else { 1e-13 })
        .with_integrator(integrator)
}

fn worst_rel(a: &plumb_sim::Histories, b: &plumb_sim::Histories, names: &[&str]) -> f64 {
    names
        .iter()
        .map(|n| {
            let (x, y) = (a.get(n).unwrap(), b.get(n).unwrap());
            max_diff(x, y) / peak(x)
        })
        .fold(0.0, f64::max)
}

#[test]
fn ideal_devices_match_the_exact_loop() {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.002));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1501].to_vec());
    let lin = linear_run(&p, &phys, &k, &ex);
    // D22 != 0 and Dk != 0: the ideal channels solve u = Ck xk + Dk (C2 x + D22 u) by iteration.
    let lp = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5]).unwrap();
    for integrator in [Integrator::Dopri45, Integrator::Rosenbrock] {
        let run = lp.simulate(&ex, &tight(integrator)).unwrap();
        let e = worst_rel(
            &lin,
            &run.histories,
            &["q5", "v1", "a5", "drift1", "F1", "u3"],
        );
        println!(
            "ideal devices, {}: max |diff| / peak vs exact FOH = {e:.2e}; {:?}",
            integrator.name(),
            run.stats
        );
        assert!(e < 1e-6, "{e}");
        assert_eq!(run.integrator, integrator);
        assert_eq!(run.devices, vec!["ideal"; 5]);
        // Desired = applied for an unlimited ideal actuator (to the loop's iteration).
        let (u, d) = (
            run.histories.get("u2").unwrap(),
            run.histories.get("u2 desired").unwrap(),
        );
        assert!(max_diff(u, d) <= 1e-12 * peak(u));
    }
}

fn actuators() -> Vec<ActuatorModel> {
    let h = HydraulicActuator::sized(2e6, 0.5).unwrap();
    vec![
        ActuatorModel::FirstOrder {
            time_constant: 0.01,
        },
        ActuatorModel::HydraulicLinear(h.clone()),
        ActuatorModel::Ideal,
        ActuatorModel::FirstOrder {
            time_constant: 0.02,
        },
        ActuatorModel::HydraulicLinear(h),
    ]
}

#[test]
fn linear_actuators_in_the_loop_match_the_augmented_plant() {
    // The plant with sensor noise and force channels on the displacement rows (they enter
    // the velocity across the hydraulic actuators), all driven.
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller(2.0, 0.0));
    let ex = every_channel_driven(1501);
    let disp = inter_story_drift(5, &stories()).unwrap();
    let vel = inter_story_velocity(5, &stories()).unwrap();
    let (pa, physa) =
        actuated_plant(&p, 5, 5, &phys, &actuators(), Some((&disp, &vel)), UNIT).unwrap();
    // 10 plant states; first-order 1, hydraulic 2, ideal 0, first-order 1, hydraulic 2.
    assert_eq!(pa.nstates(), 16);
    let exact = ClosedLoop::new(&pa, 5, 5, &physa, Some(&k))
        .unwrap()
        .simulate(&ex, &ClosedLoopOptions::default())
        .unwrap();
    let devices = actuators()
        .into_iter()
        .map(|model| Device::Actuator {
            model,
            capacity: None,
        })
        .collect();
    let lp = with_kinematics(EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), devices).unwrap());
    for integrator in [Integrator::Dopri45, Integrator::Rosenbrock] {
        let run = lp.simulate(&ex, &tight(integrator)).unwrap();
        // The applied forces are the physical outputs F1..F5 in both.
        let e = worst_rel(
            &exact,
            &run.histories,
            &["q5", "drift1", "a3", "F1", "F2", "F4", "F5"],
        );
        println!(
            "first-order + hydraulic actuators, {}: nonlinear loop vs augmented exact FOH: {e:.2e}; {:?}",
            integrator.name(),
            run.stats
        );
        assert!(e < 1e-6, "{e}");
        assert_eq!(
            run.devices,
            vec![
                "first_order",
                "hydraulic_linear",
                "ideal",
                "first_order",
                "hydraulic_linear"
            ]
        );
    }
    // The actuators lag: the applied force differs from the command (the controls u).
    let lag = max_diff(
        exact.get("F1").unwrap(),
        &exact
            .get("u11")
            .unwrap()
            .iter()
            .map(|u| u * UNIT)
            .collect::<Vec<_>>(),
    );
    assert!(lag > 1e-3 * peak(exact.get("F1").unwrap()));
}

/// SDOF structure (m, k, no damping) with one actuator (unit 1 N): plant w = ground, u = force,
/// z = q, y = q; physical outputs [q; q'; acc; drift; force].
fn sdof(m: f64, kk: f64) -> (StateSpace, StateSpace) {
    let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-kk / m, 0.0]][i][j]);
    let b = Mat::from_fn(2, 2, |i, j| [[0.0, 0.0], [-1.0, 1.0 / m]][i][j]);
    let c = Mat::from_fn(2, 2, |i, j| [[1.0, 0.0], [1.0, 0.0]][i][j]);
    let p = StateSpace::new(a.clone(), b.clone(), c, Mat::zeros(2, 2)).unwrap();
    let pc = Mat::from_fn(5, 2, |i, j| match i {
        0 | 3 => (j == 0) as u8 as f64,
        1 => (j == 1) as u8 as f64,
        2 => a[(1, j)],
        _ => 0.0,
    });
    let pd = Mat::from_fn(5, 2, |i, j| match (i, j) {
        (2, 1) => 1.0 / m,
        (4, 1) => 1.0,
        _ => 0.0,
    });
    let phys = StateSpace::new(a, b, pc, pd).unwrap();
    (p, phys)
}

#[test]
fn hydraulic_actuator_cannot_push_at_the_structure_resonance() {
    // Dyke et al. (1995): through the natural velocity feedback the transfer function from
    // command to actuator force has zeros at the structure's poles. With no damping the
    // force vanishes at the natural frequency; an actuator without the feedback (first order)
    // has no such zero.
    let (m, kk): (f64, f64) = (2e5, 1e8);
    let wn = (kk / m).sqrt();
    let (p, phys) = sdof(m, kk);
    let disp = Mat::from_fn(1, 2, |_, j| (j == 0) as u8 as f64);
    let vel = Mat::from_fn(1, 2, |_, j| j as f64);
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let gain = |model: ActuatorModel, w: f64| {
        let (_, physa) =
            actuated_plant(&p, 1, 1, &phys, &[model], Some((&disp, &vel)), 1.0).unwrap();
        physa.freqresp(w).unwrap()[(4, 1)].norm()
    };
    let hyd = |w| gain(ActuatorModel::HydraulicLinear(h.clone()), w);
    let fo = |w| {
        gain(
            ActuatorModel::FirstOrder {
                time_constant: h.valve_time_constant,
            },
            w,
        )
    };
    // w_n itself is a pole of the actuated plant's state matrix (the undamped mode), which
    // the force channel's zero cancels: there |f / u_cmd| vanishes linearly in w - w_n
    let near = |e: f64| hyd(wn * (1.0 + e));
    println!(
        "|f / u_cmd| at w_n (1 + 1e-8) = {:.2} rad/s: hydraulic {:.2e}, first order {:.3}; at 0.5 w_n: {:.3} / {:.3}",
        wn * (1.0 + 1e-8),
        near(1e-8),
        fo(wn * (1.0 + 1e-8)),
        hyd(0.5 * wn),
        fo(0.5 * wn)
    );
    for e in [1e-6, 1e-8, -1e-8] {
        assert!(near(e) < 10.0 * e.abs(), "{e}: {}", near(e));
    }
    let slope = |e: f64| near(e) / e.abs();
    assert!((slope(1e-6) - slope(1e-8)).abs() < 1e-3 * slope(1e-8));
    assert!(fo(wn * (1.0 + 1e-8)) > 0.9);
    assert!(hyd(0.5 * wn) > 0.1);
    // Static gain 1 (no leakage): the inner force loop tracks a constant command.
    assert!((hyd(1e-6 * wn) - 1.0).abs() < 1e-6);
    // The sizing rule: blocked-piston poles at (-1 +- i) / (2 tau_v).
    let (aa, _, _) = ActuatorModel::HydraulicLinear(h.clone())
        .state_space(1.0)
        .unwrap();
    let poles = StateSpace::new(aa, Mat::zeros(2, 1), Mat::zeros(1, 2), Mat::zeros(1, 1))
        .unwrap()
        .poles()
        .unwrap();
    let expect = 1.0 / (2.0 * h.valve_time_constant);
    for p in poles {
        assert!(
            (p.re + expect).abs() < 1e-9 * expect && (p.im.abs() - expect).abs() < 1e-9 * expect
        );
    }
}

#[test]
fn capacities_bound_the_forces() {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.002));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1001].to_vec());
    let lin = linear_run(&p, &phys, &k, &ex);
    let cap: Vec<f64> = (1..=5)
        .map(|j| 0.5 * lin.peak(&format!("u{j}")).unwrap())
        .collect();
    let devices: Vec<Device> = (0..5)
        .map(|j| Device::Actuator {
            model: if j % 2 == 0 {
                ActuatorModel::Ideal
            } else {
                ActuatorModel::FirstOrder {
                    time_constant: 0.01,
                }
            },
            capacity: Some(cap[j]),
        })
        .collect();
    let run = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), devices)
        .unwrap()
        .with_unit_newtons(UNIT)
        .unwrap()
        .simulate(&ex, &EvaluationOptions::default())
        .unwrap();
    for (c, cap) in run.capacities_n.iter().zip(&cap) {
        assert_eq!(*c, Some(cap * UNIT));
    }
    for j in 0..5 {
        let u = run.histories.get(&format!("u{}", j + 1)).unwrap();
        let d = run.histories.get(&format!("u{} desired", j + 1)).unwrap();
        // A first-order actuator never overshoots its clipped command.
        assert!(peak(u) <= cap[j] * (1.0 + 1e-9), "story {}", j + 1);
        assert!(peak(d) > cap[j]);
        if j % 2 == 0 {
            assert!(peak(u) >= cap[j] * (1.0 - 1e-12), "capacity reached");
        }
    }
}

#[test]
fn mr_dampers_under_clipped_optimal_control() {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1001].to_vec());
    let damper = MrDamper::spencer_1997().scaled(100.0);
    let vmax = damper.v_max;
    let lp = with_kinematics(
        EvaluationLoop::new(
            &p,
            5,
            5,
            &phys,
            Some(&k),
            vec![Device::MrDamper(damper.clone()); 5],
        )
        .unwrap(),
    )
    .with_control_unit("MN");
    // At rest the dampers push on nothing: the accumulator preload k1 x0 is removed.
    let rest = Disturbance::ground(dt, vec![0.0; 101]);
    let still = lp.simulate(&rest, &EvaluationOptions::default()).unwrap();
    assert!(still.histories.signals.iter().flatten().all(|v| *v == 0.0));
    let run = lp.simulate(&ex, &EvaluationOptions::default()).unwrap();
    let h = &run.histories;
    println!(
        "MR dampers (x100), 10 s: {:?} [{}]",
        run.stats,
        run.integrator.name()
    );
    assert_eq!(run.devices, vec!["mr_damper"; 5]);
    assert_eq!(run.capacities_n, vec![None; 5]);
    let mut switched = 0;
    for j in 1..=5 {
        let cmd = h.get(&format!("u{j} command voltage")).unwrap();
        let volt = h.get(&format!("u{j} voltage")).unwrap();
        for kk in 0..h.len() {
            assert!(cmd[kk] == 0.0 || cmd[kk] == vmax);
            assert!((-1e-9..=vmax + 1e-9).contains(&volt[kk]));
        }
        switched += cmd.windows(2).filter(|w| w[0] != w[1]).count();
        // Over the run the dampers take energy out of the structure: the work of the
        // applied force on the story's relative motion is negative.
        let u = h.get(&format!("u{j}")).unwrap();
        let v = h.get(&format!("v{j}")).unwrap();
        let vb = if j > 1 {
            h.get(&format!("v{}", j - 1)).unwrap().to_vec()
        } else {
            vec![0.0; u.len()]
        };
        let work: f64 = (1..u.len())
            .map(|kk| {
                0.5 * dt * UNIT * (u[kk] * (v[kk] - vb[kk]) + u[kk - 1] * (v[kk - 1] - vb[kk - 1]))
            })
            .sum();
        println!("story {j}: work of the damper on the structure {work:.3e} J");
        assert!(work < 0.0);
    }
    assert!(switched > 50, "the voltage switches ({switched} times)");
    // And they reduce the uncontrolled building's drift.
    let unc = ClosedLoop::new(&p, 5, 5, &phys, None)
        .unwrap()
        .simulate(&ex, &ClosedLoopOptions::default())
        .unwrap();
    assert!(h.peak("drift1").unwrap() < unc.peak("drift1").unwrap());
}

#[test]
fn failures_name_the_run_time_and_state() {
    let b = seed_building();
    let (p, phys) = (plant(&b), physical(&b));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1001].to_vec());
    // Negative velocity feedback turned positive: the loop diverges.
    let k_unstable = controller(-40.0, 0.0);
    for (k, integrator) in [
        (&k_unstable, Integrator::Dopri45),
        (&k_unstable, Integrator::Rosenbrock),
    ] {
        let lp = EvaluationLoop::new(&p, 5, 5, &phys, Some(k), vec![Device::ideal(); 5])
            .unwrap()
            .with_state_names(
                (1..=5)
                    .map(|i| format!("q{i}"))
                    .chain((1..=5).map(|i| format!("dq{i}")))
                    .collect(),
            )
            .unwrap();
        let mut opts = EvaluationOptions::default()
            .with_label("unstable / elcentro")
            .with_integrator(integrator);
        opts.integration.divergence_bound = Some(1.0);
        let err = lp.simulate(&ex, &opts).unwrap_err();
        println!("{err}");
        match err {
            SimError::Integration {
                run,
                failure,
                time,
                state,
                value,
                ..
            } => {
                assert_eq!(run, "unstable / elcentro");
                assert_eq!(failure, IntegrationFailure::Diverged);
                assert!(time > 0.0 && time < 10.0);
                assert!(!state.is_empty() && state != "(none)");
                assert!(value.abs() > 1.0 || !value.is_finite());
            }
            e => panic!("expected an integration failure, got {e}"),
        }
    }
    // A controller pole at -1e9 rad/s with the explicit method: stiff, named as such.
    let fast = StateSpace::new(
        Mat::from_fn(1, 1, |_, _| -1e9),
        Mat::from_fn(1, 5, |_, _| 1e9),
        Mat::from_fn(5, 1, |_, _| -1e-3),
        Mat::zeros(5, 5),
    )
    .unwrap();
    let mut opts = EvaluationOptions::default()
        .with_label("fast")
        .with_integrator(Integrator::Dopri45);
    opts.integration.max_steps = 200_000;
    let err = EvaluationLoop::new(&p, 5, 5, &phys, Some(&fast), vec![Device::ideal(); 5])
        .unwrap()
        .simulate(&ex, &opts)
        .unwrap_err();
    println!("{err}");
    assert!(
        matches!(&err, SimError::Integration { failure: IntegrationFailure::Stiff, run, state, .. } if run == "fast" && state == "controller x1"),
        "{err}"
    );
    // The automatic choice switches to the Rosenbrock method and finishes.
    let run = EvaluationLoop::new(&p, 5, 5, &phys, Some(&fast), vec![Device::ideal(); 5])
        .unwrap()
        .simulate(&ex, &EvaluationOptions::default())
        .unwrap();
    assert_eq!(run.integrator, Integrator::Rosenbrock);
    println!(
        "controller pole at -1e9 rad/s, auto: {:?} [{}]",
        run.stats,
        run.integrator.name()
    );
}

#[test]
fn bad_set_ups_are_typed_errors() {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..101].to_vec());
    // Wrong number of devices.
    assert!(matches!(
        EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 4]),
        Err(SimError::InvalidOption {
            what: "devices",
            ..
        })
    ));
    // A capacity that is not positive.
    let dev = Device::Actuator {
        model: ActuatorModel::Ideal,
        capacity: Some(-1.0),
    };
    assert!(EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![dev; 5]).is_err());
    // A bad time constant.
    let dev = Device::Actuator {
        model: ActuatorModel::FirstOrder { time_constant: 0.0 },
        capacity: None,
    };
    assert!(EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![dev; 5]).is_err());
    // An MR damper without the kinematics across it.
    let lp = EvaluationLoop::new(
        &p,
        5,
        5,
        &phys,
        Some(&k),
        vec![Device::MrDamper(MrDamper::spencer_1997()); 5],
    )
    .unwrap();
    let err = lp.simulate(&ex, &EvaluationOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            SimError::InvalidOption {
                what: "device kinematics",
                ..
            }
        ),
        "{err}"
    );
    // Kinematics of the wrong shape.
    assert!(lp
        .with_kinematics(Mat::zeros(5, 9), Mat::zeros(5, 10))
        .is_err());
}

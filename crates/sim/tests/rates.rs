//! What the power criterion and the recorded measurements need from a run, against
//! independent computations: the story drift rates `drift x'` (differences of the recorded
//! drifts, and the closed form `v_j - v_(j-1) + f_j - f_(j-1)` where an input enters the
//! displacement rows), the devices' actual forces, and the measurements y through actuator
//! dynamics (the exact augmented plant) and on the yielding building (differences of the
//! recorded velocities).
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use plumb_sim::{
    actuated_plant, inter_story_drift, inter_story_velocity, ActuatorModel, BoucWenShape,
    ClosedLoop, ClosedLoopOptions, Device, Disturbance, EvaluationLoop, EvaluationOptions,
    ForceLaw, Histories, HydraulicActuator, Integrator, NonlinearClosedLoop, NonlinearOptions,
};

fn drift_map() -> Mat<f64> {
    inter_story_drift(5, &[1, 2, 3, 4, 5]).unwrap()
}

fn rate_names() -> Vec<String> {
    (1..=5).map(|j| format!("drift_rate_story{j}")).collect()
}

/// The derivative at sample k by the fourth-order central difference (error h^4 x^(5) / 30).
fn diff4(x: &[f64], k: usize, h: f64) -> f64 {
    (-x[k + 2] + 8.0 * x[k + 1] - 8.0 * x[k - 1] + x[k - 2]) / (12.0 * h)
}

fn tight() -> EvaluationOptions {
    EvaluationOptions::default()
        .with_rtol(1e-10)
        .with_atol(1e-13)
        .with_integrator(Integrator::Dopri45)
}

/// max over stories and samples of |a - b| / peak(a).
fn worst(a: &Histories, b: &Histories, names: &[String]) -> f64 {
    names
        .iter()
        .map(|n| {
            let (x, y) = (a.get(n).unwrap(), b.get(n).unwrap());
            max_diff(x, y) / peak(x)
        })
        .fold(0.0, f64::max)
}

#[test]
fn drift_rates_count_the_inputs_on_the_displacement_rows() {
    // plant_10w: w channels 6..9 enter the displacement rows of floors 1..4 (the seed's f
    // through Bf), each a sine 0.02 sin((5 + j) t) in every_channel_driven: the drift rate is
    // v_j - v_(j-1) + f_j - f_(j-1), not the difference of the floor velocities.
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller(2.0, 0.0));
    let refine = 20;
    let ex = every_channel_driven(501);
    let exact = ClosedLoop::new(&p, 5, 5, &phys, Some(&k))
        .unwrap()
        .with_rates(drift_map(), rate_names(), "m/s")
        .unwrap();
    let mut o = ClosedLoopOptions::default();
    o.refine = refine;
    let lin = exact.simulate(&ex, &o).unwrap();
    let unit = lin.units[lin.index("drift_rate_story1").unwrap()].clone();
    assert_eq!(unit, "m/s");
    // The closed form, f at the run's times (linear between the record's samples).
    let dt = ex.dt / refine as f64;
    let f = |floor: usize, t: f64| -> f64 {
        if floor == 0 || floor == 5 {
            return 0.0;
        }
        let ch = &ex.channels[5 + floor - 1].1; // channel index 5 + floor
        let s = t / ex.dt;
        let i = (s.floor() as usize).min(ch.len() - 2);
        ch[i] + (s - i as f64) * (ch[i + 1] - ch[i])
    };
    let mut e_closed = 0.0_f64;
    let mut gap = 0.0_f64;
    for j in 1..=5 {
        let r = lin.get(&format!("drift_rate_story{j}")).unwrap();
        let v = lin.get(&format!("v{j}")).unwrap();
        let vb = if j > 1 {
            lin.get(&format!("v{}", j - 1)).unwrap().to_vec()
        } else {
            vec![0.0; r.len()]
        };
        for kk in 0..r.len() {
            let t = kk as f64 * dt;
            let closed = v[kk] - vb[kk] + f(j, t) - f(j - 1, t);
            e_closed = e_closed.max((r[kk] - closed).abs() / peak(r));
            gap = gap.max((r[kk] - (v[kk] - vb[kk])).abs() / peak(r));
        }
    }
    // Fourth-order central differences of the recorded drift inside each linear piece of
    // the inputs (their kinks make the rate itself kink at the record's samples).
    let mut e_diff = 0.0_f64;
    for j in 1..=5 {
        let d = lin.get(&format!("drift{j}")).unwrap();
        let r = lin.get(&format!("drift_rate_story{j}")).unwrap();
        for kk in 2..d.len() - 2 {
            if (2..=refine - 2).contains(&(kk % refine)) {
                e_diff = e_diff.max((diff4(d, kk, dt) - r[kk]).abs() / peak(r));
            }
        }
    }
    println!(
        "exact loop: drift rate vs closed form {e_closed:.2e}, vs central differences {e_diff:.2e}; velocity difference misses {gap:.2e} of the peak"
    );
    assert!(e_closed < 1e-12, "{e_closed}");
    assert!(e_diff < 1e-7, "{e_diff}");
    assert!(gap > 0.1, "f matters here: {gap}");

    // The evaluation loop (ideal devices) records the same rates, to its tolerance.
    let ev = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5])
        .unwrap()
        .with_rates(drift_map(), rate_names(), "m/s")
        .unwrap();
    let mut eo = tight();
    eo.integration.refine = refine;
    let run = ev.simulate(&ex, &eo).unwrap();
    let e = worst(&lin, &run.histories, &rate_names());
    println!("evaluation loop vs exact: drift rates {e:.2e}");
    assert!(e < 1e-7, "{e}");
    assert_eq!(
        run.histories.units[run.histories.index("drift_rate_story3").unwrap()],
        "m/s"
    );
    // and so does the nonlinear loop (here with the linear law), with y on request
    let nl = NonlinearClosedLoop::new(&p, 5, 5, &phys, Some(&k), ForceLaw::Linear)
        .unwrap()
        .with_rates(drift_map(), rate_names(), "m/s")
        .unwrap();
    let mut no = NonlinearOptions::default()
        .with_rtol(1e-10)
        .with_atol(1e-13);
    no.integration.refine = refine;
    no.integration.record_measurements = true;
    let run = nl.simulate(&ex, &no).unwrap();
    let e = worst(&lin, &run.histories, &rate_names());
    println!("nonlinear loop (linear law) vs exact: drift rates {e:.2e}");
    assert!(e < 1e-7, "{e}");
    assert!(run.histories.index("acc3").is_some());
}

fn linear_actuators() -> Vec<ActuatorModel> {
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
fn through_actuator_dynamics_y_and_the_rates_see_the_actual_forces() {
    // The exact reference: the actuators appended to the plant (the applied forces are
    // states, y = C2 x + D21 w + D22 f), simulated exactly (FOH).
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller(2.0, 0.0));
    let ex = every_channel_driven(1001);
    let disp = drift_map();
    let vel = inter_story_velocity(5, &[1, 2, 3, 4, 5]).unwrap();
    let (pa, physa) = actuated_plant(
        &p,
        5,
        5,
        &phys,
        &linear_actuators(),
        Some((&disp, &vel)),
        UNIT,
    )
    .unwrap();
    let na = pa.nstates();
    let map_a = Mat::from_fn(5, na, |i, j| if j < 10 { disp[(i, j)] } else { 0.0 });
    let mut o = ClosedLoopOptions::default();
    o.record_measurements = true;
    let exact = ClosedLoop::new(&pa, 5, 5, &physa, Some(&k))
        .unwrap()
        .with_rates(map_a, rate_names(), "m/s")
        .unwrap()
        .simulate(&ex, &o)
        .unwrap();
    let devices = linear_actuators()
        .into_iter()
        .map(|model| Device::Actuator {
            model,
            capacity: None,
        })
        .collect();
    let lp = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), devices)
        .unwrap()
        .with_kinematics(disp.clone(), vel)
        .unwrap()
        .with_unit_newtons(UNIT)
        .unwrap()
        .with_rates(disp, rate_names(), "m/s")
        .unwrap();
    let run = lp
        .simulate(&ex, &tight().with_record_measurements(true))
        .unwrap();
    let h = &run.histories;
    let y: Vec<String> = (1..=5).map(|i| format!("acc{i}")).collect();
    let forces: Vec<String> = (1..=5).map(|i| format!("F{i}")).collect();
    let (ey, er, ef) = (
        worst(&exact, h, &y),
        worst(&exact, h, &rate_names()),
        worst(&exact, h, &forces),
    );
    // y as it was recorded before: D22 times the commanded (desired) forces
    let mut commanded = 0.0_f64;
    for i in 1..=5 {
        let yi = h.get(&format!("acc{i}")).unwrap();
        let mut alt = yi.to_vec();
        for j in 1..=5 {
            let d22 = p.d[(10 + i - 1, 10 + j - 1)];
            let (u, ud) = (
                h.get(&format!("u{}", 10 + j)).unwrap(),
                h.get(&format!("u{} desired", 10 + j)).unwrap(),
            );
            for kk in 0..alt.len() {
                alt[kk] += d22 * (ud[kk] - u[kk]);
            }
        }
        commanded = commanded.max(max_diff(yi, &alt) / peak(yi));
    }
    println!(
        "actuator dynamics, evaluation loop vs augmented exact: y {ey:.2e}, drift rates {er:.2e}, forces {ef:.2e}; y from the commanded forces would be off by {commanded:.2e}"
    );
    assert!(ey < 1e-6 && er < 1e-6 && ef < 1e-6, "{ey} {er} {ef}");
    assert!(commanded > 1e-2, "{commanded}");
}

#[test]
fn on_the_yielding_building_y_carries_the_story_forces() {
    // y = absolute accelerations (no noise driven): their central differences of the
    // recorded floor velocities plus the ground acceleration, inside each linear piece of
    // the record.
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..801].iter().map(|a| 3.0 * a).collect());
    let dy = [0.004; 5];
    let refine = 20;
    let lp = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5])
        .unwrap()
        .with_stories(maps(&b, stories(&dy, 0.1, BoucWenShape::default())))
        .unwrap();
    let mut o = tight().with_record_measurements(true);
    o.integration.refine = refine;
    let run = lp.simulate(&ex, &o).unwrap();
    let h = &run.histories;
    assert!(h.peak("drift1").unwrap() > 2.0 * dy[0], "the stories yield");
    let hh = dt / refine as f64;
    let mut e = 0.0_f64;
    for i in 1..=5 {
        let (y, v) = (
            h.get(&format!("acc{i}")).unwrap(),
            h.get(&format!("v{i}")).unwrap(),
        );
        for kk in 2..y.len() - 2 {
            if (2..=refine - 2).contains(&(kk % refine)) {
                let t = kk as f64 * hh;
                let s = t / dt;
                let j = s.floor() as usize;
                let g = ex.ground[j] + (s - j as f64) * (ex.ground[j + 1] - ex.ground[j]);
                let acc = diff4(v, kk, hh) + g;
                e = e.max((acc - y[kk]).abs() / peak(y));
            }
        }
    }
    // y rebuilt from the recorded state and forces with the linear plant's C2 x + D21 w +
    // D22 u (elastic story forces), as the application did: off where the stories yield.
    let mut linear = 0.0_f64;
    for i in 0..5 {
        let y = h.get(&format!("acc{}", i + 1)).unwrap();
        for kk in 0..y.len() {
            let mut r = 0.0;
            for j in 0..5 {
                r += p.c[(10 + i, j)] * h.get(&format!("q{}", j + 1)).unwrap()[kk];
                r += p.c[(10 + i, 5 + j)] * h.get(&format!("v{}", j + 1)).unwrap()[kk];
                r += p.d[(10 + i, 1 + j)] * h.get(&format!("u{}", j + 1)).unwrap()[kk];
            }
            linear = linear.max((r - y[kk]).abs() / peak(y));
        }
    }
    println!(
        "yielding building: recorded y vs differences of the velocities {e:.2e}; the linear plant's y would be off by {linear:.2e}"
    );
    // the Bouc-Wen forces kink at every velocity reversal, which the differences straddle:
    // 1e-5 is seen, at h = 5e-4 s
    assert!(e < 1e-4, "{e}");
    assert!(linear > 1e-2, "{linear}");
}

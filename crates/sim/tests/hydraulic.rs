//! The nonlinear servo-hydraulic actuator (Merritt's orifice flow, valve saturation, the
//! supply-pressure bound) against closed forms: the blocked piston's pressure build-up at full
//! valve opening and its static force limit (with and without leakage), the free piston's
//! velocity at full opening (the rated flow over the area, and under a viscous load), the
//! force bound under a drive far beyond the capacity, and the linearised model at small
//! amplitude.

mod common;

use common::{max_diff, peak};
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    actuated_plant, dopri45_with, ActuatorModel, Device, Disturbance, Dopri45Options,
    EvaluationLoop, EvaluationOptions, HydraulicActuator, Rhs, SimError, RETURN_PRESSURE,
    SUPPLY_PRESSURE,
};

/// The actuator alone, its piston's velocity a function of its force (`velocity(f)`).
struct Alone<'a, V: Fn(f64) -> f64> {
    h: &'a HydraulicActuator,
    command: f64,
    velocity: V,
}

impl<V: Fn(f64) -> f64> Rhs for Alone<'_, V> {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let v = (self.velocity)(x[1]);
        let r = self.h.rates([x[0], x[1]], self.command, v);
        dx.copy_from_slice(&r);
    }
}

fn run_alone<V: Fn(f64) -> f64>(
    h: &HydraulicActuator,
    command: f64,
    velocity: V,
    t: &[f64],
) -> Vec<[f64; 2]> {
    let mut rhs = Alone {
        h,
        command,
        velocity,
    };
    let mut out = vec![[0.0; 2]; t.len()];
    let opts = Dopri45Options::default().with_rtol(1e-10).with_atol(1e-12);
    dopri45_with(&mut rhs, &[0.0, 0.0], t, &opts, |_, k, _, x| {
        out[k] = [x[0], x[1]]
    })
    .unwrap();
    out
}

#[test]
fn the_sizing_rule() {
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let area = 1e6 / SUPPLY_PRESSURE;
    assert!((h.piston_area - area).abs() <= 1e-15 * area);
    let f_max = (SUPPLY_PRESSURE - RETURN_PRESSURE) * area;
    assert!((h.max_force() - f_max).abs() <= 1e-9 * f_max);
    assert!(h.max_force() < h.supply_pressure * h.piston_area);
    assert!((h.rated_velocity() - 0.5).abs() <= 1e-15);
    assert_eq!(ActuatorModel::Hydraulic(h.clone()).name(), "hydraulic");
    assert_eq!(
        ActuatorModel::HydraulicLinear(h.clone()).name(),
        "hydraulic_linear"
    );
    assert!(!ActuatorModel::Hydraulic(h.clone()).is_linear());
    assert!(ActuatorModel::Hydraulic(h.clone())
        .state_space(1.0)
        .is_none());
    assert!(h.clone().with_pressures(1e7, 2e7).is_err());
    assert!(h.clone().with_rated_flow(0.0).is_err());
    // The nonlinear actuator cannot be appended to a plant for the exact linear simulation.
    let (p, phys) = driven_mass(2e5, 0.0, 1e8);
    let kin = Mat::from_fn(1, 2, |_, j| j as f64);
    let err = actuated_plant(
        &p,
        1,
        1,
        &phys,
        &[ActuatorModel::Hydraulic(h.clone())],
        Some((&kin, &kin)),
        1.0,
    )
    .unwrap_err();
    assert!(
        matches!(
            err,
            SimError::InvalidOption {
                what: "actuators",
                ..
            }
        ),
        "{err}"
    );
    assert!(actuated_plant(
        &p,
        1,
        1,
        &phys,
        &[ActuatorModel::HydraulicLinear(h)],
        Some((&kin, &kin)),
        1.0
    )
    .is_ok());
}

#[test]
fn a_blocked_piston_builds_its_pressure_up_to_the_supply() {
    // x_p' = 0, the valve driven fully open (command 100 times the force bound): the spool
    // follows v_v = v_max (1 - e^(-t / tau_v)), and with y = 1 - f / F (F = (p_s - p_r) A)
    //   y' = -(k_h / F) v_v sqrt(y)  =>  sqrt(y) = 1 - k_h v_max / (2 F) (t - tau_v (1 - e^(-t / tau_v)))
    // until y = 0: the force stalls at F, the supply differential times the area.
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let (f, vmax, tau, kh) = (
        h.max_force(),
        h.rated_velocity(),
        h.valve_time_constant,
        h.oil_stiffness,
    );
    let t: Vec<f64> = (0..=400).map(|k| k as f64 * 1e-4).collect();
    let out = run_alone(&h, 100.0 * f, |_| 0.0, &t);
    let mut worst = 0.0_f64;
    let mut stalled = None;
    for (k, &tk) in t.iter().enumerate() {
        let s = (1.0 - kh * vmax / (2.0 * f) * (tk - tau * (1.0 - (-tk / tau).exp()))).max(0.0);
        let exact = f * (1.0 - s * s);
        worst = worst.max((out[k][1] - exact).abs() / f);
        let vv = vmax * (1.0 - (-tk / tau).exp());
        assert!(
            (out[k][0] - vv).abs() <= 1e-8 * vmax,
            "t = {tk}: valve {}",
            out[k][0]
        );
        if s == 0.0 && stalled.is_none() {
            stalled = Some(tk);
        }
        // the state may step past the bound by the integrator's error (the force applied is
        // held to it)
        assert!(
            out[k][1] <= f * (1.0 + 1e-9),
            "t = {tk}: {} above the bound {f}",
            out[k][1]
        );
    }
    let stalled = stalled.expect("the piston stalls within 40 ms");
    println!(
        "blocked piston: stall force {f:.6e} N reached at {stalled:.4} s; max |f - closed form| / F = {worst:.2e}"
    );
    // the integrator's tolerance 1e-10, more where sqrt(y) meets zero (its slope is infinite)
    assert!(worst < 1e-7, "{worst}");
    assert!((out.last().unwrap()[1] - f).abs() <= 1e-9 * f);
}

#[test]
fn leakage_lowers_the_static_force_limit_to_its_closed_form() {
    // At stall the valve's flow through the opened valve feeds the leakage:
    // k_h v_max sqrt(1 - f / F) = lambda f  =>  s = sqrt(1 - f / F) solves
    // lambda F s^2 + k_h v_max s - lambda F = 0.
    let mut h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    h.leakage_rate = 20.0;
    let (f, vmax, kh, lam) = (h.max_force(), h.rated_velocity(), h.oil_stiffness, 20.0);
    let s = (-kh * vmax + ((kh * vmax).powi(2) + 4.0 * (lam * f).powi(2)).sqrt()) / (2.0 * lam * f);
    let exact = f * (1.0 - s * s);
    let t: Vec<f64> = (0..=200).map(|k| k as f64 * 5e-3).collect();
    let out = run_alone(&h, 100.0 * f, |_| 0.0, &t);
    let got = out.last().unwrap()[1];
    println!(
        "leaking blocked piston: static force {got:.9e} N, closed form {exact:.9e} N ({:.4} F)",
        exact / f
    );
    assert!((got - exact).abs() <= 1e-8 * f, "{got} vs {exact}");
    assert!(exact < 0.999 * f);
}

#[test]
fn a_free_piston_at_full_opening_moves_at_the_rated_flow_over_its_area() {
    // A massless viscous load, x_p' = f / c, at full opening: steady v = v_max sqrt(1 - c v / F),
    // v = (-(v_max^2 c / F) + sqrt((v_max^2 c / F)^2 + 4 v_max^2)) / 2; no load (c -> 0): v_max.
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let (f, vmax) = (h.max_force(), h.rated_velocity());
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
    for ratio in [1e-3, 0.5, 2.0] {
        // c v_max / F = ratio
        let c = ratio * f / vmax;
        let out = run_alone(&h, 100.0 * f, |force| force / c, &t);
        let q = vmax * vmax * c / f;
        let exact = (-q + (q * q + 4.0 * vmax * vmax).sqrt()) / 2.0;
        let v = out.last().unwrap()[1] / c;
        println!("viscous load c v_max / F = {ratio}: piston velocity {v:.9} m/s, closed form {exact:.9} m/s (v_max {vmax})");
        assert!((v - exact).abs() <= 1e-8 * vmax, "{v} vs {exact}");
        assert!(v <= vmax);
    }
}

#[test]
fn a_piston_pushed_into_its_oil_stops_at_the_bound() {
    // The structure drives the piston into the loaded chamber at 0.3 m/s while the command
    // asks for 0.9 F: the force loop opens the valve to the return line, but the venting flow
    // at the equilibrium it would need (f - u = V / (g sqrt(1 + f / F)), about 0.47 F here)
    // puts the force past the bound: the check valves hold it at F.
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let f = h.max_force();
    let g = h.force_gain;
    let unbounded = 0.9 * f + 0.3 / (g * 2f64.sqrt());
    assert!(unbounded > 1.2 * f);
    let t: Vec<f64> = (0..=100).map(|k| k as f64 * 2e-3).collect();
    let out = run_alone(&h, 0.9 * f, |_| -0.3, &t);
    let top = out.iter().map(|s| s[1]).fold(f64::MIN, f64::max);
    println!(
        "pushed piston: force {:.9e} N at the end, largest {top:.9e} N, bound {f:.9e} N",
        out.last().unwrap()[1]
    );
    // the state steps past the bound by the integrator's error only (1.2e-9 F seen); the
    // applied force is held to it
    assert!(top <= f * (1.0 + 1e-8));
    assert!((out.last().unwrap()[1] - f).abs() <= 1e-8 * f);
    // the valve vents, opened by the force error g (u - F) < 0
    let vv = out.last().unwrap()[0];
    assert!(
        (vv - g * (0.9 * f - f)).abs() <= 1e-6 * h.rated_velocity(),
        "{vv}"
    );
}

/// A free mass m (and viscous damping c) driven by one actuator between it and the ground:
/// state [q; q'], w = the command signal (entering nothing), u = force (N); y = w, so a static
/// controller of gain `gain` commands `gain * w`; physical outputs [q; q'; acc; drift; force].
fn driven_mass(m: f64, c: f64, kk: f64) -> (StateSpace, StateSpace) {
    let a = Mat::from_fn(2, 2, |i, j| [[0.0, 1.0], [-kk / m, -c / m]][i][j]);
    let b = Mat::from_fn(2, 2, |i, j| [[0.0, 0.0], [0.0, 1.0 / m]][i][j]);
    let p = StateSpace::new(
        a.clone(),
        b.clone(),
        Mat::from_fn(2, 2, |i, j| [[1.0, 0.0], [0.0, 0.0]][i][j]),
        Mat::from_fn(2, 2, |i, j| [[0.0, 0.0], [1.0, 0.0]][i][j]),
    )
    .unwrap();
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
    (p, StateSpace::new(a, b, pc, pd).unwrap())
}

fn actuated_mass(
    m: f64,
    c: f64,
    kk: f64,
    model: ActuatorModel,
    gain: f64,
) -> Result<EvaluationLoop, SimError> {
    let (p, phys) = driven_mass(m, c, kk);
    let k = StateSpace::gain(Mat::from_fn(1, 1, |_, _| gain)).unwrap();
    EvaluationLoop::new(
        &p,
        1,
        1,
        &phys,
        Some(&k),
        vec![Device::Actuator {
            model,
            capacity: None,
        }],
    )?
    .with_kinematics(
        Mat::from_fn(1, 2, |_, j| (j == 0) as u8 as f64),
        Mat::from_fn(1, 2, |_, j| j as f64),
    )
}

#[test]
fn in_the_evaluation_loop_a_free_mass_reaches_the_rated_velocity() {
    // 20 t moved by the 1 MN actuator commanded at 100 MN: the oil column and the mass
    // oscillate (sqrt(k_h / m) = 115 rad/s), damped by the flow's pressure dependence, and the
    // mass ends at v_max with no force left to accelerate it.
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let lp = actuated_mass(2e4, 0.0, 0.0, ActuatorModel::Hydraulic(h.clone()), 1e8).unwrap();
    let ex = Disturbance::ground(0.01, vec![1.0; 201]);
    let opts = EvaluationOptions::default()
        .with_rtol(1e-9)
        .with_atol(1e-12);
    let run = lp.simulate(&ex, &opts).unwrap();
    let v = run.histories.signals[1].as_slice();
    let v_end = *v.last().unwrap();
    let v_peak = peak(v);
    let f = run.histories.signals[4].as_slice();
    println!(
        "free 20 t mass: velocity after 2 s {v_end:.9} m/s (v_max {}, peak on the way {v_peak:.3}), peak force {:.4e} N, bound {:.4e} N; {:?}",
        h.rated_velocity(),
        peak(f),
        h.max_force(),
        run.stats
    );
    assert!((v_end - h.rated_velocity()).abs() <= 1e-6 * h.rated_velocity());
    assert!(peak(f) <= h.max_force());
    // (the mass overshoots v_max on the way: the oil column's spring, then its suction,
    // accelerate and brake it; only the flow is bounded)
}

#[test]
fn under_a_strong_drive_the_force_stays_below_the_supply_pressure_times_the_area() {
    // A story (200 t, 1e8 N/m, 1 % damping) driven at resonance by a 1 MN actuator commanded
    // at 200 MN: the valve saturates, the structure's motion (faster than the valve's rated
    // velocity) feeds back into the actuator. The linearised actuator's force goes far past
    // the capacity; the nonlinear one's stays within (p_s - p_r) A < p_s A.
    let (m, kk): (f64, f64) = (2e5, 1e8);
    let wn: f64 = (kk / m).sqrt();
    let c = 2.0 * 0.01 * (kk * m).sqrt();
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let dt = 0.002;
    // w: a resonant command signal of amplitude 2e-2 m as "measured displacement"
    let w: Vec<f64> = (0..=2500)
        .map(|k| 2e-2 * (wn * k as f64 * dt).sin())
        .collect();
    let ex = Disturbance::ground(dt, w);
    let opts = EvaluationOptions::default();
    let gain = 1e10; // N per m of command signal: 2e8 N commanded at its peak
    let mut peaks = Vec::new();
    for model in [
        ActuatorModel::Hydraulic(h.clone()),
        ActuatorModel::HydraulicLinear(h.clone()),
    ] {
        let name = model.name();
        let run = actuated_mass(m, c, kk, model, gain)
            .unwrap()
            .simulate(&ex, &opts)
            .unwrap();
        let f = peak(&run.histories.signals[4]);
        let drift = peak(&run.histories.signals[3]);
        let vel = peak(&run.histories.signals[1]);
        println!(
            "{name}: peak force {f:.4e} N (bound {:.4e}, p_s A {:.4e}), peak drift {drift:.3e} m, velocity {vel:.3} m/s; {:?}",
            h.max_force(),
            h.supply_pressure * h.piston_area,
            run.stats
        );
        peaks.push(f);
    }
    assert!(peaks[0] <= h.max_force());
    assert!(
        peaks[0] >= 0.9 * h.max_force(),
        "the drive reaches the bound"
    );
    assert!(peaks[1] > 2.0 * h.supply_pressure * h.piston_area);
}

#[test]
fn at_small_amplitude_the_nonlinear_actuator_follows_its_linearisation() {
    // The flow factor sqrt(1 - sign(v_v) f / F) = 1 - sign(v_v) f / (2 F) + ...: the two
    // models differ by the order of the force over its bound.
    let (m, kk): (f64, f64) = (2e5, 1e8);
    let c = 2.0 * 0.02 * (kk * m).sqrt();
    let h = HydraulicActuator::sized(1e6, 0.5).unwrap();
    let dt = 0.005;
    let w: Vec<f64> = (0..=600)
        .map(|k| 1e3 * (5.0 * k as f64 * dt).sin() * (1.0 - (-(k as f64) * dt).exp()))
        .collect();
    let ex = Disturbance::ground(dt, w);
    let opts = EvaluationOptions::default()
        .with_rtol(1e-9)
        .with_atol(1e-12);
    let runs: Vec<_> = [
        ActuatorModel::Hydraulic(h.clone()),
        ActuatorModel::HydraulicLinear(h.clone()),
    ]
    .into_iter()
    .map(|model| {
        actuated_mass(m, c, kk, model, 1.0)
            .unwrap()
            .simulate(&ex, &opts)
            .unwrap()
    })
    .collect();
    let (fa, fb) = (&runs[0].histories.signals[4], &runs[1].histories.signals[4]);
    let ratio = peak(fb) / h.max_force();
    let e = max_diff(fa, fb) / peak(fb);
    println!("1 kN drive: peak force / bound {ratio:.2e}; nonlinear vs linearised: {e:.2e}");
    assert!(e < ratio, "{e} vs {ratio}");
    assert!(e > 1e-3 * ratio, "the models are not the same: {e}");
}

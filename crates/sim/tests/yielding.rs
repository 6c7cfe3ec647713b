//! Yielding (Bouc-Wen) stories on the seed building (built by hand) with a controller
//! designed for the linear model: the elastic limit against the exact linear loop, the
//! evaluation loop against an independent fixed-step RK4 integration of the same equations
//! written out here, the energy balance (input = kinetic + strain + stored hysteretic +
//! damped + dissipated hysteretic - actuator work) and residual drift at rest. (The work
//! the integrators do as yielding sharpens is measured in benches/yielding.rs.)
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    inter_story_drift, inter_story_velocity, rk4, BoucWenShape, BoucWenStory, Device, Disturbance,
    EvaluationLoop, EvaluationOptions, Integrator, MrDamper, Rhs, SampledInputs,
};

#[test]
fn elastic_limit_matches_the_exact_linear_loop() {
    // The plant with sensor noise and external force channels, all driven.
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller(2.0, 0.002));
    let ex = every_channel_driven(1501);
    let lin = linear_run(&p, &phys, &k, &ex);
    let peaks = drift_peaks(&lin);
    // Yield drift 1e4 times the peak: z = d / d_y (1 + O(|z|^n)), the story stays elastic.
    let dy: Vec<f64> = peaks.iter().map(|p| 1e4 * p).collect();
    let lp = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5])
        .unwrap()
        .with_stories(maps(&b, stories(&dy, 0.1, BoucWenShape::default())))
        .unwrap();
    for integrator in [Integrator::Dopri45, Integrator::Rosenbrock] {
        let run = lp
            .simulate(
                &ex,
                &EvaluationOptions::default()
                    .with_rtol(1e-9)
                    .with_atol(1e-13)
                    .with_integrator(integrator),
            )
            .unwrap();
        let mut worst = 0.0_f64;
        for name in ["q5", "drift1", "drift3", "a2", "F1"] {
            let (x, y) = (lin.get(name).unwrap(), run.histories.get(name).unwrap());
            worst = worst.max(max_diff(x, y) / peak(x));
        }
        // The restoring force is the elastic k d.
        let shear = run.histories.get("shear_story1").unwrap();
        let d = lin.get("drift1").unwrap();
        let ks: Vec<f64> = d.iter().map(|d| STIFFNESS[0] * d).collect();
        worst = worst.max(max_diff(shear, &ks) / peak(&ks));
        println!(
            "elastic limit, {}: max |diff| / peak vs exact FOH = {worst:.2e}; hysteretic energy {:.2e} J",
            integrator.name(),
            run.hysteretic_energy[0]
        );
        assert!(worst < 1e-6, "{worst}");
        // Next to nothing dissipated: below 1e-6 of the elastic energy at the peak drift.
        for j in 0..5 {
            let elastic = 0.5 * STIFFNESS[j] * peaks[j].powi(2);
            assert!(run.hysteretic_energy[j].abs() < 1e-6 * elastic);
        }
    }
}

/// The yielding building and controller written out independently: state
/// [q (5); q' (5); xk; z (5)], y = absolute accelerations, u = Ck xk (Dk = 0).
struct ByHand {
    m: [f64; 5],
    c: Mat<f64>,
    k: StateSpace,
    st: Vec<BoucWenStory>,
    ag: SampledInputs,
    nk: usize,
}

impl ByHand {
    fn story_forces(&self, x: &[f64]) -> [f64; 5] {
        let nk = self.nk;
        let mut f = [0.0; 5];
        for j in 0..5 {
            let d = x[j] - if j > 0 { x[j - 1] } else { 0.0 };
            let s = &self.st[j];
            let z = x[10 + nk + j];
            f[j] = s.post_yield_ratio * s.stiffness * d
                + (1.0 - s.post_yield_ratio) * s.stiffness * s.yield_drift * z;
        }
        f
    }
}

impl Rhs for ByHand {
    fn dim(&self) -> usize {
        15 + self.nk
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        let nk = self.nk;
        let mut a = [0.0];
        self.ag.eval(t, &mut a);
        let f = self.story_forces(x);
        let xk = &x[10..10 + nk];
        let mut u = [0.0; 5];
        for i in 0..5 {
            u[i] = (0..nk).map(|j| self.k.c[(i, j)] * xk[j]).sum::<f64>() * UNIT;
        }
        // Floor forces: story j pushes floor j back and floor j-1 forward; actuator j pushes
        // floor j and pulls floor j-1.
        let mut acc = [0.0; 5];
        for i in 0..5 {
            let mut fi = -f[i] + u[i] - (0..5).map(|j| self.c[(i, j)] * x[5 + j]).sum::<f64>();
            if i + 1 < 5 {
                fi += f[i + 1] - u[i + 1];
            }
            acc[i] = fi / self.m[i];
        }
        for i in 0..5 {
            dx[i] = x[5 + i];
            dx[5 + i] = acc[i] - a[0];
        }
        for i in 0..nk {
            dx[10 + i] = (0..nk).map(|j| self.k.a[(i, j)] * xk[j]).sum::<f64>()
                + (0..5).map(|j| self.k.b[(i, j)] * acc[j]).sum::<f64>();
        }
        for j in 0..5 {
            let dd = x[5 + j] - if j > 0 { x[4 + j] } else { 0.0 };
            let s = &self.st[j];
            let z = x[10 + nk + j];
            let sh = s.shape;
            let sign = (dd * z).signum() * f64::from(u8::from(dd * z != 0.0));
            dx[10 + nk + j] =
                (sh.a - (sh.beta * sign + sh.gamma) * z.abs().powf(sh.n)) * dd / s.yield_drift;
        }
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.ag.next_sample_after(t)
    }
}

#[test]
fn matches_an_independent_rk4_integration() {
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let n = 1001;
    let ex = Disturbance::ground(dt, ag[..n].to_vec());
    let peaks = drift_peaks(&linear_run(&p, &phys, &k, &ex));
    for nexp in [2.0, 10.0] {
        let dy: Vec<f64> = peaks.iter().map(|p| 0.4 * p).collect();
        let shape = BoucWenShape {
            n: nexp,
            ..Default::default()
        };
        let st = stories(&dy, 0.1, shape);
        let run = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![Device::ideal(); 5])
            .unwrap()
            .with_stories(maps(&b, st.clone()))
            .unwrap()
            .simulate(
                &ex,
                &EvaluationOptions::default()
                    .with_rtol(1e-10)
                    .with_atol(1e-14),
            )
            .unwrap();
        let mut hand = ByHand {
            m: MASSES,
            c: b.c.clone(),
            k: k.clone(),
            st,
            ag: SampledInputs::new(&[&ag[..n]], dt, 0.0).unwrap(),
            nk: k.nstates(),
        };
        let t: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let mut drift = vec![vec![0.0; n]; 5];
        let mut shear = vec![vec![0.0; n]; 5];
        rk4(
            &mut hand,
            &vec![0.0; 15 + k.nstates()],
            &t,
            50,
            None,
            |h, kk, _, x| {
                let f = h.story_forces(x);
                for j in 0..5 {
                    drift[j][kk] = x[j] - if j > 0 { x[j - 1] } else { 0.0 };
                    shear[j][kk] = f[j];
                }
            },
        )
        .unwrap();
        let mut worst = 0.0_f64;
        for j in 0..5 {
            let d = run.histories.get(&format!("drift{}", j + 1)).unwrap();
            let s = run.histories.get(&format!("shear_story{}", j + 1)).unwrap();
            worst = worst.max(max_diff(d, &drift[j]) / peak(&drift[j]));
            worst = worst.max(max_diff(s, &shear[j]) / peak(&shear[j]));
        }
        println!(
            "yielding n = {nexp}, d_y = 0.4 x linear peak, 10 s: evaluation loop (DP45, rtol 1e-10) vs RK4 at dt/50: max |diff| / peak = {worst:.2e}; peak drift {:.3e} m (linear {:.3e}); {:?}",
            run.histories.peak("drift1").unwrap(),
            peaks[0],
            run.stats
        );
        assert!(worst < 1e-6, "{worst}");
        // It yielded: the response differs from the linear one and energy was dissipated.
        assert!(run.hysteretic_energy[0] > 0.0);
    }
}

#[test]
fn energy_balance_and_residual_drift() {
    // The energy balance with ideal actuators and with MR dampers; the residual drift at rest
    // with ideal actuators.
    let b = seed_building();
    let (p, phys, k) = (plant(&b), physical(&b), controller(2.0, 0.0));
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1501].to_vec())
        .with_free_vibration(15.0)
        .unwrap();
    let peaks = drift_peaks(&linear_run(&p, &phys, &k, &ex));
    let dy: Vec<f64> = peaks.iter().map(|p| 0.3 * p).collect();
    let shape = BoucWenShape::default();
    let alpha = 0.1;
    let st = stories(&dy, alpha, shape);
    let refine = 10;
    let mr = Device::MrDamper(MrDamper::spencer_1997().scaled(100.0));
    for (name, device) in [("ideal actuators", Device::ideal()), ("MR dampers", mr)] {
        let ideal = name == "ideal actuators";
        let all: Vec<usize> = (1..=5).collect();
        let mut opts = EvaluationOptions::default()
            .with_rtol(1e-9)
            .with_atol(1e-13);
        opts.integration.refine = refine;
        let run = EvaluationLoop::new(&p, 5, 5, &phys, Some(&k), vec![device; 5])
            .unwrap()
            .with_unit_newtons(UNIT)
            .unwrap()
            .with_kinematics(
                inter_story_drift(5, &all).unwrap(),
                inter_story_velocity(5, &all).unwrap(),
            )
            .unwrap()
            .with_stories(maps(&b, st.clone()))
            .unwrap()
            .simulate(&ex, &opts)
            .unwrap();
        let h = &run.histories;
        let hdt = dt / refine as f64;
        let agf = plumb_sim::resample_linear(&ex.ground, refine);
        let sig = |name: String| h.get(&name).unwrap().to_vec();
        let v: Vec<Vec<f64>> = (1..=5).map(|i| sig(format!("v{i}"))).collect();
        let d: Vec<Vec<f64>> = (1..=5).map(|i| sig(format!("drift{i}"))).collect();
        let f: Vec<Vec<f64>> = (1..=5).map(|i| sig(format!("shear_story{i}"))).collect();
        let u: Vec<Vec<f64>> = (1..=5).map(|i| sig(format!("F{i}"))).collect();
        let eh: Vec<Vec<f64>> = (1..=5)
            .map(|i| sig(format!("hysteretic_energy_story{i}")))
            .collect();
        let p_in = |kk: usize| -(0..5).map(|i| MASSES[i] * v[i][kk] * agf[kk]).sum::<f64>();
        let p_damp = |kk: usize| {
            (0..5)
                .map(|i| {
                    (0..5)
                        .map(|j| v[i][kk] * b.c[(i, j)] * v[j][kk])
                        .sum::<f64>()
                })
                .sum::<f64>()
        };
        // Device j pushes floor j and pulls floor j-1 (F<j>: the applied force in N).
        let p_act = |kk: usize| {
            (0..5)
                .map(|j| u[j][kk] * (v[j][kk] - if j > 0 { v[j - 1][kk] } else { 0.0 }))
                .sum::<f64>()
        };
        let stored = |kk: usize| {
            let mut e = 0.0;
            for i in 0..5 {
                let s = &st[i];
                let kd = s.stiffness;
                // z from the restoring force f = alpha k d + (1 - alpha) k d_y z.
                let z = (f[i][kk] - alpha * kd * d[i][kk]) / ((1.0 - alpha) * kd * s.yield_drift);
                e += 0.5 * MASSES[i] * v[i][kk].powi(2)
                    + 0.5 * alpha * kd * d[i][kk].powi(2)
                    + 0.5 * (1.0 - alpha) * kd * (s.yield_drift * z).powi(2) / shape.a
                    + eh[i][kk];
            }
            e
        };
        let (mut e_in, mut e_damp, mut e_act, mut worst, mut scale) =
            (0.0, 0.0, 0.0, 0.0_f64, 0.0_f64);
        for kk in 1..h.len() {
            e_in += 0.5 * hdt * (p_in(kk - 1) + p_in(kk));
            e_damp += 0.5 * hdt * (p_damp(kk - 1) + p_damp(kk));
            e_act += 0.5 * hdt * (p_act(kk - 1) + p_act(kk));
            let resid = e_in + e_act - e_damp - stored(kk);
            worst = worst.max(resid.abs());
            scale = scale.max(e_in.abs());
        }
        let e_h: f64 = run.hysteretic_energy.iter().sum();
        println!(
        "{name}: energy (J): input {e_in:.4e}, devices {e_act:.4e}, damped {e_damp:.4e}, hysteretic {e_h:.4e}; max |balance| / input = {:.2e}",
        worst / scale
    );
        assert!(worst < 1e-4 * scale, "{}", worst / scale);
        assert!(e_h > 0.01 * e_in, "the stories yielded");
        assert!(e_act < 0.0, "the devices take energy out");
        if !ideal {
            // An MR damper's springs hold a story off zero shear at rest: no residual check.
            continue;
        }
        // At rest after 15 s of free vibration: no story shear, so each residual drift is
        // d = -(1 - alpha) d_y z / alpha with the z the story kept.
        let names: Vec<String> = (1..=5).map(|j| format!("drift{j}")).collect();
        let res = run.residual_drift(&names, 2.0).unwrap();
        let last = h.len() - 1;
        for j in 0..5 {
            let s = &st[j];
            let f_end = f[j][last];
            println!(
            "story {}: residual drift {:.3e} m (yield drift {:.3e} m), final shear {:.2e} N (yield strength {:.2e} N)",
            j + 1,
            res[j],
            s.yield_drift,
            f_end,
            s.yield_strength()
        );
            assert!(f_end.abs() < 1e-2 * s.yield_strength());
            assert!((res[j] - d[j][last]).abs() < 1e-2 * s.yield_drift);
        }
        assert!(
            res.iter().any(|r| r.abs() > 0.05 * dy[0]),
            "a permanent offset"
        );
    }
}

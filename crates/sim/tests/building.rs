//! The seed building (built by hand here, not from plumb-structure) under El Centro 1940:
//! FOH against adaptive DP45, the closed-loop assembly against the loop equations solved at
//! every right-hand-side evaluation, saturation, clipped-optimal dissipation, energy balance.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    dopri45_with, inter_story_velocity, lsim, lsim_with, ClosedLoop, ClosedLoopOptions,
    Disturbance, Dopri45Options, ForceLaw, Hold, LinearRhs, LsimOptions, NonlinearClosedLoop,
    NonlinearOptions, Recording, Rhs, SampledInputs,
};

#[test]
fn seed_building_frequencies() {
    let b = seed_building();
    let paper = [6.3347, 17.7475, 28.2295, 36.4262, 42.5594];
    for (w, p) in b.omegas.iter().zip(paper) {
        assert!((w - p).abs() < 1e-4 * p, "{w} vs {p}");
    }
}

#[test]
fn foh_matches_dp45_on_el_centro() {
    let b = seed_building();
    let sys = building_ground_ss(&b);
    let (ag, dt, real) = el_centro();
    let n = 2001; // first 20 s: the strong motion
    let ag = &ag[..n];
    let foh = lsim(&sys, &[ag], dt, None, Hold::Foh, &Recording::States).unwrap();
    let inputs = SampledInputs::new(&[ag], dt, 0.0).unwrap();
    let mut rhs = LinearRhs::new(&sys, inputs).unwrap();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let mut dp = vec![vec![0.0; n]; 10];
    let opts = Dopri45Options::default().with_rtol(1e-10).with_atol(1e-14);
    let stats = dopri45_with(&mut rhs, &[0.0; 10], &t, &opts, |_, k, _, x| {
        for i in 0..10 {
            dp[i][k] = x[i];
        }
    })
    .unwrap();
    let mut worst = 0.0_f64;
    for i in 0..10 {
        let e = max_diff(&foh.signals[i], &dp[i]) / peak(&foh.signals[i]);
        worst = worst.max(e);
    }
    println!(
        "FOH vs DP45 (rtol 1e-10), {} record, 20 s: max |diff| / peak = {worst:.2e}; {stats:?}; peak roof displacement {:.4} m",
        if real { "El Centro" } else { "synthetic" },
        peak(&foh.signals[4])
    );
    assert!(worst < 1e-6, "{worst}");
    // ZOH is off by far more on the same record.
    let zoh = lsim(&sys, &[ag], dt, None, Hold::Zoh, &Recording::States).unwrap();
    let ez = max_diff(&zoh.signals[4], &dp[4]) / peak(&dp[4]);
    println!("ZOH vs DP45 roof displacement: {ez:.2e}");
    assert!(ez > 100.0 * worst);
}

fn loops() -> (StateSpace, StateSpace, StateSpace) {
    let b = seed_building();
    (plant(&b), physical(&b), controller(2.0, 0.002))
}

#[test]
fn closed_loop_assembly_matches_loop_equations() {
    let (p, phys, k) = loops();
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1501].to_vec());
    let cl = ClosedLoop::new(&p, 5, 5, &phys, Some(&k))
        .unwrap()
        .with_control_unit("MN");
    let lin = cl.simulate(&ex, &ClosedLoopOptions::default()).unwrap();
    assert_eq!(lin.names.len(), 25 + 5);
    assert_eq!(lin.units[10], "m/s^2");
    assert_eq!(lin.units[25], "MN");
    // Independent path: DP45 with the loop u = K y solved by the force law at every evaluation
    // (Saturated with a capacity far above the demand uses the fixed-point iteration).
    let nl = NonlinearClosedLoop::new(
        &p,
        5,
        5,
        &phys,
        Some(&k),
        ForceLaw::Saturated {
            capacity: vec![1e3; 5],
        },
    )
    .unwrap();
    let opts = NonlinearOptions::default()
        .with_rtol(1e-10)
        .with_atol(1e-13);
    let run = nl.simulate(&ex, &opts).unwrap();
    let mut worst = 0.0_f64;
    for name in ["q5", "v5", "a5", "drift1", "F1", "F5", "u1", "u5"] {
        let (a, b) = (lin.get(name).unwrap(), run.histories.get(name).unwrap());
        let e = max_diff(a, b) / peak(a);
        worst = worst.max(e);
    }
    println!(
        "closed loop: exact FOH vs DP45 (rtol 1e-10): max |diff| / peak = {worst:.2e}; {:?}; peak story force {:.3e} N",
        run.stats,
        lin.peak("F1").unwrap()
    );
    assert!(worst < 1e-6, "{worst}");
    // Control does something: roof displacement below the uncontrolled one.
    let unc = ClosedLoop::new(&p, 5, 5, &phys, None)
        .unwrap()
        .simulate(&ex, &ClosedLoopOptions::default())
        .unwrap();
    println!(
        "peak roof displacement: uncontrolled {:.4} m, controlled {:.4} m",
        unc.peak("q5").unwrap(),
        lin.peak("q5").unwrap()
    );
    assert!(lin.peak("q5").unwrap() < unc.peak("q5").unwrap());
    assert_eq!(unc.peak("u1").unwrap(), 0.0);
}

#[test]
fn saturation_inactive_and_active() {
    let (p, phys, k) = loops();
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1001].to_vec());
    let lin = linear_run(&p, &phys, &k, &ex);
    let demand: Vec<f64> = (1..=5)
        .map(|j| lin.peak(&format!("u{j}")).unwrap())
        .collect();
    let opts = NonlinearOptions::default();
    // Capacity just above the peak demand: identical to the linear run (to tolerance).
    let above = NonlinearClosedLoop::new(
        &p,
        5,
        5,
        &phys,
        Some(&k),
        ForceLaw::Saturated {
            capacity: demand.iter().map(|d| 1.01 * d).collect(),
        },
    )
    .unwrap()
    .simulate(&ex, &opts)
    .unwrap();
    let e = max_diff(lin.get("q5").unwrap(), above.histories.get("q5").unwrap())
        / lin.peak("q5").unwrap();
    println!("saturation above demand: roof displacement diff / peak = {e:.2e}");
    assert!(e < 1e-5, "{e}");
    // Half the demand: the applied force never exceeds the capacity, and it is reached.
    let cap: Vec<f64> = demand.iter().map(|d| 0.5 * d).collect();
    let low = NonlinearClosedLoop::new(
        &p,
        5,
        5,
        &phys,
        Some(&k),
        ForceLaw::Saturated {
            capacity: cap.clone(),
        },
    )
    .unwrap()
    .simulate(&ex, &opts)
    .unwrap();
    for j in 0..5 {
        let u = low.histories.get(&format!("u{}", j + 1)).unwrap();
        let f = low.histories.get(&format!("F{}", j + 1)).unwrap();
        assert!(peak(u) <= cap[j] * (1.0 + 1e-15), "story {}", j + 1);
        assert!(peak(f) <= cap[j] * UNIT * (1.0 + 1e-12));
        assert!(peak(u) >= cap[j] * (1.0 - 1e-12), "capacity reached");
        let desired = low.histories.get(&format!("u{} desired", j + 1)).unwrap();
        assert!(peak(desired) > cap[j]);
    }
    let d = max_diff(lin.get("q5").unwrap(), low.histories.get("q5").unwrap())
        / lin.peak("q5").unwrap();
    println!(
        "saturation at half demand: roof displacement changes by {d:.2e} of peak; {:?}",
        low.stats
    );
    assert!(d > 1e-3);
}

#[test]
fn clipped_optimal_only_dissipates() {
    let (p, phys, k) = loops();
    let (ag, dt, _) = el_centro();
    let ex = Disturbance::ground(dt, ag[..1001].to_vec());
    let vrel = inter_story_velocity(5, &[1, 2, 3, 4, 5]).unwrap();
    let fmax = vec![0.3; 5];
    let run = NonlinearClosedLoop::new(
        &p,
        5,
        5,
        &phys,
        Some(&k),
        ForceLaw::ClippedOptimal {
            max_force: fmax.clone(),
            relative_velocity: vrel,
        },
    )
    .unwrap()
    .simulate(&ex, &NonlinearOptions::default())
    .unwrap();
    let h = &run.histories;
    let mut active = 0;
    for j in 1..=5 {
        let u = h.get(&format!("u{j}")).unwrap();
        let v = h.get(&format!("v{j}")).unwrap();
        let vb = if j > 1 {
            h.get(&format!("v{}", j - 1)).unwrap().to_vec()
        } else {
            vec![0.0; u.len()]
        };
        for kk in 0..u.len() {
            let power = u[kk] * (v[kk] - vb[kk]);
            assert!(
                power <= 0.0,
                "story {j}, sample {kk}: device power {power} > 0"
            );
            assert!(u[kk].abs() <= fmax[j - 1]);
            active += (u[kk] != 0.0) as usize;
        }
    }
    println!(
        "clipped-optimal: device active in {active} of {} samples; {:?}",
        5 * h.len(),
        run.stats
    );
    assert!(active > h.len());
}

/// Building with energy integrals as extra states: [q; q'; E_input; E_damped].
struct EnergyRhs {
    lin: LinearRhs,
    m: Vec<f64>,
    c: Mat<f64>,
    ag: SampledInputs,
}

impl Rhs for EnergyRhs {
    fn dim(&self) -> usize {
        12
    }
    fn rhs(&mut self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.lin.rhs(t, &x[..10], &mut dx[..10]);
        let mut a = [0.0];
        self.ag.eval(t, &mut a);
        let v = &x[5..10];
        dx[10] = -(0..5).map(|i| v[i] * self.m[i] * a[0]).sum::<f64>();
        dx[11] = (0..5)
            .map(|i| (0..5).map(|j| v[i] * self.c[(i, j)] * v[j]).sum::<f64>())
            .sum();
    }
    fn next_breakpoint(&self, t: f64) -> Option<f64> {
        self.ag.next_sample_after(t)
    }
}

#[test]
fn energy_balance_uncontrolled() {
    let b = seed_building();
    let sys = building_ground_ss(&b);
    let (ag, dt, _) = el_centro();
    let n = 1501;
    let ag = ag[..n].to_vec();
    let kinetic_strain = |q: &[f64], v: &[f64]| {
        let mut e = 0.0;
        for i in 0..5 {
            e += 0.5 * b.m[(i, i)] * v[i] * v[i];
            for j in 0..5 {
                e += 0.5 * q[i] * b.k[(i, j)] * q[j];
            }
        }
        e
    };
    // (1) DP45 with the energy integrals as states.
    let inputs = SampledInputs::new(&[&ag], dt, 0.0).unwrap();
    let mut rhs = EnergyRhs {
        lin: LinearRhs::new(&sys, inputs.clone()).unwrap(),
        m: (0..5).map(|i| b.m[(i, i)]).collect(),
        c: b.c.clone(),
        ag: inputs,
    };
    let t: Vec<f64> = (0..n).map(|k| k as f64 * dt).collect();
    let mut worst = 0.0_f64;
    let mut e_in_peak = 0.0_f64;
    let opts = Dopri45Options::default().with_rtol(1e-10).with_atol(1e-12);
    dopri45_with(&mut rhs, &[0.0; 12], &t, &opts, |_, _, _, x| {
        let ein = x[10];
        let resid = ein - kinetic_strain(&x[..5], &x[5..10]) - x[11];
        e_in_peak = e_in_peak.max(ein.abs());
        worst = worst.max(resid.abs());
    })
    .unwrap();
    println!("energy balance (DP45 + energy states): max residual / peak input energy = {:.2e} (peak input energy {e_in_peak:.4e} J)", worst / e_in_peak);
    assert!(worst < 1e-6 * e_in_peak);

    // (2) FOH states at dt/10, integrals by the trapezoid rule.
    let refine = 10;
    let mut opts = LsimOptions::default().with_record(Recording::States);
    opts.refine = refine;
    let h = lsim_with(&sys, &[&ag], dt, &opts).unwrap();
    let agf = plumb_sim::resample_linear(&ag, refine);
    let hdt = dt / refine as f64;
    let (mut ein, mut ed, mut worst2, mut peak_in) = (0.0, 0.0, 0.0_f64, 0.0_f64);
    let p_in = |k: usize| {
        -(0..5)
            .map(|i| h.signals[5 + i][k] * b.m[(i, i)] * agf[k])
            .sum::<f64>()
    };
    let p_d = |k: usize| {
        (0..5)
            .map(|i| {
                (0..5)
                    .map(|j| h.signals[5 + i][k] * b.c[(i, j)] * h.signals[5 + j][k])
                    .sum::<f64>()
            })
            .sum::<f64>()
    };
    for k in 1..h.len() {
        ein += 0.5 * hdt * (p_in(k - 1) + p_in(k));
        ed += 0.5 * hdt * (p_d(k - 1) + p_d(k));
        let row = h.row(k);
        let resid = ein - kinetic_strain(&row[..5], &row[5..]) - ed;
        worst2 = worst2.max(resid.abs());
        peak_in = peak_in.max(ein.abs());
    }
    println!(
        "energy balance (FOH at dt/10, trapezoid): max residual / peak input energy = {:.2e}",
        worst2 / peak_in
    );
    assert!(worst2 < 1e-3 * peak_in);
}

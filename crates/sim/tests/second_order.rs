//! Newmark's method and the exact modal integration of second-order systems, against closed
//! forms (the average-acceleration recurrence of an undamped oscillator, second-order
//! convergence), against each other (modal and physical coordinates) and against plumb's exact
//! FOH lsim of the first-order model.
#![allow(clippy::needless_range_loop)]

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    lsim, simulate_second_order, simulate_second_order_with, Coordinates, Hold,
    ModalSecondOrderPlan, Recording, SecondOrderMethod, SecondOrderOptions, SecondOrderOutputs,
    SecondOrderSystem, SimError,
};
use plumb_structure::{Damping, ShearBuilding};

fn one(v: f64) -> Mat<f64> {
    Mat::from_fn(1, 1, |_, _| v)
}

/// Average acceleration on an undamped oscillator in free vibration satisfies
/// u[k+1] + u[k-1] = 2 cos(theta) u[k], cos(theta) = (1 - x^2) / (1 + x^2), x = w h / 2: no
/// amplitude decay and the phase 2 atan(w h / 2) per step (Chopra, Dynamics of Structures,
/// section 5.5.2: period elongation T_bar / T = x / atan(x)).
#[test]
fn average_acceleration_recurrence_of_an_undamped_oscillator() {
    let (w, h) = (7.0, 0.05);
    let sys = SecondOrderSystem::new(
        one(2.0),
        one(0.0),
        one(2.0 * w * w),
        vec![1.0],
        Mat::zeros(1, 0),
    )
    .unwrap();
    let mut ag = vec![0.0; 300];
    ag[0] = 1.0;
    ag[1] = -3.0;
    let mut out = SecondOrderOutputs::zeros(2, 1, 0);
    out.displacement[(0, 0)] = 1.0;
    out.velocity[(1, 0)] = 1.0;
    for coords in [Coordinates::Physical, Coordinates::Modal] {
        let opts = SecondOrderOptions::default().with_coordinates(coords);
        let run = simulate_second_order_with(&sys, &out, &ag, &[], h, &opts).unwrap();
        let u = &run.y[0];
        let x = w * h / 2.0;
        let c = (1.0 - x * x) / (1.0 + x * x);
        let peak = u.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        for k in 3..u.len() - 1 {
            let r = u[k + 1] + u[k - 1] - 2.0 * c * u[k];
            assert!(r.abs() < 1e-13 * peak, "{coords:?} k = {k}: {r:e}");
        }
        // energy (w^2 u^2 + v^2 with the discrete relation) is conserved: the amplitude at
        // the end equals the one after the pulse
        let amp =
            |range: std::ops::Range<usize>| u[range].iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let (a0, a1) = (amp(3..40), amp(260..300));
        assert!((a0 - a1).abs() < 2e-2 * a0, "{a0} vs {a1}");
    }
}

fn building(n: usize, rayleigh: bool) -> ShearBuilding {
    let masses: Vec<f64> = (0..n).map(|i| 2.5e5 - 1.0e4 * i as f64).collect();
    let ks: Vec<f64> = (0..n).map(|i| 2.0e8 - 1.2e7 * i as f64).collect();
    let b = ShearBuilding::from_stories(&masses, &ks, &vec![3.5; n]).unwrap();
    if rayleigh {
        b.with_damping(&Damping::Rayleigh {
            ratio_i: 0.02,
            mode_i: 1,
            ratio_j: 0.03,
            mode_j: n,
        })
        .unwrap()
    } else {
        // a damper in story 1 only: not classical
        let mut c = Mat::zeros(n, n);
        c[(0, 0)] = 4.0e6;
        b.with_damping(&Damping::Matrix(c)).unwrap()
    }
}

fn system(b: &ShearBuilding, forces: usize) -> SecondOrderSystem {
    let n = b.nfloors();
    let bf = Mat::from_fn(n, forces, |i, j| {
        if i == j {
            1.0
        } else if i + 1 == j {
            -1.0
        } else {
            0.0
        }
    });
    SecondOrderSystem::new(
        b.mass().clone(),
        b.damping().clone(),
        b.stiffness().clone(),
        vec![1.0; n],
        bf,
    )
    .unwrap()
}

/// Displacements, drifts of stories 1..3, absolute accelerations of floors 2 and n, the force
/// feed through an absolute acceleration (none here: forces enter through M^-1).
fn outputs(n: usize, nf: usize) -> SecondOrderOutputs {
    let mut o = SecondOrderOutputs::zeros(n + 5, n, nf);
    for i in 0..n {
        o.displacement[(i, i)] = 1.0;
    }
    for j in 0..3 {
        o.displacement[(n + j, j)] = 1.0;
        if j > 0 {
            o.displacement[(n + j, j - 1)] = -1.0;
        }
    }
    for (row, floor) in [(n + 3, 1), (n + 4, n - 1)] {
        o.acceleration[(row, floor)] = 1.0;
        o.ground[row] = 1.0;
    }
    o
}

fn ground(len: usize) -> Vec<f64> {
    (0..len)
        .map(|k| {
            let t = k as f64 * 0.01;
            3.0 * (5.1 * t).sin() * (-0.3 * t).exp()
                + 1.5 * (17.0 * t + 0.4).sin() * (t / 4.0).min(1.0)
        })
        .collect()
}

fn rel_dev(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        let peak = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let d = x
            .iter()
            .zip(y)
            .fold(0.0f64, |s, (p, q)| s.max((p - q).abs()));
        worst = worst.max(d / peak.max(f64::MIN_POSITIVE));
    }
    worst
}

#[test]
fn newmark_in_modal_coordinates_is_newmark_in_physical_coordinates() {
    let n = 8;
    let b = building(n, true);
    let sys = system(&b, 2);
    let out = outputs(n, 2);
    let ag = ground(1500);
    let f: Vec<Vec<f64>> = (0..2)
        .map(|c| {
            (0..1500)
                .map(|k| 1e5 * ((k as f64) * 0.013 * (c + 1) as f64).cos())
                .collect()
        })
        .collect();
    for substeps in [1, 3] {
        let opts = SecondOrderOptions::default().with_substeps(substeps);
        let modal = simulate_second_order_with(
            &sys,
            &out,
            &ag,
            &f,
            0.01,
            &opts.clone().with_coordinates(Coordinates::Modal),
        )
        .unwrap();
        let phys = simulate_second_order_with(
            &sys,
            &out,
            &ag,
            &f,
            0.01,
            &opts.clone().with_coordinates(Coordinates::Physical),
        )
        .unwrap();
        let auto = simulate_second_order_with(&sys, &out, &ag, &f, 0.01, &opts).unwrap();
        if substeps == 1 {
            // the default options: average acceleration, Auto coordinates, one step a sample
            let plain = simulate_second_order(&sys, &out, &ag, &f, 0.01).unwrap();
            assert_eq!(plain, auto);
        }
        assert_eq!(auto.coordinates, Coordinates::Modal);
        assert!(auto.modal_coupling.unwrap() < 1e-12);
        let d = rel_dev(&modal.y, &phys.y);
        // the same method in two bases: rounding, which the step's (u1 - u0) / (beta h^2)
        // amplifies as h shrinks (observed 3.9e-11 at 4,500 steps of h = 1/300 s)
        assert!(d < 1e-9, "substeps {substeps}: {d:e}");
    }
}

/// The exact modal solution equals plumb's exact FOH lsim of the first-order model (x = [u; u'],
/// inputs [a_g; f]).
#[test]
fn exact_modal_integration_equals_foh_lsim() {
    let n = 6;
    let b = building(n, true);
    let sys = system(&b, 1);
    let out = outputs(n, 1);
    let ag = ground(2000);
    let f = vec![(0..2000)
        .map(|k| 2e5 * ((k as f64) * 0.021).sin())
        .collect::<Vec<f64>>()];
    let exact = simulate_second_order_with(
        &sys,
        &out,
        &ag,
        &f,
        0.01,
        &SecondOrderOptions::default().with_method(SecondOrderMethod::ExactFoh),
    )
    .unwrap();
    // the first-order model
    let minv = |m: &Mat<f64>| {
        let mi = Mat::from_fn(
            n,
            n,
            |i, j| if i == j { 1.0 / b.mass()[(i, i)] } else { 0.0 },
        );
        plumb_dense::mul(&mi, m, faer::Par::Seq)
    };
    let (mk, mc) = (minv(b.stiffness()), minv(b.damping()));
    let bf = Mat::from_fn(
        n,
        1,
        |i, _| if i == 0 { 1.0 / b.mass()[(0, 0)] } else { 0.0 },
    );
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            if j == n + i {
                1.0
            } else {
                0.0
            }
        } else if j < n {
            -mk[(i - n, j)]
        } else {
            -mc[(i - n, j - n)]
        }
    });
    let bb = Mat::from_fn(2 * n, 2, |i, j| {
        if i < n {
            0.0
        } else if j == 0 {
            -1.0
        } else {
            bf[(i - n, 0)]
        }
    });
    // outputs: C = Cd [I 0] + Cv [0 I] + Ca [-M^-1 K, -M^-1 C]; D = [dg + Ca r... ] with the
    // relative acceleration u'' = -M^-1 K u - M^-1 C u' - r a_g + M^-1 B f
    let p = out.len();
    let c = Mat::from_fn(p, 2 * n, |o, j| {
        let mut v = if j < n {
            out.displacement[(o, j)]
        } else {
            out.velocity[(o, j - n)]
        };
        for q in 0..n {
            v += out.acceleration[(o, q)] * a[(n + q, j)];
        }
        v
    });
    let d = Mat::from_fn(p, 2, |o, j| {
        (0..n)
            .map(|q| out.acceleration[(o, q)] * bb[(n + q, j)])
            .sum::<f64>()
            + if j == 0 {
                out.ground[o]
            } else {
                out.force[(o, 0)]
            }
    });
    let ss = StateSpace::new(a, bb, c, d).unwrap();
    let h = lsim(
        &ss,
        &[&ag[..], &f[0][..]],
        0.01,
        None,
        Hold::Foh,
        &Recording::Outputs,
    )
    .unwrap();
    let dev = rel_dev(&exact.y, &h.signals);
    // two exact discretisations of the same system: rounding (observed 1e-12)
    assert!(dev < 1e-10, "{dev:e}");
}

/// Newmark's error is second order in h: halving the step divides the deviation from the exact
/// solution by about 4.
#[test]
fn newmark_converges_at_second_order() {
    let n = 5;
    let b = building(n, true);
    let sys = system(&b, 0);
    let out = outputs(n, 0);
    let ag = ground(1200);
    let exact = simulate_second_order_with(
        &sys,
        &out,
        &ag,
        &[],
        0.01,
        &SecondOrderOptions::default().with_method(SecondOrderMethod::ExactFoh),
    )
    .unwrap();
    let devs: Vec<f64> = [1, 2, 4]
        .iter()
        .map(|&s| {
            let r = simulate_second_order_with(
                &sys,
                &out,
                &ag,
                &[],
                0.01,
                &SecondOrderOptions::default().with_substeps(s),
            )
            .unwrap();
            rel_dev(&r.y, &exact.y)
        })
        .collect();
    for w in devs.windows(2) {
        let ratio = w[0] / w[1];
        assert!((3.5..4.5).contains(&ratio), "{devs:?}");
    }
}

#[test]
fn non_classical_damping_runs_in_physical_coordinates() {
    let n = 4;
    let b = building(n, false);
    let sys = system(&b, 0);
    let out = outputs(n, 0);
    let ag = ground(500);
    let auto = simulate_second_order(&sys, &out, &ag, &[], 0.01).unwrap();
    assert_eq!(auto.coordinates, Coordinates::Physical);
    assert!(auto.modal_coupling.unwrap() > 1e-3);
    let modal = simulate_second_order_with(
        &sys,
        &out,
        &ag,
        &[],
        0.01,
        &SecondOrderOptions::default().with_coordinates(Coordinates::Modal),
    );
    assert!(matches!(
        modal,
        Err(SimError::InvalidOption {
            what: "coordinates",
            ..
        })
    ));
    let exact = simulate_second_order_with(
        &sys,
        &out,
        &ag,
        &[],
        0.01,
        &SecondOrderOptions::default().with_method(SecondOrderMethod::ExactFoh),
    );
    assert!(exact.is_err());
    // bad inputs
    let mut bad = ag.clone();
    bad[7] = f64::NAN;
    assert!(matches!(
        simulate_second_order(&sys, &out, &bad, &[], 0.01),
        Err(SimError::NonFinite { sample: 7, .. })
    ));
    assert!(matches!(
        simulate_second_order(&sys, &out, &ag, &[], -0.01),
        Err(SimError::TimeStep { .. })
    ));
}

/// A random classically damped building: masses, story stiffnesses and Rayleigh ratios drawn
/// from a seeded generator.
fn random_building(n: usize, seed: u64) -> ShearBuilding {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let masses: Vec<f64> = (0..n).map(|_| rng.random_range(1.0e5..4.0e5)).collect();
    let ks: Vec<f64> = (0..n).map(|_| rng.random_range(5.0e7..3.0e8)).collect();
    let b = ShearBuilding::from_stories(&masses, &ks, &vec![3.5; n]).unwrap();
    b.with_damping(&Damping::Rayleigh {
        ratio_i: rng.random_range(0.01..0.05),
        mode_i: 1,
        ratio_j: rng.random_range(0.01..0.05),
        mode_j: n,
    })
    .unwrap()
}

/// The modal plan (structure-of-arrays recursion, outputs by dense products over blocks of
/// steps) against the physical-coordinate Newmark loop (a Cholesky factor of K^, dense
/// products per step), an independent path: on a random building with forces and every kind of
/// output row, a reused plan equals a fresh one, and both equal the physical run to rounding.
#[test]
fn modal_plan_equals_physical_newmark_on_a_random_building() {
    let n = 7;
    let b = random_building(n, 28);
    let sys = system(&b, 2);
    let mut out = outputs(n, 2);
    // add velocity rows and a force feed so every part of the output recovery runs
    out.velocity[(0, n - 1)] = 1.0;
    out.velocity[(n + 1, 2)] = -0.5;
    out.force[(n + 3, 1)] = 1e-6;
    let steps = 1200;
    let ag = ground(steps);
    let f: Vec<Vec<f64>> = (0..2)
        .map(|c| {
            (0..steps)
                .map(|k| 1e5 * ((k as f64) * 0.017 * (c + 1) as f64).sin())
                .collect()
        })
        .collect();
    let opts = SecondOrderOptions::default();
    let plan = ModalSecondOrderPlan::new(&sys, &out, 0.01, &opts).unwrap();
    assert!(plan.modal_coupling() < 1e-12);
    // another input first: the plan keeps no state between runs
    let other: Vec<f64> = ag.iter().map(|v| -2.0 * v).collect();
    plan.run(&other, &f).unwrap();
    let modal = plan.run(&ag, &f).unwrap();
    let fresh = simulate_second_order_with(&sys, &out, &ag, &f, 0.01, &opts).unwrap();
    assert_eq!(modal.y, fresh.y);
    assert_eq!(modal.coordinates, Coordinates::Modal);
    let phys = simulate_second_order_with(
        &sys,
        &out,
        &ag,
        &f,
        0.01,
        &opts.clone().with_coordinates(Coordinates::Physical),
    )
    .unwrap();
    // rounding of two different paths over 1200 steps: 0.7e-12 to 5e-12 of each output's
    // peak over the seeds 20-39, 1.1e-12 at this one
    let d = rel_dev(&modal.y, &phys.y);
    assert!(d < 2e-12, "{d:e}");
}

/// The same on the ASCE 20-story benchmark frame (291 DOFs, a wide spectrum), 600 steps.
#[test]
fn modal_plan_equals_physical_newmark_on_the_benchmark_frame() {
    let b = plumb_structure::presets::benchmark20_building().unwrap();
    let (n, nf) = (b.ndof(), b.nfloors());
    let w = b.floor_map();
    let mut out = SecondOrderOutputs::zeros(2 * nf, n, 0);
    for i in 0..nf {
        for j in 0..n {
            out.displacement[(i, j)] = w[(i, j)];
            out.acceleration[(nf + i, j)] = w[(i, j)];
        }
        out.ground[nf + i] = 1.0;
    }
    let sys = SecondOrderSystem::new(
        b.mass().clone(),
        b.damping().clone(),
        b.stiffness().clone(),
        b.ground_influence().to_vec(),
        Mat::zeros(n, 0),
    )
    .unwrap();
    let ag = ground(600);
    let opts = SecondOrderOptions::default();
    let modal = ModalSecondOrderPlan::new(&sys, &out, 0.01, &opts)
        .unwrap()
        .run(&ag, &[])
        .unwrap();
    let phys = simulate_second_order_with(
        &sys,
        &out,
        &ag,
        &[],
        0.01,
        &opts.with_coordinates(Coordinates::Physical),
    )
    .unwrap();
    let d = rel_dev(&modal.y, &phys.y);
    // rounding, amplified by the stiff high modes through (u1 - u0) / (beta h^2) (observed
    // 1.5e-11; the numpy loop on the same frame differs from either by as much)
    assert!(d < 5e-11, "{d:e}");
}

/// A plan needs classical damping and modal coordinates: typed errors otherwise.
#[test]
fn modal_plan_refuses_non_classical_damping_and_physical_coordinates() {
    let n = 4;
    let out = outputs(n, 0);
    let sys = system(&building(n, false), 0);
    let e = ModalSecondOrderPlan::new(&sys, &out, 0.01, &SecondOrderOptions::default());
    assert!(
        matches!(
            e,
            Err(SimError::InvalidOption {
                what: "coordinates",
                ..
            })
        ),
        "{e:?}"
    );
    let sys = system(&building(n, true), 0);
    let opts = SecondOrderOptions::default().with_coordinates(Coordinates::Physical);
    let e = ModalSecondOrderPlan::new(&sys, &out, 0.01, &opts);
    assert!(
        matches!(
            e,
            Err(SimError::InvalidOption {
                what: "coordinates",
                ..
            })
        ),
        "{e:?}"
    );
    let plan = ModalSecondOrderPlan::new(&sys, &out, 0.01, &SecondOrderOptions::default()).unwrap();
    assert!(matches!(
        plan.run(&[], &[]),
        Err(SimError::InputLength { .. })
    ));
}

//! The modal recursion against independent references: the closed-form response of two modes
//! to a ramp, and the exact FOH recursion on plumb-lti's discrete matrices evaluated in
//! double-double arithmetic (the "exact recursion" the error bound speaks of), and the dense
//! recursion; the fallback of `Auto` on an ill-conditioned transformation.
#![allow(clippy::needless_range_loop)]

mod common;

use common::*;
use faer::linalg::solvers::DenseSolveCore;
use faer::Mat;
use plumb_lti::StateSpace;
use plumb_sim::{
    lsim_with, ClosedLoop, Divergence, Hold, Kernel, LsimMethod, LsimOptions, LsimPath, LsimPlan,
    ModalOptions, Recording, SimError,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------- double-double reference
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `acc + a b` in double-double (a, b doubles).
fn dd_fma(acc: (f64, f64), a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    let e = a.mul_add(b, -p);
    let (s, t) = two_sum(acc.0, p);
    let t = t + e + acc.1;
    let hi = s + t;
    (hi, t - (hi - s))
}

/// `x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1]`, `y[k] = C x[k] + D u[k]` (or the states)
/// with plumb-lti's discrete matrices taken as exact and the arithmetic in double-double.
fn exact_recursion(
    sys: &StateSpace,
    u: &[Vec<f64>],
    dt: f64,
    hold: Hold,
    x0: Option<&[f64]>,
    record_states: bool,
) -> Vec<Vec<f64>> {
    let (n, m) = (sys.nstates(), sys.ninputs());
    let (phi, g0, g1) = match hold {
        Hold::Foh => {
            let f = sys.c2d_foh(dt).unwrap();
            (f.phi, f.gamma0, f.gamma1)
        }
        Hold::Zoh => {
            let z = sys.c2d_zoh(dt).unwrap();
            (z.a, z.b, Mat::zeros(n, m))
        }
    };
    let steps = u[0].len();
    let mut x: Vec<(f64, f64)> = (0..n).map(|i| (x0.map_or(0.0, |x| x[i]), 0.0)).collect();
    let p = if record_states { n } else { sys.noutputs() };
    let mut y = vec![Vec::with_capacity(steps); p];
    for k in 0..steps {
        for i in 0..p {
            if record_states {
                y[i].push(x[i].0 + x[i].1);
            } else {
                let mut acc = (0.0, 0.0);
                for j in 0..n {
                    acc = dd_fma(acc, sys.c[(i, j)], x[j].0);
                    acc = dd_fma(acc, sys.c[(i, j)], x[j].1);
                }
                for j in 0..m {
                    acc = dd_fma(acc, sys.d[(i, j)], u[j][k]);
                }
                y[i].push(acc.0 + acc.1);
            }
        }
        if k + 1 == steps {
            break;
        }
        let mut next = vec![(0.0, 0.0); n];
        for i in 0..n {
            let mut acc = (0.0, 0.0);
            for j in 0..n {
                acc = dd_fma(acc, phi[(i, j)], x[j].0);
                acc = dd_fma(acc, phi[(i, j)], x[j].1);
            }
            for j in 0..m {
                acc = dd_fma(acc, g0[(i, j)], u[j][k]);
                acc = dd_fma(acc, g1[(i, j)], u[j][k + 1]);
            }
            next[i] = acc;
        }
        x = next;
    }
    y
}

/// max over signals of max_k |a - b| / peak |b|.
fn rel_dev(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| max_diff(x, y) / peak(y).max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max)
}

fn opts(method: LsimMethod) -> LsimOptions {
    LsimOptions::default().with_method(method)
}

// ---------------------------------------------------------------- systems
/// Uniform shear building of `stories` stories (2.2e5 kg, 1.06e8 N/m per story), Rayleigh
/// damping 5 % in modes 1 and min(5, stories) from the closed-form frequencies of the uniform
/// chain, ground acceleration in, inter-story drifts out.
fn uniform_building(stories: usize) -> StateSpace {
    let (mass, k) = (2.2e5_f64, 1.06e8_f64);
    let n = stories;
    let omega = |j: usize| {
        let x = (2 * j - 1) as f64 * std::f64::consts::PI / (2.0 * (2 * n + 1) as f64);
        2.0 * (k / mass).sqrt() * x.sin()
    };
    let (wi, wj) = (omega(1), omega(5.min(n)));
    let zeta = 0.05;
    let (a0, a1) = if n == 1 {
        (0.0, 2.0 * zeta / wi)
    } else {
        (2.0 * zeta * wi * wj / (wi + wj), 2.0 * zeta / (wi + wj))
    };
    let kmat = Mat::from_fn(n, n, |i, j| {
        if i == j {
            if i + 1 < n {
                2.0 * k
            } else {
                k
            }
        } else if i.abs_diff(j) == 1 {
            -k
        } else {
            0.0
        }
    });
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| {
        if i < n {
            (j == n + i) as u8 as f64
        } else {
            let r = i - n;
            let c = j % n;
            let kk = kmat[(r, c)] / mass;
            if j < n {
                -kk
            } else {
                -(a1 * kk + if r == c { a0 } else { 0.0 })
            }
        }
    });
    let b = Mat::from_fn(2 * n, 1, |i, _| if i >= n { -1.0 } else { 0.0 });
    let c = Mat::from_fn(n, 2 * n, |i, j| {
        if j == i {
            1.0
        } else if i > 0 && j == i - 1 {
            -1.0
        } else {
            0.0
        }
    });
    StateSpace::new(a, b, c, Mat::zeros(n, 1)).unwrap()
}

/// A random stable system: A = Q (D + N) Q' with D's poles between -0.2 and -8 rad/s (real
/// and complex, lightly damped), N a small strictly-upper-triangular coupling.
fn random_stable(n: usize, m: usize, p: usize, seed: u64) -> StateSpace {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = Mat::<f64>::zeros(n, n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && rng.random_bool(0.7) {
            let w = rng.random_range(0.5..20.0);
            let s = -rng.random_range(0.01..0.1) * w;
            t[(i, i)] = s;
            t[(i + 1, i + 1)] = s;
            t[(i, i + 1)] = w;
            t[(i + 1, i)] = -w;
            i += 2;
        } else {
            t[(i, i)] = -rng.random_range(0.2..8.0);
            i += 1;
        }
    }
    for j in 0..n {
        for i in 0..j {
            if t[(i, j)] == 0.0 {
                t[(i, j)] = 0.3 * rng.random_range(-1.0..1.0);
            }
        }
    }
    let q = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0))
        .qr()
        .compute_Q();
    let a = &q * &t * q.transpose();
    let b = Mat::from_fn(n, m, |_, _| rng.random_range(-1.0..1.0));
    let c = Mat::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0));
    let d = Mat::from_fn(p, m, |_, _| 0.1 * rng.random_range(-1.0..1.0));
    StateSpace::new(a, b, c, d).unwrap()
}

fn ramp_and_chirp(m: usize, steps: usize, dt: f64) -> Vec<Vec<f64>> {
    (0..m)
        .map(|j| {
            (0..steps)
                .map(|k| {
                    let t = k as f64 * dt;
                    (1.0 + j as f64) * (t * (0.7 + j as f64)).sin() + 0.1 * t
                })
                .collect()
        })
        .collect()
}

// ---------------------------------------------------------------- tests
/// Two decoupled modes hidden behind a well-conditioned similarity, driven by a ramp
/// `u = a t` (linear between samples, so FOH is exact): the sum of the two closed-form SDOF
/// ramp responses `x'' + 2 zeta w x' + w^2 x = a t` from rest.
#[test]
fn two_modes_under_a_ramp_match_the_closed_form() {
    let modes = [(2.0_f64, 0.02_f64), (15.0, 0.05)];
    let ramp = 0.3;
    let mut a = Mat::<f64>::zeros(4, 4);
    for (i, &(w, z)) in modes.iter().enumerate() {
        a[(2 * i, 2 * i + 1)] = 1.0;
        a[(2 * i + 1, 2 * i)] = -w * w;
        a[(2 * i + 1, 2 * i + 1)] = -2.0 * z * w;
    }
    let b = Mat::from_fn(4, 1, |i, _| (i % 2) as f64);
    let c = Mat::from_fn(1, 4, |_, j| ((j + 1) % 2) as f64);
    // x = T x~: hide the structure (T well conditioned, not orthogonal)
    let t = Mat::from_fn(4, 4, |i, j| {
        if i == j {
            2.0
        } else {
            0.3 * ((i + 2 * j) as f64).sin()
        }
    });
    let ti = t.full_piv_lu().inverse();
    let sys = StateSpace::new(&ti * &a * &t, &ti * &b, &c * &t, Mat::zeros(1, 1)).unwrap();
    let (dt, steps) = (0.01, 3000);
    let u = vec![(0..steps)
        .map(|k| ramp * k as f64 * dt)
        .collect::<Vec<f64>>()];
    let exact: Vec<f64> = (0..steps)
        .map(|k| {
            let tk = k as f64 * dt;
            modes
                .iter()
                .map(|&(w, z)| {
                    let wd = w * (1.0 - z * z).sqrt();
                    let c1 = ramp / (w * w) * (2.0 * z / w);
                    let c2 = (z * w * c1 - ramp / (w * w)) / wd;
                    ramp / (w * w) * (tk - 2.0 * z / w)
                        + (-z * w * tk).exp() * (c1 * (wd * tk).cos() + c2 * (wd * tk).sin())
                })
                .sum()
        })
        .collect();
    for method in [LsimMethod::Modal, LsimMethod::Dense] {
        let h = lsim_with(&sys, &u, dt, &opts(method)).unwrap();
        let dev = max_diff(&h.signals[0], &exact) / peak(&exact);
        assert!(dev < 1e-10, "{method:?}: {dev:e}");
        let rep = h.report.unwrap();
        let want = if method == LsimMethod::Modal {
            LsimPath::Modal
        } else {
            LsimPath::Dense
        };
        assert_eq!(rep.path, want);
    }
}

/// A 20-story building (40 states, 20 drifts) under El Centro: Auto takes the modal path (a
/// single call of the record's length pays for the decomposition), its result is within 1e-9
/// of the peaks of the exact recursion, and the reported bound holds.
#[test]
fn building_modal_matches_the_exact_recursion() {
    let sys = uniform_building(20);
    let (ag, dt, _) = el_centro();
    let u = vec![ag.clone()];
    let exact = exact_recursion(&sys, &u, dt, Hold::Foh, None, false);
    let h = lsim_with(&sys, &u, dt, &opts(LsimMethod::Auto)).unwrap();
    let rep = h.report.clone().unwrap();
    assert_eq!(rep.path, LsimPath::Modal, "{rep:?}");
    let m = rep.modal.unwrap();
    assert!(m.largest_block <= 2 && m.cond < 1e4, "{m:?}");
    // drifts see each classically damped mode through one combination of its coordinates
    assert!(m.output_states < 30, "{m:?}");
    let dev = rel_dev(&h.signals, &exact);
    let bound = m.error_bound.unwrap();
    assert!(dev < 1e-11, "deviation {dev:e}");
    assert!(
        dev <= bound && bound < 1e-10,
        "deviation {dev:e}, bound {bound:e}"
    );
    let dense = lsim_with(&sys, &u, dt, &opts(LsimMethod::Dense)).unwrap();
    assert!(rel_dev(&dense.signals, &exact) < 1e-11);
    assert_eq!(dense.report.unwrap().path, LsimPath::Dense);
}

/// The 20-state seed closed loop of the benches (plant with a dynamic controller) from the
/// ground acceleration to its outputs: Auto's modal result against the exact recursion.
#[test]
fn closed_loop_modal_matches_the_exact_recursion() {
    let b = seed_building();
    let (p, phys, k) = (plant_10w(&b), physical(&b), controller_10(2.0, 0.002));
    let cl = ClosedLoop::new(&p, 5, 5, &phys, Some(&k)).unwrap();
    let sys = cl.system().select_inputs(&[0]).unwrap();
    let (ag, dt, _) = el_centro();
    let steps = 1500;
    let u = vec![ag[..steps].to_vec()];
    let exact = exact_recursion(&sys, &u, dt, Hold::Foh, None, false);
    // a plan kept for reuse: Auto does not count the decomposition against one run
    let plan = LsimPlan::new(&sys, dt, Hold::Foh, &Recording::Outputs).unwrap();
    let h = plan
        .run(&u, None, Divergence::default(), Kernel::default())
        .unwrap();
    let rep = h.report.clone().unwrap();
    assert_eq!(rep.path, LsimPath::Modal, "{rep:?}");
    let bound = rep.modal.unwrap().error_bound.unwrap();
    let dev = rel_dev(&h.signals, &exact);
    assert!(
        dev <= bound && dev < 1e-10,
        "deviation {dev:e}, bound {bound:e}"
    );
}

/// Initial state, several inputs, states and outputs recorded, both holds.
#[test]
fn initial_state_states_and_both_holds() {
    let sys = random_stable(16, 3, 4, 11);
    let dt = 0.02;
    let u = ramp_and_chirp(3, 800, dt);
    let x0: Vec<f64> = (0..16).map(|i| (i as f64 * 0.9).cos()).collect();
    for hold in [Hold::Foh, Hold::Zoh] {
        for (record, states) in [(Recording::States, true), (Recording::Outputs, false)] {
            let exact = exact_recursion(&sys, &u, dt, hold, Some(&x0), states);
            let mut o = LsimOptions::default();
            o.x0 = Some(x0.clone());
            o.hold = hold;
            o.record = record.clone();
            o.method = LsimMethod::Modal;
            let h = lsim_with(&sys, &u, dt, &o).unwrap();
            let bound = h
                .report
                .as_ref()
                .unwrap()
                .modal
                .as_ref()
                .unwrap()
                .error_bound
                .unwrap();
            let dev = rel_dev(&h.signals, &exact);
            assert!(
                dev <= bound && dev < 1e-11,
                "{hold:?} {record:?}: {dev:e} / {bound:e}"
            );
            let dense = lsim_with(&sys, &u, dt, &o.with_method(LsimMethod::Dense)).unwrap();
            let fs = max_diff(&h.final_state, &dense.final_state) / peak(&dense.final_state);
            assert!(fs < 1e-11, "final state {fs:e}");
        }
    }
}

/// A system whose eigenvectors are nearly parallel (condition ~1e6, squared by the decoupling): Auto falls back to the
/// dense recursion (bit for bit the Dense result) and says why; forced Modal reports a bound
/// that covers its actual deviation.
#[test]
fn ill_conditioned_transformation_falls_back() {
    // two real poles 1e-3 apart coupled by 1e3: eigenvector condition ~1e6
    let a = faer::mat![
        [-1.0, 1e3, 0.0, 0.0],
        [0.0, -1.001, 0.0, 0.0],
        [0.0, 0.0, -0.1, 3.0],
        [0.0, 0.0, -3.0, -0.1]
    ];
    let q = Mat::from_fn(4, 4, |i, j| ((i * 4 + j) as f64 * 1.3).sin())
        .qr()
        .compute_Q();
    let sys = StateSpace::new(
        q.transpose() * &a * &q,
        Mat::from_fn(4, 1, |i, _| 1.0 + i as f64),
        Mat::from_fn(2, 4, |i, j| ((i + j) as f64).cos()),
        Mat::zeros(2, 1),
    )
    .unwrap();
    let dt = 0.01;
    let u = ramp_and_chirp(1, 1000, dt);
    // pmax huge: decouple whatever the cost, so the transformation is ill-conditioned
    let mut modal = ModalOptions::default();
    modal.pmax = 1e12;
    let o = |method| {
        let mut o = LsimOptions::default().with_method(method);
        o.modal = modal;
        o
    };
    let dense = lsim_with(&sys, &u, dt, &o(LsimMethod::Dense)).unwrap();
    let forced = lsim_with(&sys, &u, dt, &o(LsimMethod::Modal)).unwrap();
    let m = forced.report.as_ref().unwrap().modal.clone().unwrap();
    assert!(m.cond > 1e8, "{m:?}");
    let exact = exact_recursion(&sys, &u, dt, Hold::Foh, None, false);
    let dev = rel_dev(&forced.signals, &exact);
    let bound = m.error_bound.unwrap();
    assert!(dev <= bound, "deviation {dev:e} above the bound {bound:e}");
    // Auto: forced to consider modal despite the tiny system, it must refuse
    let mut auto = LsimOptions::default();
    auto.modal = modal;
    let h = lsim_with(&sys, &u, dt, &auto).unwrap();
    let rep = h.report.clone().unwrap();
    assert_eq!(rep.path, LsimPath::Dense);
    assert!(rep.fallback.is_some());
    assert_eq!(h.signals, dense.signals);
    // a single short call does not pay for the decomposition of a larger system
    let big = random_stable(30, 1, 2, 8);
    let short = ramp_and_chirp(1, 200, dt);
    let rep = lsim_with(&big, &short, dt, &LsimOptions::default())
        .unwrap()
        .report
        .unwrap();
    assert_eq!(rep.path, LsimPath::Dense);
    assert!(rep.fallback.unwrap().contains("steps save"));
    // with the default pmax the close poles stay one cluster, and the modal result is accurate
    let clustered = lsim_with(&sys, &u, dt, &opts(LsimMethod::Modal)).unwrap();
    let m = clustered.report.unwrap().modal.unwrap();
    assert!(m.largest_block >= 2 && m.cond < 1e6, "{m:?}");
    assert!(rel_dev(&clustered.signals, &exact) < 1e-11);
}

/// An unstable system diverges on the modal path at the same sample as on the dense one.
#[test]
fn modal_divergence_matches_dense() {
    let mut sys = random_stable(10, 1, 2, 5);
    for i in 0..10 {
        sys.a[(i, i)] += 1.0;
    }
    let dt = 0.01;
    let u = ramp_and_chirp(1, 3000, dt);
    let err = |method| match lsim_with(&sys, &u, dt, &opts(method)) {
        Err(SimError::Diverged { time, .. }) => time,
        other => panic!("{method:?}: expected divergence, got {other:?}"),
    };
    let (td, tm) = (err(LsimMethod::Dense), err(LsimMethod::Modal));
    assert!((td - tm).abs() <= dt * 1.01, "dense {td}, modal {tm}");
}

/// Options out of range are typed errors.
#[test]
fn bad_modal_options_are_errors() {
    let sys = random_stable(6, 1, 1, 3);
    let u = ramp_and_chirp(1, 10, 0.01);
    let mut o = LsimOptions::default().with_method(LsimMethod::Modal);
    o.modal.tolerance = f64::NAN;
    assert!(matches!(
        lsim_with(&sys, &u, 0.01, &o),
        Err(SimError::InvalidOption { .. })
    ));
}

/// A system that does not decouple at all (one defective eigenvalue: a 40-state Jordan-like
/// chain) is refused by `Auto` for the cost of its modal step, from the block structure alone,
/// and simulated densely.
#[test]
fn one_cluster_is_refused_for_its_cost() {
    let n = 40;
    let a = Mat::from_fn(n, n, |i, j| {
        if i == j {
            -0.5
        } else if j == i + 1 {
            0.8
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(n, 1, |i, _| if i + 1 == n { 1.0 } else { 0.0 });
    let c = Mat::from_fn(3, n, |i, j| if j == 10 * i { 1.0 } else { 0.0 });
    let sys = StateSpace::new(a, b, c, Mat::zeros(3, 1)).unwrap();
    let dt = 0.01;
    let u = ramp_and_chirp(1, 6000, dt);
    let auto = lsim_with(&sys, &u, dt, &LsimOptions::default()).unwrap();
    let rep = auto.report.clone().unwrap();
    assert_eq!(rep.path, LsimPath::Dense);
    assert!(
        rep.fallback
            .as_deref()
            .is_some_and(|r| r.contains("not cheaper")),
        "{rep:?}"
    );
    let dense = lsim_with(&sys, &u, dt, &opts(LsimMethod::Dense)).unwrap();
    assert_eq!(auto.signals, dense.signals);
}

//! The test reference of tests/common/oracle.rs checked against closed forms, so that the
//! synthesis tests built on it compare plumb with something known: the swept norm on
//! resonances, the eigenvector Riccati solver on scalar equations, the DGKF optimum on
//! plants with a closed-form gamma_opt, the closed loop against the frequency-domain LFT,
//! the Lyapunov H2 norm; and a controller claimed at a level below its norm fails the check.

mod common;

use common::oracle::{self, Sys, M};
use common::{m, plant, scalar_output_plant};
use faer::Mat;
use plumb_lti::StateSpace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn sys(a: &[f64], b: &[f64], c: &[f64], d: &[f64], n: usize, nu: usize, ny: usize) -> Sys {
    Sys {
        a: M::from_row_slice(n, n, a),
        b: M::from_row_slice(n, nu, b),
        c: M::from_row_slice(ny, n, c),
        d: M::from_row_slice(ny, nu, d),
    }
}

/// Second order `k w0^2 / (s^2 + 2 zeta w0 s + w0^2)`: peak `k / (2 zeta sqrt(1 - zeta^2))` at
/// `w0 sqrt(1 - 2 zeta^2)`, H2 norm `k sqrt(w0 / (4 zeta))`.
fn second_order(k: f64, w0: f64, zeta: f64) -> Sys {
    sys(
        &[0.0, 1.0, -w0 * w0, -2.0 * zeta * w0],
        &[0.0, k * w0 * w0],
        &[1.0, 0.0],
        &[0.0],
        2,
        1,
        1,
    )
}

#[test]
fn the_sweep_finds_closed_form_peaks() {
    // first order 1 / (s + 2): 1/2 at w = 0
    let first = sys(&[-2.0], &[1.0], &[1.0], &[0.0], 1, 1, 1);
    let p = oracle::hinf_sweep(&first);
    assert!((p.norm - 0.5).abs() <= 1e-15, "{p:?}");
    let mut worst: f64 = 0.0;
    for (k, w0, zeta) in [(1.0, 7.0, 0.01), (2.5, 0.3, 0.2), (1.0, 4e3, 1e-3)] {
        let s = second_order(k, w0, zeta);
        let exact = k / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
        let p = oracle::hinf_sweep(&s);
        let rel = p.norm / exact - 1.0;
        worst = worst.max(rel.abs());
        // the golden-section search reaches the peak to rounding (seen 2.2e-16, 100x that)
        assert!(rel.abs() < 2e-14, "w0 {w0}, zeta {zeta}: {p:?} vs {exact}");
        let wp = w0 * (1.0 - 2.0 * zeta * zeta).sqrt();
        assert!(
            (p.frequency / wp - 1.0).abs() < 1e-5,
            "{} vs {wp}",
            p.frequency
        );
    }
    // MIMO: the larger of two decoupled peaks, plus a feedthrough that dominates neither
    let a = second_order(1.0, 2.0, 0.05);
    let b = second_order(3.0, 30.0, 0.3);
    let mut blk = M::zeros(4, 4);
    blk.view_mut((0, 0), (2, 2)).copy_from(&a.a);
    blk.view_mut((2, 2), (2, 2)).copy_from(&b.a);
    let mimo = Sys {
        a: blk,
        b: M::from_row_slice(4, 2, &[0.0, 0.0, 4.0, 0.0, 0.0, 0.0, 0.0, 2700.0]),
        c: M::from_row_slice(2, 4, &[1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]),
        d: M::from_row_slice(2, 2, &[0.0, 0.0, 0.0, 0.1]),
    };
    let p = oracle::hinf_sweep(&mimo);
    let exact = 1.0 / (2.0 * 0.05 * (1.0 - 0.0025f64).sqrt());
    assert!((p.norm / exact - 1.0).abs() < 2e-14, "{p:?} vs {exact}");
    println!("sweep on closed forms: worst relative error {worst:.1e}");
}

#[test]
fn eigenvector_riccati_solutions_match_closed_forms() {
    // scalar 2 a x - g x^2 + q = 0: x = (a + sqrt(a^2 + g q)) / g, with g < 0 too (the
    // H-infinity equations' indefinite G) where a < 0 keeps a stabilising solution
    for (a, g, q) in [
        (1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0),
        (-3.0, -0.5, 1.0),
        (0.0, 4.0, 1e4),
    ] {
        let r = oracle::care_eigvec(
            &M::from_element(1, 1, a),
            &M::from_element(1, 1, g),
            &M::from_element(1, 1, q),
        )
        .unwrap();
        let exact = (a + (a * a + g * q).sqrt()) / g;
        assert!(
            (r.x[(0, 0)] / exact - 1.0).abs() < 1e-14,
            "a {a} g {g} q {q}: {} vs {exact}",
            r.x[(0, 0)]
        );
    }
    // random order 6: residual at rounding level and A - G X stable
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut r = || rng.random_range(-1.0..1.0);
    let a = M::from_fn(6, 6, |_, _| r());
    let b = M::from_fn(6, 2, |_, _| r());
    let c = M::from_fn(3, 6, |_, _| r());
    let (g, q) = (&b * b.transpose(), c.transpose() * &c);
    let sol = oracle::care_eigvec(&a, &g, &q).unwrap();
    assert!(sol.residual < 1e-14, "residual {:e}", sol.residual);
    assert!(oracle::max_real_pole(&(&a - &g * &sol.x)) < 0.0);
    // no stabilising solution: x' = x, G = 0 (nothing to control), Q = 1
    assert!(oracle::care_eigvec(
        &M::from_element(1, 1, 1.0),
        &M::from_element(1, 1, 0.0),
        &M::from_element(1, 1, 1.0)
    )
    .is_none());
}

/// gamma_opt of x' = a x + w1 + u, z = [x; u], y = x + w2 (closed form: the root of
/// gamma b = a + sqrt(a^2 + b), b = 1 - gamma^-2), by bisection.
fn scalar_output_gamma_opt(a: f64) -> f64 {
    let h = |g: f64| {
        let b = 1.0 - 1.0 / (g * g);
        g * b - a - (a * a + b).sqrt()
    };
    let (mut lo, mut hi) = (1.0 + 1e-12, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if h(mid) > 0.0 {
            hi = mid
        } else {
            lo = mid
        }
    }
    hi
}

#[test]
fn the_dgkf_optimum_matches_closed_forms() {
    for a in [0.0, 1.0, 3.0] {
        let p = scalar_output_plant(a);
        let (lo, hi) = common::reference_gamma_opt(&p, 1, 1, 1.0, 10.0, 1e-12);
        let exact = scalar_output_gamma_opt(a);
        assert!(
            lo <= exact * (1.0 + 1e-10) && hi >= exact * (1.0 - 1e-10),
            "a {a}: [{lo}, {hi}] vs {exact}"
        );
    }
    // hinfsyn's doc example, the plant above with a = 1 written out: gamma_opt = 1 + sqrt(3)
    let p = StateSpace::new(
        faer::mat![[1.0]],
        faer::mat![[1.0, 0.0, 1.0]],
        faer::mat![[1.0], [0.0], [1.0]],
        faer::mat![[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]],
    )
    .unwrap();
    let (lo, hi) = common::reference_gamma_opt(&p, 1, 1, 1.0, 10.0, 1e-12);
    let exact = 1.0 + 3f64.sqrt();
    assert!(lo <= exact * (1.0 + 1e-10) && hi >= exact * (1.0 - 1e-10));
    // D11: z1 = 2 w1 directly on top of the scalar plant: nothing below 2 meets the
    // conditions
    let mut d11 = Mat::<f64>::zeros(2, 2);
    d11[(0, 0)] = 2.0;
    let p = plant(
        m(1, 1, &[0.0]),
        m(1, 2, &[1.0, 0.0]),
        m(1, 1, &[1.0]),
        m(2, 1, &[1.0, 0.0]),
        m(1, 1, &[1.0]),
        d11,
        m(2, 1, &[0.0, 1.0]),
        m(1, 2, &[0.0, 1.0]),
        Mat::zeros(1, 1),
    );
    let l = oracle::dgkf(&oracle::blocks(&p, 1, 1), 1.99);
    assert!(!l.d11_ok && !l.feasible);
}

fn randm(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0))
}

#[test]
fn the_closed_loop_matches_the_frequency_domain_lft() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut worst: f64 = 0.0;
    for trial in 0..10 {
        let (n, nk, nw, nz, nu, ny) = (3 + trial % 3, trial % 4, 2, 3, 2, 2);
        let p = StateSpace::new(
            randm(&mut rng, n, n),
            randm(&mut rng, n, nw + nu),
            randm(&mut rng, nz + ny, n),
            randm(&mut rng, nz + ny, nw + nu),
        )
        .unwrap();
        let k = StateSpace::new(
            randm(&mut rng, nk, nk),
            randm(&mut rng, nk, ny),
            randm(&mut rng, nu, nk),
            randm(&mut rng, nu, ny) * faer::Scale(0.3),
        )
        .unwrap();
        let cl = oracle::closed_loop(&p, &k, ny, nu);
        for w in [0.0, 0.37, 2.0, 15.0] {
            let g = oracle::response(&cl, w).unwrap();
            let h = oracle::lft_response(&p, &k, ny, nu, w).unwrap();
            let rel = (&g - &h).norm() / h.norm();
            worst = worst.max(rel);
            // rounding of two different evaluations (seen 5.4e-15, 100x that)
            assert!(rel < 5e-13, "trial {trial}, w {w}: {rel:e}");
        }
    }
    println!("closed loop against the frequency-domain LFT: worst {worst:.1e}");
}

#[test]
fn the_lyapunov_h2_norm_matches_closed_forms() {
    let first = sys(&[-2.0], &[1.0], &[1.0], &[0.0], 1, 1, 1);
    let (h2, res) = oracle::h2_lyapunov(&first).unwrap();
    assert!((h2 - 0.5).abs() < 1e-15 && res < 1e-15, "{h2} {res:e}");
    for (k, w0, zeta) in [(1.0, 7.0, 0.01), (2.5, 0.3, 0.2)] {
        let (h2, _) = oracle::h2_lyapunov(&second_order(k, w0, zeta)).unwrap();
        let exact = k * (w0 / (4.0 * zeta)).sqrt();
        assert!((h2 / exact - 1.0).abs() < 1e-12, "{h2} vs {exact}");
    }
    // a feedthrough has no finite H2 norm
    assert!(oracle::h2_lyapunov(&sys(&[-1.0], &[1.0], &[1.0], &[0.1], 1, 1, 1)).is_none());
}

/// The separation formula on x' = a x + w1 + u, z = [x; u], y = x + w2: both Riccati
/// equations are `2 a s - s^2 + 1 = 0`, s = a + sqrt(a^2 + 1), F2 = -s, and the optimal cost
/// is `s + s^2 s`.
#[test]
fn the_h2_separation_formula_matches_the_scalar_closed_form() {
    for a in [-1.0, 0.0, 2.0] {
        let p = scalar_output_plant(a);
        let (h2, x, y) = oracle::h2_separation(&oracle::blocks(&p, 1, 1));
        let s = a + (a * a + 1.0f64).sqrt();
        assert!((x.x[(0, 0)] / s - 1.0).abs() < 1e-14 && (y.x[(0, 0)] / s - 1.0).abs() < 1e-14);
        let exact = (s + s * s * s).sqrt();
        assert!((h2 / exact - 1.0).abs() < 1e-14, "a {a}: {h2} vs {exact}");
    }
}

/// The check can fail: a controller is rejected at a level 0.1 % below its own closed-loop
/// norm, and an unstable loop is rejected.
#[test]
fn a_controller_above_its_level_fails_the_check() {
    let p = scalar_output_plant(1.0);
    let sol = plumb_synthesis::hinfsyn(&p, 1, 1, &plumb_synthesis::HinfOptions::default()).unwrap();
    let (stable, norm) = common::closed_loop_norm(&p, &sol.controller, 1, 1);
    assert!(stable);
    let claim = |gamma: f64| {
        std::panic::catch_unwind(|| {
            common::check_controller("claimed", &p, &sol.controller, (1, 1), gamma, &sol.achieved)
        })
    };
    assert!(claim(sol.gamma).is_ok());
    assert!(claim(norm * (1.0 - 1e-3)).is_err());
    // u = +2 y on x' = x + u: x' = 3 x, unstable
    let unstable = StateSpace::gain(faer::mat![[2.0]]).unwrap();
    assert!(!common::closed_loop_norm(&p, &unstable, 1, 1).0);
}

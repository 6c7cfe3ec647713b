//! The Hessenberg-form frequency response (Laub's method) against independent evaluations:
//! nalgebra's dense LU of `s I - A`, and the closed form of lightly damped modes seen
//! through a random orthogonal change of state basis.

mod common;

use common::*;
use faer::{c64, Mat};
use plumb_lti::StateSpace;

/// A random orthogonal matrix (Q of a QR factorisation, nalgebra).
fn orthogonal(r: &mut rand_chacha::ChaCha8Rng, n: usize) -> Mat<f64> {
    from_na(&to_na(&random_mat(r, n, n)).qr().q())
}

#[test]
fn hessenberg_evaluation_matches_a_dense_factorisation() {
    let mut r = rng(11);
    let points = [
        c64::new(0.0, 0.0),
        c64::new(0.0, 0.7),
        c64::new(0.0, 25.0),
        c64::new(-0.3, 2.0),
        c64::new(1.5, -4.0),
    ];
    // orders on both sides of the sizes the Hessenberg reduction skips (n <= 2)
    for (n, m, p) in [
        (1, 1, 1),
        (2, 2, 1),
        (3, 1, 2),
        (7, 2, 3),
        (20, 3, 4),
        (45, 4, 2),
    ] {
        let sys = random_stable(&mut r, n, m, p, true);
        let fr = sys.frequency_response().unwrap();
        for s in points {
            let g = to_cmat(&fr.eval_s(s).unwrap());
            let e = g_dense(&sys, s);
            let rel = (&g - &e).norm() / e.norm();
            assert!(rel < 1e-12, "n {n}, s {s:?}: {rel:e}");
        }
    }
}

#[test]
fn pivoting_on_the_subdiagonal_is_exercised() {
    // at s = 1 the first pivot of s I - A is 0: the elimination must swap rows
    let sys = StateSpace::new(
        mat(2, 2, &[1.0, 2.0, 3.0, 4.0]),
        mat(2, 1, &[1.0, -1.0]),
        mat(1, 2, &[0.5, 2.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    let s = c64::new(1.0, 0.0);
    let g = to_cmat(&sys.frequency_response().unwrap().eval_s(s).unwrap());
    let e = g_dense(&sys, s);
    assert!((&g - &e).norm() < 1e-14 * e.norm(), "{g} vs {e}");
}

#[test]
fn lightly_damped_modes_match_their_closed_form_in_any_basis() {
    // modes wn^2 / (s^2 + 2 zeta wn s + wn^2) in parallel, state basis scrambled by a random
    // orthogonal T (A = T' A_modal T is dense): at the resonances the response is 1 / (2 zeta)
    let modes = [(1e-4, 1.0), (0.02, 3.0), (5e-3, 17.0), (0.3, 60.0)];
    let n = 2 * modes.len();
    let mut a = Mat::<f64>::zeros(n, n);
    let mut b = Mat::<f64>::zeros(n, 1);
    let mut c = Mat::<f64>::zeros(1, n);
    for (k, &(zeta, wn)) in modes.iter().enumerate() {
        let i = 2 * k;
        a[(i, i + 1)] = 1.0;
        a[(i + 1, i)] = -wn * wn;
        a[(i + 1, i + 1)] = -2.0 * zeta * wn;
        b[(i + 1, 0)] = wn * wn;
        c[(0, i)] = 1.0;
    }
    let t = orthogonal(&mut rng(12), n);
    let sys = StateSpace::new(
        t.transpose() * &a * &t,
        t.transpose() * &b,
        &c * &t,
        Mat::zeros(1, 1),
    )
    .unwrap();
    let fr = sys.frequency_response().unwrap();
    let exact = |w: f64| {
        modes
            .iter()
            .map(|&(zeta, wn)| {
                c64::new(wn * wn, 0.0) / c64::new(wn * wn - w * w, 2.0 * zeta * wn * w)
            })
            .fold(c64::new(0.0, 0.0), |acc, g| acc + g)
    };
    let a_norm = sys.a.norm_l2();
    for w in [0.0, 0.5, 1.0, 1.0 + 1e-4, 3.0, 17.0, 59.0, 1e3] {
        let g = fr.at(w).unwrap()[(0, 0)];
        let e = exact(w);
        // rounding the basis change moves each pole by about eps ||A||, which changes the
        // response relatively by that over the pole's distance from jw (up to 1e4 here)
        let nearest = modes
            .iter()
            .map(|&(zeta, wn)| {
                let pole = c64::new(-zeta * wn, wn * (1.0 - zeta * zeta).sqrt());
                (c64::new(0.0, w) - pole).norm()
            })
            .fold(f64::INFINITY, f64::min);
        let tol = 10.0 * f64::EPSILON * a_norm / nearest.min(1.0) * e.norm();
        assert!((g - e).norm() < tol, "w {w}: {g:?} vs {e:?}");
        assert!((fr.sigma_max_at(w).unwrap() - g.norm()).abs() < 1e-12 * g.norm());
    }
}

#[test]
fn a_pole_on_the_axis_is_an_error() {
    // undamped oscillator at 2 rad/s and an integrator: the elimination meets an exact zero
    let osc = StateSpace::new(
        mat(2, 2, &[0.0, 1.0, -4.0, 0.0]),
        mat(2, 1, &[0.0, 1.0]),
        mat(1, 2, &[1.0, 0.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(osc.frequency_response().unwrap().at(2.0).is_err());
    assert!(osc.frequency_response().unwrap().at(1.0).is_ok());
    let integ = StateSpace::new(
        mat(1, 1, &[0.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    assert!(integ.dcgain().is_err());
    assert!(integ.frequency_response().unwrap().at(f64::NAN).is_err());
}

#[test]
fn a_badly_scaled_realisation_gives_the_same_response() {
    // x = T x~ with T = diag(10^-6 .. 10^6) in shuffled order: the same transfer matrix through a state matrix
    // whose entries span 24 orders of magnitude; without balancing, the orthogonal Hessenberg
    // reduction would mix them and lose the small ones
    let mut r = rng(13);
    let sys = random_stable(&mut r, 9, 2, 2, true);
    let n = sys.nstates();
    let t: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(-6.0 + 12.0 * ((4 * i) % n) as f64 / (n - 1) as f64))
        .collect();
    let scaled = StateSpace::new(
        Mat::from_fn(n, n, |i, j| sys.a[(i, j)] * t[j] / t[i]),
        Mat::from_fn(n, 2, |i, j| sys.b[(i, j)] / t[i]),
        Mat::from_fn(2, n, |i, j| sys.c[(i, j)] * t[j]),
        sys.d.clone(),
    )
    .unwrap();
    let fr = scaled.frequency_response().unwrap();
    for w in [0.0, 0.3, 2.0, 50.0] {
        let s = c64::new(0.0, w);
        let g = to_cmat(&fr.eval_s(s).unwrap());
        let e = g_dense(&sys, s);
        let rel = (&g - &e).norm() / e.norm();
        assert!(rel < 1e-12, "w {w}: {rel:e}");
    }
}

/// A loop whose time scales are far apart, as a building's closed loop with a near-optimal
/// H-infinity controller (poles at 1e8-1e10 rad/s, building modes near 1 rad/s): the slow
/// states feed fast ones through gains of their size, which feed back at order one. The
/// orthogonal Hessenberg reduction alone moved the slow part by eps ||A|| and the response
/// came out 1.0e-7 relative off against a dense LU on the original realisation (which keeps
/// the blocks apart); with the refinement step on the balanced A, 4.8e-14 (bound 10x that:
/// the unrefined error is 2000x above it).
#[test]
fn far_apart_time_scales_match_a_dense_factorisation() {
    let mut r = rng(41);
    let (ns, nf) = (8, 3);
    let slow = random_stable(&mut r, ns, 2, 2, false);
    let n = ns + nf;
    let fast = [-1e8, -1e9, -1e10];
    let (bf, cf) = (random_mat(&mut r, nf, ns), random_mat(&mut r, ns, nf));
    let a = Mat::from_fn(n, n, |i, j| match (i < ns, j < ns) {
        (true, true) => slow.a[(i, j)],
        (true, false) => cf[(i, j - ns)],
        // the fast states track the slow ones with gains of their own size
        (false, true) => -fast[i - ns] * bf[(i - ns, j)],
        (false, false) if i == j => fast[i - ns],
        (false, false) => 0.0,
    });
    let b = Mat::from_fn(n, 2, |i, j| if i < ns { slow.b[(i, j)] } else { 0.0 });
    let c = Mat::from_fn(2, n, |i, j| if j < ns { slow.c[(i, j)] } else { 0.0 });
    let sys = StateSpace::new(a, b, c, Mat::zeros(2, 2)).unwrap();
    let fr = sys.frequency_response().unwrap();
    let mut worst = 0.0f64;
    for w in [0.0, 0.03, 0.3, 1.0, 3.0, 30.0, 1e3, 1e6, 1e9] {
        let g = to_cmat(&fr.at(w).unwrap());
        let dense = g_dense(&sys, c64::new(0.0, w));
        worst = worst.max((g - &dense).norm() / dense.norm());
    }
    println!("far-apart time scales: worst relative difference from the dense LU {worst:.2e}");
    assert!(worst < 5e-13, "{worst:e}");
}

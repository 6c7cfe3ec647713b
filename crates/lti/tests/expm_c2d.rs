//! The matrix exponential against nalgebra and exact results; ZOH and FOH against closed
//! forms and exact ramp responses.

mod common;

use common::*;
use faer::Mat;
use plumb_lti::{expm, LtiError, StateSpace};

#[test]
fn expm_matches_nalgebra_over_norms() {
    let mut r = rng(7);
    let mut worst: f64 = 0.0;
    for &norm in &[1e-3, 1e-2, 0.1, 0.5, 1.5, 4.0, 10.0, 100.0, 1e3] {
        for n in [2usize, 5, 8] {
            let raw = random_mat(&mut r, n, n);
            let s = norm / plumb_norm1(&raw);
            let a = Mat::from_fn(n, n, |i, j| raw[(i, j)] * s);
            let ours = expm(a.as_ref()).unwrap();
            let theirs = from_na(&to_na(&a).exp());
            let e = rel_diff(&ours, &theirs);
            // exp is conditioned like ||A|| for these matrices: allow eps * norm * const
            let tol = 1e-13 * (1.0 + norm) * n as f64;
            assert!(e < tol, "norm {norm}, n {n}: rel diff {e:e} > {tol:e}");
            worst = worst.max(e / (1.0 + norm));
        }
    }
    eprintln!("expm vs nalgebra: worst rel diff / (1 + ||A||) = {worst:e}");
}

fn plumb_norm1(a: &Mat<f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

#[test]
fn expm_diagonalisable_exact() {
    let mut r = rng(11);
    let n = 5;
    // well-conditioned V: I + 0.3 * random
    let v = Mat::from_fn(n, n, |i, j| {
        (if i == j { 1.0 } else { 0.0 }) + 0.3 * (((i * 7 + j * 3) % 5) as f64 - 2.0) / 2.0
    });
    let vinv = from_na(&to_na(&v).try_inverse().unwrap());
    for &scale in &[1e-3, 0.2, 1.0, 7.0, 40.0] {
        let lam: Vec<f64> = (0..n)
            .map(|_| scale * rand::Rng::random_range(&mut r, -1.0..0.5))
            .collect();
        let a = &(&v * Mat::from_fn(n, n, |i, j| if i == j { lam[i] } else { 0.0 })) * &vinv;
        let exact =
            &(&v * Mat::from_fn(n, n, |i, j| if i == j { lam[i].exp() } else { 0.0 })) * &vinv;
        let e = rel_diff(&expm(a.as_ref()).unwrap(), &exact);
        eprintln!("diagonalisable, scale {scale}: rel diff {e:e}");
        assert!(e < 1e-12 * (1.0 + scale), "scale {scale}: {e:e}");
    }
}

/// Al-Mohy and Higham (2009), sec. 1 and Example 5.1: for the non-normal triangular
/// `[[l1, b], [0, l2]]` with large b, scaling by `||A||_1` (Higham 2005) overscales and the
/// squarings lose the small entries. Closed form: `[[e^l1, b (e^l1 - e^l2) / (l1 - l2)],
/// [0, e^l2]]`. Every entry must be accurate relative to itself.
#[test]
fn expm_non_normal_triangular_entrywise() {
    let mut worst: f64 = 0.0;
    for &(l1, l2, b) in &[
        (1.0, -1.0, 1e8),
        (-0.5, -3.7e4 * 1e-3, 1e9),
        (-2.0, -40.0, 1e6),
        (0.25, -8.0, 1e12),
    ] {
        let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
            (0, 0) => l1,
            (0, 1) => b,
            (1, 1) => l2,
            _ => 0.0,
        });
        let e = expm(a.as_ref()).unwrap();
        let exact = [
            (0, 0, f64::exp(l1)),
            (0, 1, b * (f64::exp(l1) - f64::exp(l2)) / (l1 - l2)),
            (1, 1, f64::exp(l2)),
        ];
        for (i, j, v) in exact {
            let rel = (e[(i, j)] - v).abs() / v.abs();
            worst = worst.max(rel);
            assert!(
                rel < 1e-12,
                "({l1}, {l2}, {b:e}) entry ({i},{j}): rel {rel:e}"
            );
        }
        assert_eq!(e[(1, 0)], 0.0);
    }
    eprintln!("non-normal triangular: worst entrywise relative error {worst:e}");
}

#[test]
fn expm_nilpotent_finite_series() {
    let n = 5;
    for &size in &[1e-2, 1.0, 30.0, 300.0] {
        let a = Mat::from_fn(n, n, |i, j| {
            if j > i {
                size * (1.0 + (i + 2 * j) as f64 * 0.1)
            } else {
                0.0
            }
        });
        // e^N = I + N + N^2/2 + N^3/6 + N^4/24 (N^5 = 0)
        let mut exact = Mat::<f64>::identity(n, n);
        let mut term = Mat::<f64>::identity(n, n);
        for k in 1..n {
            term = &term * &a;
            let f = (1..=k).map(|x| x as f64).product::<f64>();
            exact = &exact + &Mat::from_fn(n, n, |i, j| term[(i, j)] / f);
        }
        let e = rel_diff(&expm(a.as_ref()).unwrap(), &exact);
        eprintln!("nilpotent, size {size}: rel diff {e:e}");
        assert!(e < 1e-13, "size {size}: {e:e}");
    }
}

#[test]
fn expm_rotation_generator() {
    for &theta in &[1e-4, 0.3, 1.0, std::f64::consts::PI, 10.0, 100.0] {
        let a = mat(2, 2, &[0.0, -theta, theta, 0.0]);
        let exact = mat(2, 2, &[theta.cos(), -theta.sin(), theta.sin(), theta.cos()]);
        let e = rel_diff(&expm(a.as_ref()).unwrap(), &exact);
        eprintln!("rotation, theta {theta}: diff {e:e}");
        assert!(e < 1e-14 * (1.0 + theta), "theta {theta}: {e:e}");
    }
}

#[test]
fn expm_rejects_bad_input() {
    assert!(matches!(
        expm(Mat::<f64>::zeros(2, 3).as_ref()),
        Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
    ));
    let mut a = Mat::<f64>::zeros(2, 2);
    a[(0, 1)] = f64::NAN;
    assert!(matches!(
        expm(a.as_ref()),
        Err(LtiError::Dense(plumb_dense::DenseError::NonFinite { .. }))
    ));
    let big = mat(1, 1, &[1e4]);
    assert!(expm(big.as_ref()).is_err());
    assert_eq!(expm(Mat::<f64>::zeros(0, 0).as_ref()).unwrap().nrows(), 0);
}

fn scalar(a: f64, b: f64) -> StateSpace {
    StateSpace::new(
        mat(1, 1, &[a]),
        mat(1, 1, &[b]),
        mat(1, 1, &[1.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap()
}

#[test]
fn zoh_foh_scalar_closed_forms() {
    for &(a, b, h) in &[
        (-2.0, 3.0, 0.1),
        (0.5, -1.0, 0.02),
        (-50.0, 1e6, 0.01),
        (-1e-9, 2.0, 1.0),
    ] {
        let sys = scalar(a, b);
        let e = (a * h).exp();
        let g1 = b * (a * h).exp_m1() / a;
        // (e^x - 1 - x) / x^2, by its series when x is small (the closed form cancels)
        let x = a * h;
        let phi2 = if x.abs() < 1e-3 {
            0.5 + x / 6.0 + x * x / 24.0 + x * x * x / 120.0
        } else {
            (x.exp_m1() - x) / (x * x)
        };
        let g2 = b * h * phi2;
        let zoh = sys.c2d_zoh(h).unwrap();
        let foh = sys.c2d_foh(h).unwrap();
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
        assert!(rel(zoh.a[(0, 0)], e) < 1e-14);
        // rounding (seen 4.1e-16), 100x that
        assert!(
            rel(zoh.b[(0, 0)], g1) < 4e-14,
            "zoh gamma {} vs {g1}",
            zoh.b[(0, 0)]
        );
        assert!(rel(foh.phi[(0, 0)], e) < 1e-14);
        // the closed form (e^x - 1 - x) / x^2 itself loses about eps / x at x = 0.01 (seen
        // 1.3e-14), 100x that
        assert!(
            rel(foh.gamma1[(0, 0)], g2) < 1.5e-12,
            "foh gamma1 {} vs {g2}",
            foh.gamma1[(0, 0)]
        );
        assert!(
            rel(foh.gamma0[(0, 0)], g1 - g2) < 1.5e-12,
            "foh gamma0 {} vs {}",
            foh.gamma0[(0, 0)],
            g1 - g2
        );
        eprintln!(
            "a {a}, b {b}, h {h}: zoh {:e}, foh g0 {:e}, g1 {:e}",
            rel(zoh.b[(0, 0)], g1),
            rel(foh.gamma0[(0, 0)], g1 - g2),
            rel(foh.gamma1[(0, 0)], g2)
        );
    }
    // a = 0: an integrator
    let foh = scalar(0.0, 2.0).c2d_foh(0.5).unwrap();
    assert!((foh.gamma0[(0, 0)] - 0.5).abs() < 1e-15 && (foh.gamma1[(0, 0)] - 0.5).abs() < 1e-15);
    assert!(matches!(
        scalar(-1.0, 1.0).c2d_zoh(0.0),
        Err(LtiError::InvalidArgument { .. })
    ));
    assert!(matches!(
        scalar(-1.0, 1.0).c2d_foh(f64::NAN),
        Err(LtiError::InvalidArgument { .. })
    ));
}

/// Exact response of x'' + 2 zeta w x' + w^2 x = (t - t0)_+ from rest (position).
fn ramp_response(zeta: f64, w: f64, t: f64) -> f64 {
    if t <= 0.0 {
        return 0.0;
    }
    let alpha = 1.0 / (w * w);
    let beta = -2.0 * zeta / (w * w * w);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let c1 = -beta;
    let c2 = (zeta * w * c1 - alpha) / wd;
    alpha * t + beta + (-zeta * w * t).exp() * (c1 * (wd * t).cos() + c2 * (wd * t).sin())
}

#[test]
fn foh_reproduces_piecewise_linear_responses_exactly() {
    let (zeta, w) = (0.05, 6.0);
    let sys = StateSpace::new(
        mat(2, 2, &[0.0, 1.0, -w * w, -2.0 * zeta * w]),
        mat(2, 1, &[0.0, 1.0]),
        mat(1, 2, &[1.0, 0.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    let h = 0.05;
    let foh = sys.c2d_foh(h).unwrap();
    // u = sum_k s_k (t - t_k)_+ with kinks at samples: a ramp, then a triangle-like pulse.
    let kinks = [(0.0, 1.0), (2.0, -3.0), (3.5, 2.0)];
    let u = |t: f64| {
        kinks
            .iter()
            .map(|&(t0, s)| s * (t - t0).max(0.0))
            .sum::<f64>()
    };
    let exact = |t: f64| {
        kinks
            .iter()
            .map(|&(t0, s)| s * ramp_response(zeta, w, t - t0))
            .sum::<f64>()
    };
    let mut x = [0.0, 0.0];
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for k in 0..200 {
        let (t0, t1) = (k as f64 * h, (k + 1) as f64 * h);
        let (u0, u1) = (u(t0), u(t1));
        let nx = [
            foh.phi[(0, 0)] * x[0]
                + foh.phi[(0, 1)] * x[1]
                + foh.gamma0[(0, 0)] * u0
                + foh.gamma1[(0, 0)] * u1,
            foh.phi[(1, 0)] * x[0]
                + foh.phi[(1, 1)] * x[1]
                + foh.gamma0[(1, 0)] * u0
                + foh.gamma1[(1, 0)] * u1,
        ];
        x = nx;
        worst = worst.max((x[0] - exact(t1)).abs());
        peak = peak.max(exact(t1).abs());
    }
    eprintln!("FOH piecewise-linear response: max error {worst:e} (peak {peak:e})");
    assert!(worst < 1e-12 * peak.max(1.0), "FOH error {worst:e}");

    // ZOH is exact for a step: x'' + ... = 1, x -> 1/w^2
    let zoh = sys.c2d_zoh(h).unwrap();
    let mut x = [0.0, 0.0];
    for _ in 0..400 {
        x = [
            zoh.a[(0, 0)] * x[0] + zoh.a[(0, 1)] * x[1] + zoh.b[(0, 0)],
            zoh.a[(1, 0)] * x[0] + zoh.a[(1, 1)] * x[1] + zoh.b[(1, 0)],
        ];
    }
    let t = 400.0 * h;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let step =
        (1.0 - (-zeta * w * t).exp() * ((wd * t).cos() + zeta * w / wd * (wd * t).sin())) / (w * w);
    assert!((x[0] - step).abs() < 1e-13, "ZOH step {} vs {step}", x[0]);
}

#[test]
fn discretise_badly_scaled_input_matrix() {
    // B in newtons on a 2e5 kg mass: the B scaling must not cost accuracy.
    let (m, k, c) = (2e5, 1e8, 2e5 * 2.0 * 0.05 * (1e8f64 / 2e5).sqrt());
    let sys = StateSpace::new(
        mat(2, 2, &[0.0, 1.0, -k / m, -c / m]),
        mat(2, 1, &[0.0, 1e6 / m]),
        mat(1, 2, &[1.0, 0.0]),
        mat(1, 1, &[0.0]),
    )
    .unwrap();
    let h = 0.01;
    let zoh = sys.c2d_zoh(h).unwrap();
    // reference: Gamma = A^-1 (Phi - I) B
    let phi = expm(Mat::from_fn(2, 2, |i, j| sys.a[(i, j)] * h).as_ref()).unwrap();
    let ainv = from_na(&to_na(&sys.a).try_inverse().unwrap());
    let gamma = &(&ainv * &(&phi - &Mat::<f64>::identity(2, 2))) * &sys.b;
    let e = rel_diff(&zoh.b, &gamma);
    eprintln!("badly scaled ZOH: rel diff {e:e}");
    assert!(e < 1e-11);
    assert!(rel_diff(&zoh.a, &phi) < 1e-14);
}

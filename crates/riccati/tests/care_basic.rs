//! CARE against closed forms: scalar, diagonal, H-infinity-type indefinite G, LQR form.

mod common;
use common::*;
use faer::Mat;
use plumb_riccati::{care, care_lqr, care_with, CareMethod, CareOptions, RiccatiError};

fn both() -> [CareOptions; 2] {
    [
        CareOptions::default().with_method(CareMethod::Sign),
        CareOptions::default().with_method(CareMethod::Schur),
    ]
}

/// Scalar 2 a x - g x^2 + q = 0, stabilising root x = (a + sqrt(a^2 + g q)) / g.
fn scalar_closed_form(a: f64, g: f64, q: f64) -> f64 {
    if g == 0.0 {
        -q / (2.0 * a)
    } else {
        (a + (a * a + g * q).sqrt()) / g
    }
}

#[test]
fn scalar_cases() {
    for &(a, g, q) in &[
        (1.0, 1.0, 1.0),
        (-2.0, 3.0, 0.5),
        (5.0, 1e-3, 0.0),  // unstable, Q = 0: x = 2a/g
        (-1.0, 0.0, 4.0),  // Lyapunov case
        (0.3, 2.0, -0.01), // indefinite Q, a^2 + gq > 0
        (-1.0, -0.5, 1.0), // negative G (H-infinity-like), a^2 + gq = 0.5 > 0
    ] {
        let expected = scalar_closed_form(a, g, q);
        for opts in both() {
            let am = Mat::from_fn(1, 1, |_, _| a);
            let gm = Mat::from_fn(1, 1, |_, _| g);
            let qm = Mat::from_fn(1, 1, |_, _| q);
            let sol = care_with(am.as_ref(), gm.as_ref(), qm.as_ref(), &opts).unwrap();
            let err = (sol.x[(0, 0)] - expected).abs() / expected.abs().max(1e-300);
            println!(
                "{:?} a={a} g={g} q={q}: x={} rel err {err:.2e}",
                opts.method,
                sol.x[(0, 0)]
            );
            assert!(
                err < 1e-13,
                "a={a} g={g} q={q}: {} vs {expected}",
                sol.x[(0, 0)]
            );
            assert!(sol.closed_loop_eigenvalues[0].re < 0.0);
            let cl = a - g * expected;
            assert!((sol.closed_loop_eigenvalues[0].re - cl).abs() < 1e-12 * cl.abs());
        }
    }
}

#[test]
fn diagonal_case() {
    let a = [-3.0, 0.5, 2.0, -1e-3, 7.0];
    let g = [1.0, 2.0, 0.25, 1e-2, 3.0];
    let q = [1.0, 0.0, 10.0, 1.0, 1e-4];
    let n = a.len();
    let am = Mat::from_fn(n, n, |i, j| if i == j { a[i] } else { 0.0 });
    let gm = Mat::from_fn(n, n, |i, j| if i == j { g[i] } else { 0.0 });
    let qm = Mat::from_fn(n, n, |i, j| if i == j { q[i] } else { 0.0 });
    for opts in both() {
        let sol = care_with(am.as_ref(), gm.as_ref(), qm.as_ref(), &opts).unwrap();
        for i in 0..n {
            let e = scalar_closed_form(a[i], g[i], q[i]);
            assert!(
                (sol.x[(i, i)] - e).abs() <= 1e-13 * e.abs(),
                "{i}: {} vs {e}",
                sol.x[(i, i)]
            );
            for j in 0..n {
                if i != j {
                    assert!(sol.x[(i, j)].abs() < 1e-14 * fro(&sol.x));
                }
            }
        }
        println!("{:?} diagonal residual {:.2e}", opts.method, sol.residual);
        assert!(sol.residual < 1e-14);
    }
}

/// H-infinity full-information X equation with G = B2 B2' - gamma^-2 B1 B1' (indefinite).
/// For a scalar plant the closed form is the scalar root; for a block-diagonal plant with
/// rotation (similarity) the solution transforms as X -> T' X T.
#[test]
fn hinf_indefinite_g() {
    // scalar: a=1, b1=1, b2=1, c1=1, gamma=2 -> g = 1 - 1/4 = 0.75
    let gamma: f64 = 2.0;
    let g = 1.0 - 1.0 / (gamma * gamma);
    let expected = scalar_closed_form(1.0, g, 1.0);
    // embed in 3 states: diag(a_i) rotated by an orthogonal T, G = T' diag T, ...
    let ad = [1.0, -0.5, 0.2];
    let gd = [
        g,
        1.0 - 4.0 / (gamma * gamma), /* = 0: b1 = b2 scaled */
        0.2 - 1.0 / (gamma * gamma), /* < 0 */
    ];
    let qd = [1.0, 2.0, 0.5];
    let n = 3;
    // orthogonal T from a Givens product
    let (c1, s1) = (0.6f64, 0.8f64);
    let (c2, s2) = (0.28f64, 0.96f64);
    let r1 = Mat::from_fn(n, n, |i, j| match (i, j) {
        (0, 0) | (1, 1) => c1,
        (0, 1) => -s1,
        (1, 0) => s1,
        (2, 2) => 1.0,
        _ => 0.0,
    });
    let r2 = Mat::from_fn(n, n, |i, j| match (i, j) {
        (1, 1) | (2, 2) => c2,
        (1, 2) => -s2,
        (2, 1) => s2,
        (0, 0) => 1.0,
        _ => 0.0,
    });
    let t = &r1 * &r2;
    let diag = |v: &[f64; 3]| Mat::from_fn(n, n, |i, j| if i == j { v[i] } else { 0.0 });
    // A = T diag(a) T', G = T diag(g) T', Q = T diag(q) T' -> X = T diag(x) T'
    let a = &t * diag(&ad) * t.transpose();
    let gm = &t * diag(&gd) * t.transpose();
    let q = &t * diag(&qd) * t.transpose();
    let xd = [
        expected,
        scalar_closed_form(ad[1], gd[1], qd[1]),
        scalar_closed_form(ad[2], gd[2], qd[2]),
    ];
    let xe = &t * diag(&xd) * t.transpose();
    for opts in both() {
        let sol = care_with(a.as_ref(), gm.as_ref(), q.as_ref(), &opts).unwrap();
        let d = rel_diff(&sol.x, &xe);
        println!(
            "{:?} H-inf indefinite G: rel err {d:.2e}, residual {:.2e}",
            opts.method, sol.residual
        );
        assert!(d < 1e-13, "{d}");
        assert!(sol.residual < 1e-14);
    }
}

#[test]
fn lqr_with_cross_term_matches_completed_square() {
    let mut r = rng(7);
    let n = 6;
    let m = 2;
    let a = randn(&mut r, n, n);
    let b = randn(&mut r, n, m);
    let c = randn(&mut r, n, n);
    let q = c.transpose() * &c + Mat::<f64>::identity(n, n);
    let rr = Mat::from_fn(m, m, |i, j| if i == j { 2.0 } else { 0.3 });
    let s = randn(&mut r, n, m) * faer::Scale(0.1);
    let sol = care_lqr(
        a.as_ref(),
        b.as_ref(),
        q.as_ref(),
        rr.as_ref(),
        Some(s.as_ref()),
    )
    .unwrap();
    // residual of the LQR form itself
    let x = &sol.x;
    let xbs = x * &b + &s;
    let rinv = rr.partial_piv_lu();
    use faer::linalg::solvers::Solve;
    let k = rinv.solve(xbs.transpose());
    let res = a.transpose() * x + x * &a - &xbs * &k + &q;
    let rel = fro(&res) / (fro(&q) + 2.0 * fro(&(a.transpose() * x)) + fro(&(&xbs * &k)));
    println!("lqr cross term: residual {rel:.2e}");
    assert!(rel < 1e-13);
    assert!(rel_diff(&k, &sol.k) < 1e-12);
    let acl = &a - &b * &sol.k;
    for l in acl.eigenvalues().unwrap() {
        assert!(l.re < 0.0);
    }
}

#[test]
fn input_errors_are_typed() {
    let a = Mat::<f64>::identity(2, 2);
    let g = Mat::<f64>::identity(2, 2);
    let mut q = Mat::<f64>::identity(2, 2);
    q[(0, 1)] = 0.5;
    assert!(matches!(
        care(a.as_ref(), g.as_ref(), q.as_ref()),
        Err(RiccatiError::Dense(plumb_dense::DenseError::NotSymmetric {
            what: "Q",
            ..
        }))
    ));
    let g3 = Mat::<f64>::identity(3, 3);
    assert!(matches!(
        care(a.as_ref(), g3.as_ref(), g.as_ref()),
        Err(RiccatiError::Dense(plumb_dense::DenseError::Dimension {
            what: "G",
            ..
        }))
    ));
    let mut an = a.clone();
    an[(1, 1)] = f64::INFINITY;
    assert!(matches!(
        care(an.as_ref(), g.as_ref(), g.as_ref()),
        Err(RiccatiError::Dense(plumb_dense::DenseError::NonFinite {
            what: "A",
            ..
        }))
    ));
    let rect = Mat::<f64>::zeros(2, 3);
    assert!(matches!(
        care(rect.as_ref(), g.as_ref(), g.as_ref()),
        Err(RiccatiError::Dense(plumb_dense::DenseError::Dimension {
            what: "A",
            ..
        }))
    ));
    // R not positive definite
    let b = Mat::<f64>::identity(2, 1);
    let r = Mat::from_fn(1, 1, |_, _| -1.0);
    assert!(matches!(
        care_lqr(a.as_ref(), b.as_ref(), g.as_ref(), r.as_ref(), None),
        Err(RiccatiError::Singular { .. })
    ));
}

#[test]
fn imaginary_axis_and_unstabilisable_are_errors() {
    // A = [[0, 1], [-1, 0]] (undamped oscillator), G = 0, Q = I: Hamiltonian eigenvalues +-i
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 1) => 1.0,
        (1, 0) => -1.0,
        _ => 0.0,
    });
    let g = Mat::<f64>::zeros(2, 2);
    let q = Mat::<f64>::identity(2, 2);
    for opts in both() {
        let e = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap_err();
        println!("{:?} oscillator: {e}", opts.method);
        assert!(matches!(e, RiccatiError::ImaginaryAxis { .. }), "{e:?}");
    }
    // unstable and uncontrollable mode with Q = 0 on it: A = diag(1, -1), G = diag(0, 1), Q = 0
    // -> Hamiltonian eigenvalues +-1 (twice) off the axis, but the stable subspace is not a graph
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) => 1.0,
        (1, 1) => -1.0,
        _ => 0.0,
    });
    let g = Mat::from_fn(2, 2, |i, j| if i == 1 && j == 1 { 1.0 } else { 0.0 });
    let q = Mat::<f64>::zeros(2, 2);
    for opts in both() {
        let e = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap_err();
        println!("{:?} unstabilisable: {e}", opts.method);
        assert!(
            matches!(e, RiccatiError::NoStabilizingSolution { .. }),
            "{e:?}"
        );
    }
}

/// Without the closed-loop eigenvalues the CARE returns the same X (the eigenvalues only
/// check it), and nothing in their place; with them, `A - G X` of that X has them: the
/// double integrator (X = [[sqrt 3, 1], [1, sqrt 3]], poles (-sqrt 3 +- j) / 2).
#[test]
fn closed_loop_eigenvalues_off_returns_the_same_x() {
    let a = Mat::from_fn(2, 2, |i, j| if (i, j) == (0, 1) { 1.0 } else { 0.0 });
    let g = Mat::from_fn(2, 2, |i, j| if (i, j) == (1, 1) { 1.0 } else { 0.0 });
    let q = Mat::<f64>::identity(2, 2);
    for opts in both() {
        let on = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &opts).unwrap();
        let off_opts = opts.clone().with_closed_loop_eigenvalues(false);
        let off = care_with(a.as_ref(), g.as_ref(), q.as_ref(), &off_opts).unwrap();
        assert_eq!(on.x, off.x, "{:?}", opts.method);
        assert_eq!(on.residual, off.residual);
        assert!(off.closed_loop_eigenvalues.is_empty() && off.axis_distance.is_none());
        let s3 = 3f64.sqrt();
        assert!((on.x[(0, 0)] - s3).abs() < 1e-13 && (on.x[(0, 1)] - 1.0).abs() < 1e-13);
        assert_eq!(on.closed_loop_eigenvalues.len(), 2);
        for l in &on.closed_loop_eigenvalues {
            assert!((l.re + s3 / 2.0).abs() < 1e-12 && (l.im.abs() - 0.5).abs() < 1e-12);
        }
        assert!(on.axis_distance.is_some_and(|d| d > 0.0));
    }
}

//! Lyapunov and Sylvester solvers against the nalgebra Kronecker oracle.

mod common;
use common::*;
use faer::Mat;
use plumb_riccati::{lyap, sylvester, RiccatiError};

fn sylvester_residual(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, x: &Mat<f64>) -> f64 {
    let r = a * x + x * b + c;
    fro(&r) / (fro(a) * fro(x) + fro(x) * fro(b) + fro(c))
}

#[test]
fn lyap_matches_kronecker_oracle() {
    for (seed, n) in [(1u64, 1usize), (2, 2), (3, 5), (4, 8), (5, 12)] {
        let mut r = rng(seed);
        // stable A
        let a = randn(&mut r, n, n) - Mat::<f64>::identity(n, n) * faer::Scale(2.0);
        let c = randn(&mut r, n, n);
        let q = &c * c.transpose();
        let x = lyap(a.as_ref(), q.as_ref()).unwrap();
        let oracle = sylvester_oracle(&a, &a.transpose().to_owned(), &q);
        let res = sylvester_residual(&a, &a.transpose().to_owned(), &q, &x);
        let diff = rel_diff(&x, &oracle);
        println!("lyap n={n}: residual {res:.2e}, vs oracle {diff:.2e}");
        assert!(res < 1e-14, "residual {res}");
        assert!(diff < 1e-11, "diff {diff}");
    }
}

#[test]
fn sylvester_matches_kronecker_oracle() {
    for (seed, n, m) in [
        (11u64, 1usize, 3usize),
        (12, 4, 2),
        (13, 7, 9),
        (14, 10, 10),
    ] {
        let mut r = rng(seed);
        let a = randn(&mut r, n, n) - Mat::<f64>::identity(n, n) * faer::Scale(2.0);
        let b = randn(&mut r, m, m) - Mat::<f64>::identity(m, m) * faer::Scale(2.0);
        let c = randn(&mut r, n, m);
        let x = sylvester(a.as_ref(), b.as_ref(), c.as_ref()).unwrap();
        let oracle = sylvester_oracle(&a, &b, &c);
        let res = sylvester_residual(&a, &b, &c, &x);
        let diff = rel_diff(&x, &oracle);
        println!("sylvester {n}x{m}: residual {res:.2e}, vs oracle {diff:.2e}");
        assert!(res < 1e-14, "residual {res}");
        assert!(diff < 1e-11, "diff {diff}");
    }
}

#[test]
fn dimension_and_finiteness_errors() {
    let a = Mat::<f64>::identity(3, 3);
    let q = Mat::<f64>::zeros(2, 3);
    assert!(matches!(
        lyap(a.as_ref(), q.as_ref()),
        Err(RiccatiError::Dense(plumb_dense::DenseError::Dimension {
            what: "Q",
            ..
        }))
    ));
    let mut q = Mat::<f64>::identity(3, 3);
    q[(1, 2)] = f64::NAN;
    assert!(matches!(
        lyap(a.as_ref(), q.as_ref()),
        Err(RiccatiError::Dense(plumb_dense::DenseError::NonFinite {
            what: "Q",
            row: 1,
            col: 2
        }))
    ));
}

#[test]
fn unstable_a_and_sign_cross_check() {
    use plumb_riccati::{lyap_with, sylvester_with, SylvesterMethod, SylvesterOptions};
    let bs = SylvesterOptions::default().with_method(SylvesterMethod::BartelsStewart);
    let sign = SylvesterOptions::default().with_method(SylvesterMethod::Sign);
    // unstable but lambda_i + lambda_j != 0: Bartels-Stewart handles it, oracle agrees
    let mut r = rng(31);
    let n = 9;
    let a = randn(&mut r, n, n) + Mat::<f64>::identity(n, n) * faer::Scale(0.3);
    let c = randn(&mut r, n, n);
    let q = &c * c.transpose();
    let x = lyap(a.as_ref(), q.as_ref()).unwrap();
    let oracle = sylvester_oracle(&a, &a.transpose().to_owned(), &q);
    let d = rel_diff(&x, &oracle);
    println!("lyap unstable A: vs oracle {d:.2e}");
    assert!(d < 1e-10);
    // stable: sign-function method agrees with Bartels-Stewart
    let a = randn(&mut r, n, n) - Mat::<f64>::identity(n, n) * faer::Scale(2.5);
    let b = randn(&mut r, 4, 4) - Mat::<f64>::identity(4, 4) * faer::Scale(2.5);
    let cc = randn(&mut r, n, 4);
    let x1 = sylvester_with(a.as_ref(), b.as_ref(), cc.as_ref(), &bs).unwrap();
    let x2 = sylvester_with(a.as_ref(), b.as_ref(), cc.as_ref(), &sign).unwrap();
    let d = rel_diff(&x1, &x2);
    println!("sylvester BS vs sign: {d:.2e}");
    assert!(d < 1e-12);
    let l1 = lyap_with(a.as_ref(), q.as_ref(), &bs).unwrap();
    let l2 = lyap_with(a.as_ref(), q.as_ref(), &sign).unwrap();
    assert!(rel_diff(&l1, &l2) < 1e-12);
}

#[test]
fn no_unique_solution_is_a_typed_error() {
    // A = diag(1, -1): lambda_1 + lambda_2 = 0
    let a = Mat::from_fn(2, 2, |i, j| match (i, j) {
        (0, 0) => 1.0,
        (1, 1) => -1.0,
        _ => 0.0,
    });
    let q = Mat::<f64>::identity(2, 2);
    let e = lyap(a.as_ref(), q.as_ref()).unwrap_err();
    println!("{e}");
    assert!(matches!(e, RiccatiError::Singular { .. }));
}

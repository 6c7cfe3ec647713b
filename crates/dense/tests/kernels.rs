//! The kernels against their definitions (residuals, scale-free) and nalgebra as an oracle.

use faer::{c64, mat, Mat, Par};
use plumb_dense::*;

fn test_matrix(r: usize, c: usize, seed: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |i, j| {
        ((i * 31 + j * 17 + seed * 7 + 3) % 23) as f64 / 23.0 - 0.5 + if i == j { 1.5 } else { 0.0 }
    })
}

fn naive_mul(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), b.ncols(), |i, j| {
        (0..a.ncols()).map(|k| a[(i, k)] * b[(k, j)]).sum()
    })
}

fn rel(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    fro(a - b) / fro(b).max(f64::MIN_POSITIVE)
}

fn to_na(a: &Mat<f64>) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// Every kernel runs sequentially and on rayon.
fn pars() -> [Par; 2] {
    [Par::Seq, Parallelism::Rayon { threads: 2 }.par(0)]
}

#[test]
fn products_match_the_definition() {
    for par in pars() {
        for (m, k, n) in [(1, 1, 1), (3, 0, 2), (7, 5, 3), (40, 33, 41)] {
            let a = test_matrix(m, k, 1);
            let b = test_matrix(k, n, 2);
            assert!(rel(&mul(&a, &b, par), &naive_mul(&a, &b)) < 1e-14);
            let c = test_matrix(n, 4, 3);
            let want = naive_mul(&naive_mul(&a, &b), &c);
            assert!(rel(&mul3(&a, &b, &c, par), &want) < 1e-14);
        }
        let a = Mat::from_fn(3, 2, |i, j| c64::new(i as f64, j as f64 + 1.0));
        let b = Mat::from_fn(2, 2, |i, j| c64::new(1.0 - j as f64, i as f64));
        let c = mul_complex(a.as_ref(), b.as_ref(), par);
        for i in 0..3 {
            for j in 0..2 {
                let want = a[(i, 0)] * b[(0, j)] + a[(i, 1)] * b[(1, j)];
                assert!((c[(i, j)] - want).norm() < 1e-15);
            }
        }
    }
}

#[test]
fn lu_cholesky_and_inverses_leave_small_residuals() {
    for par in pars() {
        for n in [1usize, 4, 30, 70] {
            let a = test_matrix(n, n, n);
            let b = test_matrix(n, 3, 5);
            let eye_n = eye(n);
            let cond = norm1(&a) * norm1(inverse(&a, par));
            let tol = 1e2 * n as f64 * f64::EPSILON * cond;
            let lu = Lu::new(&a, par);
            assert!(rel(&mul(&a, lu.solve(&b), par), &b) < tol);
            assert!(rel(&mul(&a, lu.inverse(), par), &eye_n) < tol);
            assert!(rel(&mul(&a, inverse(&a, par), par), &eye_n) < tol);
            assert!(
                rel(
                    &mul(&a, inverse_checked(&a, "A", par).unwrap(), par),
                    &eye_n
                ) < tol
            );
            // U of the factorisation is upper triangular
            let u = lu.u();
            assert!((0..n).all(|j| (j + 1..n).all(|i| u[(i, j)] == 0.0)));
            // Cholesky of the SPD A A' + I
            let spd = mul(&a, a.transpose(), par) + &eye_n;
            let llt = Llt::new(&spd, "S", par).unwrap();
            assert!(
                rel(&mul(llt.l(), llt.l().transpose(), par), &spd) < 1e2 * n as f64 * f64::EPSILON
            );
            assert!(rel(&mul(&spd, llt.solve(&b), par), &b) < 1e3 * n as f64 * f64::EPSILON);
            // complex LU solve
            let ac = Mat::from_fn(n, n, |i, j| {
                c64::new(a[(i, j)], if i == j { 1.0 } else { 0.0 })
            });
            let bc = Mat::from_fn(n, 2, |i, j| c64::new(b[(i, j)], -b[(i, j)]));
            let x = lu_solve_complex(ac.as_ref(), bc.as_ref(), par);
            let r = mul_complex(ac.as_ref(), x.as_ref(), par);
            let err = (0..n)
                .flat_map(|i| (0..2).map(move |j| (i, j)))
                .map(|(i, j)| (r[(i, j)] - bc[(i, j)]).norm())
                .fold(0.0, f64::max);
            assert!(err < tol, "n {n}: complex residual {err:e}");
        }
        let singular = Mat::from_fn(4, 4, |i, j| (i + j) as f64);
        assert!(matches!(
            inverse_checked(&singular, "S", par),
            Err(DenseError::Singular { what: "S", .. })
        ));
        assert!(matches!(
            Llt::new(mat![[1.0, 2.0], [2.0, 1.0]], "I", par),
            Err(DenseError::NotPositiveDefinite { what: "I" })
        ));
    }
}

#[test]
fn least_squares_matches_nalgebra() {
    for par in pars() {
        let a = test_matrix(40, 12, 9);
        let b = test_matrix(40, 2, 4);
        let qr = ColPivQr::new(&a, par);
        let x = qr.solve_lstsq(&b);
        let want = to_na(&a).svd(true, true).solve(&to_na(&b), 1e-14).unwrap();
        for i in 0..12 {
            for j in 0..2 {
                assert!((x[(i, j)] - want[(i, j)]).abs() < 1e-12 * (1.0 + want[(i, j)].abs()));
            }
        }
        let r = qr.r();
        assert!((0..12).all(|j| (j + 1..12).all(|i| r[(i, j)] == 0.0)));
        assert!(r[(0, 0)].abs() >= r[(11, 11)].abs());
    }
}

#[test]
fn svd_and_symmetric_eigenvalues_match_nalgebra_and_the_definition() {
    for par in pars() {
        for (m, n) in [(1, 1), (6, 4), (4, 6), (35, 35)] {
            let a = test_matrix(m, n, m + n);
            let s = singular_values(&a, par).unwrap();
            let mut want: Vec<f64> = to_na(&a).singular_values().iter().copied().collect();
            want.sort_by(|x, y| y.total_cmp(x));
            for (x, y) in s.iter().zip(&want) {
                assert!((x - y).abs() < 1e-13 * want[0]);
            }
            assert_eq!(sigma_max(&a, par).unwrap(), s[0]);
            assert_eq!(sigma_min(&a, par).unwrap(), *s.last().unwrap());
            let d = svd(&a, par).unwrap();
            let sig = Mat::from_fn(m, n, |i, j| if i == j { d.s[i] } else { 0.0 });
            assert!(rel(&mul3(&d.u, &sig, d.v.transpose(), par), &a) < 1e-13);
            assert!(rel(&mul(d.u.transpose(), &d.u, par), &eye(m)) < 1e-13);
        }
        let a = test_matrix(30, 30, 2);
        let s = symmetrise(&a);
        let (lam, u) = self_adjoint_eigen(&s, par).unwrap();
        assert!(lam.windows(2).all(|w| w[0] <= w[1]));
        let ul = Mat::from_fn(30, 30, |i, j| u[(i, j)] * lam[j]);
        assert!(rel(&mul(&s, &u, par), &ul) < 1e-13);
        assert_eq!(self_adjoint_eigenvalues(&s, par).unwrap().len(), 30);
    }
}

#[test]
fn checks_name_the_matrix_and_the_entry() {
    let a = test_matrix(3, 2, 0);
    assert_eq!(
        check_shape(&a, "B", 3, 3),
        Err(DenseError::Dimension {
            what: "B",
            expected_rows: 3,
            expected_cols: 3,
            rows: 3,
            cols: 2
        })
    );
    assert!(check_square(&a, "A").is_err());
    assert_eq!(check_square(eye(4), "I"), Ok(4));
    let mut b = test_matrix(3, 3, 0);
    b[(2, 0)] = f64::NAN;
    b[(0, 2)] = f64::INFINITY;
    assert_eq!(
        check_finite(&b, "Q"),
        Err(DenseError::NonFinite {
            what: "Q",
            row: 2,
            col: 0
        })
    );
    assert!(!all_finite(&b) && all_finite(&a));
    // ||M - M'||_F / ||M||_F for [[0, 1], [0, 0]]: sqrt(2) / 1
    let m = mat![[0.0, 1.0], [0.0, 0.0]];
    assert!((asymmetry(&m) - 2f64.sqrt()).abs() < 1e-15);
    assert_eq!(asymmetry(Mat::<f64>::zeros(3, 3)), 0.0);
    assert!(check_symmetric(&m, "G", 1.0).is_err());
    assert_eq!(symmetrise(&m), mat![[0.0, 0.5], [0.5, 0.0]]);
    assert_eq!(norm1(&m), 1.0);
    assert_eq!(norm_inf(mat![[1.0, -2.0], [0.5, 0.0]]), 3.0);
    assert_eq!(max_abs(mat![[1.0, -2.0]]), 2.0);
    assert_eq!(norm1(Mat::<f64>::zeros(0, 3)), 0.0);
}

#[test]
fn block_builders_place_every_block() {
    let a = mat![[1.0, 2.0]];
    let b = mat![[3.0], [4.0]];
    let m = blocks(
        &[1, 2],
        &[2, 1],
        &[&[Some(a.as_ref()), None], &[None, Some(b.as_ref())]],
    );
    assert_eq!(m, mat![[1.0, 2.0, 0.0], [0.0, 0.0, 3.0], [0.0, 0.0, 4.0]]);
    assert_eq!(hcat(&a, mat![[5.0]]), mat![[1.0, 2.0, 5.0]]);
    assert_eq!(vcat(&a, mat![[5.0, 6.0]]), mat![[1.0, 2.0], [5.0, 6.0]]);
    assert_eq!(transposed(&a), mat![[1.0], [2.0]]);
    assert_eq!(submatrix(&m, 1, 2, 1, 2), mat![[0.0, 3.0], [0.0, 4.0]]);
    assert_eq!(rows(&m, 2, 1), mat![[0.0, 0.0, 4.0]]);
    assert_eq!(cols(&m, 0, 1), mat![[1.0], [0.0], [0.0]]);
    assert_eq!(scaled(-2.0, &a), mat![[-2.0, -4.0]]);
}

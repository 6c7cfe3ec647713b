//! Shared helpers of the plumb-lti integration tests.
#![allow(dead_code)]

use faer::{c64, Mat};
use nalgebra::DMatrix;
use plumb_lti::StateSpace;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn mat(rows: usize, cols: usize, data: &[f64]) -> Mat<f64> {
    assert_eq!(data.len(), rows * cols);
    Mat::from_fn(rows, cols, |i, j| data[i * cols + j])
}

pub fn random_mat(r: &mut ChaCha8Rng, rows: usize, cols: usize) -> Mat<f64> {
    Mat::from_fn(rows, cols, |_, _| r.random_range(-1.0..1.0))
}

pub fn to_na(m: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

pub fn from_na(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// max |a_ij - b_ij| / max(max |b_ij|, tiny)
pub fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    assert_eq!((a.nrows(), a.ncols()), (b.nrows(), b.ncols()));
    let mut num: f64 = 0.0;
    let mut den: f64 = 0.0;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            num = num.max((a[(i, j)] - b[(i, j)]).abs());
            den = den.max(b[(i, j)].abs());
        }
    }
    num / den.max(1e-300)
}

/// A random stable system: A = random - shift I, with shift making the spectral abscissa
/// at most -margin.
pub fn random_stable(r: &mut ChaCha8Rng, n: usize, m: usize, p: usize, with_d: bool) -> StateSpace {
    let mut a = random_mat(r, n, n);
    let abscissa = to_na(&a)
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    let shift = abscissa + 0.3;
    for i in 0..n {
        a[(i, i)] -= shift;
    }
    let b = random_mat(r, n, m);
    let c = random_mat(r, p, n);
    let d = if with_d {
        random_mat(r, p, m)
    } else {
        Mat::zeros(p, m)
    };
    StateSpace::new(a, b, c, d).unwrap()
}

/// wn^2 / (s^2 + 2 zeta wn s + wn^2) in companion form.
pub fn second_order(zeta: f64, wn: f64) -> StateSpace {
    StateSpace::new(
        mat(2, 2, &[0.0, 1.0, -wn * wn, -2.0 * zeta * wn]),
        mat(2, 1, &[0.0, wn * wn]),
        mat(1, 2, &[1.0, 0.0]),
        Mat::zeros(1, 1),
    )
    .unwrap()
}

/// Complex matrices of the nalgebra cross-checks.
pub type CMat = DMatrix<nalgebra::Complex<f64>>;

/// A faer complex matrix as nalgebra's.
pub fn to_cmat(g: &Mat<c64>) -> CMat {
    CMat::from_fn(g.nrows(), g.ncols(), |i, j| {
        nalgebra::Complex::new(g[(i, j)].re, g[(i, j)].im)
    })
}

/// Independent evaluation with nalgebra's dense LU: `C (s I - A)^-1 B + D`.
pub fn g_dense(sys: &StateSpace, s: c64) -> CMat {
    let n = sys.nstates();
    let cplx = |m: &Mat<f64>| {
        CMat::from_fn(m.nrows(), m.ncols(), |i, j| {
            nalgebra::Complex::new(m[(i, j)], 0.0)
        })
    };
    let (a, b, c, d) = (cplx(&sys.a), cplx(&sys.b), cplx(&sys.c), cplx(&sys.d));
    let sa = CMat::identity(n, n) * nalgebra::Complex::new(s.re, s.im) - a;
    c * sa.lu().solve(&b).unwrap() + d
}

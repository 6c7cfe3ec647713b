#![allow(dead_code)]
//! Shared helpers for the plumb-riccati tests: seeded random problems and a nalgebra
//! Kronecker-product oracle.

use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn randn(rng: &mut ChaCha8Rng, r: usize, c: usize) -> Mat<f64> {
    Mat::from_fn(r, c, |_, _| rng.random_range(-1.0..1.0))
}

pub fn fro(m: &Mat<f64>) -> f64 {
    m.norm_l2()
}

pub fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    fro(&(a - b)) / fro(a).max(fro(b)).max(f64::MIN_POSITIVE)
}

/// A random stabilisable problem: A random with shifted spectrum (some eigenvalues unstable),
/// G = B B' (B n x m), Q = C'C.
pub fn random_care(seed: u64, n: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    // entries uniform in (-1, 1): spectral radius of A about 1 / sqrt(3), about half of the
    // eigenvalues unstable; B and C scaled so that ||G||, ||Q|| are O(1) as well
    let sc = 1.0 / (n as f64).sqrt();
    let a = randn(&mut r, n, n) * faer::Scale(sc);
    let m = (n / 3).max(1);
    let b = randn(&mut r, n, m) * faer::Scale(sc);
    let c = randn(&mut r, m, n) * faer::Scale(sc);
    let g = &b * b.transpose();
    let q = c.transpose() * &c;
    (a, g, q)
}

/// Sylvester A X + X B + C = 0 solved by nalgebra on the Kronecker form
/// (I (x) A + B' (x) I) vec X = -vec C.
pub fn sylvester_oracle(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) -> Mat<f64> {
    let (n, m) = (a.nrows(), b.nrows());
    let k = nalgebra::DMatrix::<f64>::from_fn(n * m, n * m, |row, col| {
        let (i, j) = (row % n, row / n);
        let (p, l) = (col % n, col / n);
        let mut v = 0.0;
        if j == l {
            v += a[(i, p)];
        }
        if i == p {
            v += b[(l, j)];
        }
        v
    });
    let rhs = nalgebra::DVector::<f64>::from_fn(n * m, |row, _| -c[(row % n, row / n)]);
    let x = k
        .lu()
        .solve(&rhs)
        .expect("oracle: singular Kronecker matrix");
    Mat::from_fn(n, m, |i, j| x[j * n + i])
}

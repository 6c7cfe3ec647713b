//! The definiteness test of Riccati solutions (`hinfsyn`'s X >= 0 and Y >= 0, the LQR's X > 0)
//! reads the extreme eigenvalues from `plumb_dense::self_adjoint_eigenvalues`; at 150 states
//! (past order 128, where faer's default would switch algorithms if vectors were asked for)
//! the eigenvalues of graded Riccati solutions against nalgebra's symmetric QR, to `2 n eps`
//! of `||X||`, the smallest (which decides the sign) included.

use faer::Mat;
use nalgebra::{DMatrix, SymmetricEigen};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 150-state lightly damped structure in modal coordinates (75 modes, 0.5 to 50 rad/s, 1 %
/// damping), 2 random inputs and 2 random outputs.
fn lightly_damped(r: &mut ChaCha8Rng) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let modes = 75;
    let n = 2 * modes;
    let mut a = Mat::<f64>::zeros(n, n);
    for k in 0..modes {
        let w = 0.5 * 100f64.powf(k as f64 / (modes - 1) as f64);
        a[(2 * k, 2 * k + 1)] = 1.0;
        a[(2 * k + 1, 2 * k)] = -w * w;
        a[(2 * k + 1, 2 * k + 1)] = -2.0 * 0.01 * w;
    }
    let b = Mat::from_fn(n, 2, |_, _| r.random_range(-1.0..1.0));
    let c = Mat::from_fn(2, n, |_, _| r.random_range(-1.0..1.0));
    (a, b, c)
}

fn eigenvalues_match_the_oracle(name: &str, x: &Mat<f64>) {
    let n = x.nrows();
    let ours = plumb_dense::self_adjoint_eigenvalues(x, plumb_dense::Par::Seq).unwrap();
    let xn = DMatrix::from_fn(n, n, |i, j| 0.5 * (x[(i, j)] + x[(j, i)]));
    let mut oracle: Vec<f64> = SymmetricEigen::new(xn)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    oracle.sort_by(f64::total_cmp);
    let norm = oracle[0].abs().max(oracle[n - 1].abs());
    let worst = ours
        .iter()
        .zip(&oracle)
        .map(|(p, q)| (p - q).abs() / norm)
        .fold(0.0, f64::max);
    println!(
        "{name} (n = {n}): eigenvalues {:.3e} .. {:.3e}, within {worst:.2e} ||X|| of nalgebra's",
        ours[0],
        ours[n - 1]
    );
    assert!(worst < 2.0 * n as f64 * f64::EPSILON, "{name}: {worst:e}");
}

#[test]
fn graded_riccati_solutions_at_150_states() {
    let mut r = ChaCha8Rng::seed_from_u64(30);
    let (a, b, c) = lightly_damped(&mut r);
    let g = &b * b.transpose();
    let q = c.transpose() * &c;
    // the LQR/filter solution: positive semidefinite, eigenvalues over many decades
    let x = plumb_riccati::care(a.as_ref(), g.as_ref(), q.as_ref())
        .unwrap()
        .x;
    eigenvalues_match_the_oracle("X of A'X + XA - X B B' X + C'C = 0", &x);
    // an H-infinity-type solution with G = B2 B2' - B1 B1' / gamma^2 indefinite
    let b1 = Mat::from_fn(a.nrows(), 2, |_, _| r.random_range(-1.0..1.0));
    let gamma2 = 1e4;
    let gi = &g - &b1 * b1.transpose() * faer::Scale(1.0 / gamma2);
    let xi = plumb_riccati::care(a.as_ref(), gi.as_ref(), q.as_ref())
        .unwrap()
        .x;
    eigenvalues_match_the_oracle("X with an indefinite G", &xi);
}

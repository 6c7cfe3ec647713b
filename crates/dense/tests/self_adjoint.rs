//! `self_adjoint_eigen` and `self_adjoint_eigenvalues` from order 128 up (where faer's default
//! switches from the tridiagonal QR algorithm to divide and conquer) on graded and clustered
//! spectra: scale-free residuals `||A v - lambda v|| / (||A|| ||v||)`, the orthogonality of the
//! basis, and the eigenvalues against nalgebra's symmetric QR as the oracle. A backward-stable
//! solver keeps all three at a modest multiple of `n eps` whatever the grading (Demmel,
//! *Applied Numerical Linear Algebra*, 1997, section 5.2).

#![allow(clippy::needless_range_loop)] // index loops over eigenpairs read as the formulas

use faer::Mat;
use nalgebra::{DMatrix, SymmetricEigen};
use plumb_dense::{self_adjoint_eigen, self_adjoint_eigenvalues, Par};

/// A deterministic pseudo-random number in [-1, 1) (splitmix64), so the cases need no rand.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

fn na(a: &Mat<f64>) -> DMatrix<f64> {
    DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)])
}

/// An orthogonal matrix: the Q of a random matrix's QR (nalgebra's Householder QR).
fn random_orthogonal(n: usize, rng: &mut Rng) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |_, _| rng.next()).qr().q()
}

/// `Q diag(lambda) Q'`, symmetrised.
fn with_spectrum(lambda: &[f64], rng: &mut Rng) -> Mat<f64> {
    let n = lambda.len();
    let q = random_orthogonal(n, rng);
    let a =
        &q * DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(lambda)) * q.transpose();
    Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// `D S D` with `D = diag(10^(-decades i / n))` and S random symmetric: a graded matrix.
fn graded(n: usize, decades: f64, rng: &mut Rng) -> Mat<f64> {
    let d: Vec<f64> = (0..n)
        .map(|i| 10f64.powf(-decades * i as f64 / n as f64))
        .collect();
    let mut s = Mat::from_fn(n, n, |_, _| rng.next());
    for i in 0..n {
        for j in 0..i {
            s[(j, i)] = s[(i, j)];
        }
    }
    Mat::from_fn(n, n, |i, j| d[i] * s[(i, j)] * d[j])
}

/// Largest scale-free residual, largest `|U'U - I|` entry and largest eigenvalue difference
/// from nalgebra's over `||A||_2`.
struct Accuracy {
    residual: f64,
    orthogonality: f64,
    eigenvalues: f64,
    eigenvalues_only: f64,
}

fn accuracy(a: &Mat<f64>) -> Accuracy {
    let n = a.nrows();
    let (lam, u) = self_adjoint_eigen(a, Par::Seq).unwrap();
    let only = self_adjoint_eigenvalues(a, Par::Seq).unwrap();
    let (an, un) = (na(a), na(&u));
    let mut oracle: Vec<f64> = SymmetricEigen::new(an.clone())
        .eigenvalues
        .iter()
        .copied()
        .collect();
    oracle.sort_by(f64::total_cmp);
    let norm = oracle[0].abs().max(oracle[n - 1].abs());
    let au = &an * &un;
    let residual = (0..n)
        .map(|j| (au.column(j) - un.column(j) * lam[j]).norm() / (norm * un.column(j).norm()))
        .fold(0.0, f64::max);
    let orthogonality = (un.transpose() * &un - DMatrix::<f64>::identity(n, n)).amax();
    let diff = |l: &[f64]| {
        l.iter()
            .zip(&oracle)
            .map(|(x, y)| (x - y).abs() / norm)
            .fold(0.0, f64::max)
    };
    Accuracy {
        residual,
        orthogonality,
        eigenvalues: diff(&lam),
        eigenvalues_only: diff(&only),
    }
}

fn report(name: &str, a: &Mat<f64>) -> Accuracy {
    let c = accuracy(a);
    println!(
        "{name} (n = {}): residual {:.2e}, |U'U - I| {:.2e}, eigenvalues {:.2e} (values only {:.2e}) of ||A||",
        a.nrows(),
        c.residual,
        c.orthogonality,
        c.eigenvalues,
        c.eigenvalues_only
    );
    c
}

/// A cantilever of `ne` Euler-Bernoulli elements with lumped masses, rotational inertias `rot`
/// of `m le^2`: its M-reduced stiffness `M^-1/2 K M^-1/2`, graded by two interleaved scales.
fn beam(ne: usize, rot: f64) -> Mat<f64> {
    let (le, ei, mt): (f64, f64, f64) = (3.5, 2.0e8, 3.0e4);
    let n = 2 * ne;
    let mut k = Mat::<f64>::zeros(n, n);
    let ke = [
        [12.0, 6.0 * le, -12.0, 6.0 * le],
        [6.0 * le, 4.0 * le * le, -6.0 * le, 2.0 * le * le],
        [-12.0, -6.0 * le, 12.0, -6.0 * le],
        [6.0 * le, 2.0 * le * le, -6.0 * le, 4.0 * le * le],
    ];
    for e in 0..ne {
        let dofs: Vec<Option<usize>> = (0..4)
            .map(|a| {
                let node = e + a / 2;
                (node > 0).then(|| 2 * (node - 1) + a % 2)
            })
            .collect();
        for a in 0..4 {
            for b in 0..4 {
                if let (Some(i), Some(j)) = (dofs[a], dofs[b]) {
                    k[(i, j)] += ei / le.powi(3) * ke[a][b];
                }
            }
        }
    }
    let m: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { mt } else { mt * le * le * rot })
        .collect();
    Mat::from_fn(n, n, |i, j| k[(i, j)] / (m[i] * m[j]).sqrt())
}

/// The bar of a backward-stable solver: `2 n eps` (residuals, orthogonality, and the eigenvalues'
/// distance from the oracle's, whose own error is of the same order).
fn bar(n: usize) -> f64 {
    2.0 * n as f64 * f64::EPSILON
}

fn assert_stable(name: &str, a: &Mat<f64>) {
    let c = report(name, a);
    let tol = bar(a.nrows());
    assert!(c.residual < tol, "{name}: residual {:e}", c.residual);
    assert!(
        c.orthogonality < tol,
        "{name}: |U'U - I| {:e}",
        c.orthogonality
    );
    assert!(
        c.eigenvalues < tol,
        "{name}: eigenvalues {:e}",
        c.eigenvalues
    );
    assert!(
        c.eigenvalues_only < tol,
        "{name}: eigenvalues only {:e}",
        c.eigenvalues_only
    );
}

#[test]
fn pairs_are_backward_stable_on_graded_and_clustered_spectra() {
    let mut rng = Rng(7);
    for n in [150, 300] {
        assert_stable("random", &graded(n, 0.0, &mut rng));
        for decades in [4.0, 12.0] {
            assert_stable(
                &format!("graded over {decades} decades"),
                &graded(n, decades, &mut rng),
            );
        }
        // a Gramian's spectrum: geometric down to rounding
        let geometric: Vec<f64> = (0..n)
            .map(|i| 10f64.powf(-16.0 * i as f64 / n as f64))
            .collect();
        assert_stable("geometric spectrum", &with_spectrum(&geometric, &mut rng));
        let cluster: Vec<f64> = (0..n).map(|i| 1.0 + 1e-10 * i as f64).collect();
        assert_stable("clustered spectrum", &with_spectrum(&cluster, &mut rng));
    }
}

/// A beam's M-reduced stiffness with rotational inertias 1e-8 of the translational masses
/// (w_n^2 / w_1^2 about 1e16): faer's default divide and conquer returns residuals of 4e-10 at
/// order 200 and 3e-9 at 300 here, the QR algorithm 5e-15.
#[test]
fn pairs_are_backward_stable_on_a_beams_mass_reduced_stiffness() {
    for ne in [100, 150] {
        assert_stable("beam, rotational inertias 1e-8", &beam(ne, 1e-8));
        assert_stable("beam, rotational inertias 1e-4", &beam(ne, 1e-4));
    }
}

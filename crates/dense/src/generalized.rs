//! The symmetric-definite generalised eigenproblem `K phi = w^2 M phi` of structural dynamics,
//! accurate at both ends of a wide spectrum.

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par};

use crate::{self_adjoint_eigen, DenseError, Llt};

/// Eigenvalues `w^2` (ascending) and M-orthonormal eigenvectors (columns) of
/// `K phi = w^2 M phi`, M and K symmetric positive definite.
///
/// The symmetric eigensolver's error is about `eps * max|lambda|` on every eigenvalue (Golub &
/// Van Loan, *Matrix Computations*, 4th ed., theorem 8.1.4 and section 8.3.5). So the
/// M-reduced form `L^-1 K L^-T v = w^2 v` (M = L L', phi = L^-T v; algorithm 8.7.1) gives the
/// stiff modes to full relative accuracy but the fundamental only to about
/// `eps w_max^2 / w_1^2`, which on a frame with light rotational masses is the fifth digit or
/// worse, and the K-reduced form `R^-1 M R^-T v = mu v` (K = R R', mu = 1 / w^2,
/// phi = R^-T v / sqrt(mu)) the reverse. Both are computed; modes with `w^2 < sqrt(w_1^2 w_n^2)`
/// (where the K-form's bound is the smaller) come from the K-form, the others from the M-form,
/// and the combined basis is M-orthonormalised from the fundamental up (Cholesky QR in the M
/// inner product, equivalent to Gram-Schmidt in that order: it leaves the accurate low modes as
/// they are and removes the small overlap of the two sets near the split), so that it is
/// complete: `sum (phi_n' M r)^2 = r' M r`.
///
/// ```
/// use faer::Mat;
/// use plumb_dense::generalized_eigen;
///
/// // a tip mass on a massless cantilever written over (ux, rz): w^2 = 3 EI / (m L^3) as the
/// // rotational inertia vanishes (here 1e-10 of m L^2)
/// let (ei, l, m): (f64, f64, f64) = (3e8, 6.0, 2e4);
/// let k = Mat::from_fn(2, 2, |i, j| [[12.0 * ei / l.powi(3), -6.0 * ei / (l * l)],
///                                    [-6.0 * ei / (l * l), 4.0 * ei / l]][i][j]);
/// let mm = Mat::from_fn(2, 2, |i, j| if i != j { 0.0 } else if i == 0 { m } else { 1e-10 * m * l * l });
/// let (w2, phi) = generalized_eigen(&mm, &k, faer::Par::Seq)?;
/// let exact = 3.0 * ei / (m * l.powi(3));
/// assert!((w2[0] - exact).abs() < 1e-9 * exact);
/// assert!((phi[(0, 0)].powi(2) * m + phi[(1, 0)].powi(2) * 1e-10 * m * l * l - 1.0).abs() < 1e-12);
/// # Ok::<(), plumb_dense::DenseError>(())
/// ```
pub fn generalized_eigen(
    m: impl crate::AsRealMat,
    k: impl crate::AsRealMat,
    par: Par,
) -> Result<(Vec<f64>, Mat<f64>), DenseError> {
    let (m, k) = (m.as_mat_ref(), k.as_mat_ref());
    let n = m.nrows();
    let lm = Llt::new(m, "M", par)?;
    let lk = Llt::new(k, "K", par)?;
    // M-form
    let a = reduced(lm.l(), k, par);
    let (lam, v) = self_adjoint_eigen(&a, par)?;
    let lam_max = lam[n - 1];
    let mut phi_m = v;
    solve_upper_triangular_in_place(lm.l().transpose(), phi_m.as_mut(), par);
    // K-form
    let b = reduced(lk.l(), m, par);
    let (mu, u) = self_adjoint_eigen(&b, par)?;
    let mu_max = mu[n - 1];
    if !(lam_max > 0.0 && lam_max.is_finite() && mu_max > 0.0 && mu_max.is_finite()) {
        return Err(DenseError::NoConvergence {
            what: "generalised eigenvalues",
        });
    }
    let split = (lam_max / mu_max).sqrt();
    let mut w2 = Vec::with_capacity(n);
    let mut us = Mat::zeros(n, n);
    let mut from_k = 0;
    for i in (0..n).rev() {
        let mi = mu[i];
        if mi.is_nan() || mi <= 0.0 || 1.0 / mi >= split {
            break;
        }
        let s = 1.0 / mi.sqrt();
        for row in 0..n {
            us[(row, from_k)] = u[(row, i)] * s;
        }
        w2.push(1.0 / mi);
        from_k += 1;
    }
    solve_upper_triangular_in_place(lk.l().transpose(), us.as_mut(), par);
    let mut phi = Mat::zeros(n, n);
    for c in 0..n {
        let src = if c < from_k { &us } else { &phi_m };
        for row in 0..n {
            phi[(row, c)] = src[(row, c)];
        }
        if c >= from_k {
            if !(lam[c] > 0.0 && lam[c].is_finite()) {
                return Err(DenseError::NoConvergence {
                    what: "generalised eigenvalues",
                });
            }
            w2.push(lam[c]);
        }
    }
    // M-orthonormalise from the fundamental up: Cholesky QR in the M inner product,
    // G = Phi' M Phi = R' R (G is the identity to the accuracy of the two solves, so one pass
    // is accurate), Phi <- Phi R^-1 (column j stays in the span of columns 1..j, as Gram-Schmidt)
    let mphi = crate::mul(m, &phi, par);
    let g = crate::mul(phi.transpose(), &mphi, par);
    let lg = Llt::new(&g, "Phi' M Phi", par)?;
    // Phi R^-1 with R = L': solve X L' = Phi, i.e. L X' = Phi'
    let mut xt = phi.transpose().to_owned();
    solve_lower_triangular_in_place(lg.l(), xt.as_mut(), par);
    let phi = xt.transpose().to_owned();
    Ok((w2, phi))
}

/// `L^-1 A L^-T` (symmetrised) for a lower-triangular L.
fn reduced(l: MatRef<'_, f64>, a: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    let n = l.nrows();
    let mut x = a.to_owned();
    solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut xt = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, xt.as_mut(), par);
    Mat::from_fn(n, n, |i, j| 0.5 * (xt[(i, j)] + xt[(j, i)]))
}

//! The symmetric-definite generalised eigenproblem `K phi = w^2 M phi` of structural dynamics,
//! accurate at both ends of a wide spectrum.

use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Par};

use crate::spectral::self_adjoint_eigen;
use crate::{DenseError, Llt};

/// The low modes are taken from a subspace of the M-form's modes up to this factor above the
/// split, so that the modes below it converge by `1 / GUARD` per inverse iteration at least.
const GUARD: f64 = 4.0;

/// Eigenvalues `w^2` (ascending) and M-orthonormal eigenvectors (columns) of
/// `K phi = w^2 M phi`, M and K symmetric positive definite.
///
/// The symmetric eigensolver's error is about `eps * max|lambda|` on every eigenvalue (Golub &
/// Van Loan, *Matrix Computations*, 4th ed., theorem 8.1.4 and section 8.3.5). So the
/// M-reduced form `L^-1 K L^-T v = w^2 v` (M = L L', phi = L^-T v; algorithm 8.7.1; a lumped,
/// diagonal M scales rows and columns by `1 / sqrt(m_i)`) gives the stiff modes to full
/// relative accuracy but the fundamental only to about `eps w_max^2 / w_1^2`, which on a frame
/// with light rotational masses is the fifth digit or worse; the K-reduced form
/// `R^-1 M R^-T v = mu v` (K = R R', mu = 1 / w^2) the reverse. The modes with
/// `w^2 < sqrt(w_1^2 w_n^2)` (where the K-form's bound is the smaller) are taken in the
/// K-form, the others from the M-form, which is solved in full:
///
/// - the M-form's modes up to [`GUARD`] times that split span a subspace `X0` that holds the
///   low modes but for components of about `eps w_n^2 / w_j^2` along the modes j above it;
///   one step `X = K^-1 M X0` (a solve with K's Cholesky factor, the K-form's own operation,
///   refined once) shrinks those by `w_i^2 / w_j^2 <= 1 / GUARD` for a mode i below the split (Parlett, *The
///   Symmetric Eigenvalue Problem*, 1998, section 14.4, subspace iteration);
/// - the pencil projected on X, `X' K X = X' M X0` (no product with K, whose rounding would
///   swamp the fundamental) and `X' M X`, is solved in its K-form (Rayleigh-Ritz, Parlett
///   section 11.4), of the order of the subspace only.
///
/// The low modes are so as accurate as the full K-form's (the components left along the modes
/// above the subspace are at most `eps sqrt(w_n^2 / w_1^2) / GUARD^2` at the split, `eps /
/// GUARD^2` for the fundamental) for the cost of a second problem of the subspace's order, a
/// fraction of the whole where the low modes are few, as on a frame (153 of 291 on the ASCE
/// 20-story benchmark, whose rotational modes lie far above). The combined basis is M-orthonormalised from the fundamental up
/// (Cholesky QR in the M inner product, equivalent to Gram-Schmidt in that order: it leaves the
/// accurate low modes as they are and removes the small overlap of the two sets near the
/// split), so that it is complete: `sum (phi_n' M r)^2 = r' M r`.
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
    let mass = Mass::new(m, par)?;
    let lk = Llt::new(k, "K", par)?;
    // M-form, in full
    let (lam, v) = self_adjoint_eigen(mass.reduced(k), par)?;
    let phi_m = mass.back(v);
    let lam_max = lam[n - 1];
    if !(lam_max > 0.0 && lam_max.is_finite()) {
        return Err(no_convergence());
    }
    // the split sqrt(w_1^2 w_n^2), from the M-form's w_1^2 (to its relative accuracy, enough
    // for a split) and again from the accurate one if that moves it above the subspace
    let mut lam_lo = lam[0].max(f64::EPSILON * lam_max);
    let (w2_low, phi_low) = loop {
        let split = (lam_lo * lam_max).sqrt();
        let cols = lam
            .iter()
            .take_while(|&&l| l < GUARD * split)
            .count()
            .max(1);
        let (ritz, x) = low_modes(k, &mass, &lk, phi_m.as_ref().subcols(0, cols), par)?;
        let split_now = (ritz[0] * lam_max).sqrt();
        if cols == n || split_now <= split * GUARD.sqrt() {
            let low = ritz.iter().take_while(|&&l| l < split_now).count();
            break (ritz[..low].to_vec(), x.subcols(0, low).to_owned());
        }
        lam_lo = ritz[0];
    };
    let from_k = w2_low.len();
    let mut w2 = w2_low;
    let mut phi = Mat::zeros(n, n);
    for c in 0..n {
        let src = if c < from_k { &phi_low } else { &phi_m };
        for row in 0..n {
            phi[(row, c)] = src[(row, c)];
        }
        if c >= from_k {
            if !(lam[c] > 0.0 && lam[c].is_finite()) {
                return Err(no_convergence());
            }
            w2.push(lam[c]);
        }
    }
    // M-orthonormalise from the fundamental up: Cholesky QR in the M inner product,
    // G = Phi' M Phi = R' R (G is the identity to the accuracy of the two sets, so one pass
    // is accurate), Phi <- Phi R^-1 (column j stays in the span of columns 1..j, as Gram-Schmidt)
    let g = crate::mul(phi.transpose(), mass.mul(phi.as_ref()), par);
    let lg = Llt::new(&g, "Phi' M Phi", par)?;
    // Phi R^-1 with R = L': solve X L' = Phi, i.e. L X' = Phi'
    let mut xt = phi.transpose().to_owned();
    solve_lower_triangular_in_place(lg.l(), xt.as_mut(), par);
    let phi = xt.transpose().to_owned();
    Ok((w2, phi))
}

fn no_convergence() -> DenseError {
    DenseError::NoConvergence {
        what: "generalised eigenvalues",
    }
}

/// The Ritz values `w^2` (ascending) and M-orthonormal Ritz vectors of the pencil on the
/// subspace `X = K^-1 M X0`, solved in its K-form (the Ritz values whose `1 / w^2` rounds to
/// zero or below are left out: they lie far above any split).
fn low_modes(
    k: MatRef<'_, f64>,
    mass: &Mass,
    lk: &Llt,
    x0: MatRef<'_, f64>,
    par: Par,
) -> Result<(Vec<f64>, Mat<f64>), DenseError> {
    let (n, q) = x0.shape();
    // one step: a second would amplify the rounding of each column's lower modes by
    // w_i^2 / w_1^2 again and leave the columns nearly dependent
    let mut kx = mass.mul(x0);
    // one step of iterative refinement: the Cholesky solve's error, about eps |R| |R'| |x|
    // against K x, is what is left in the fundamental's Ritz value otherwise (Higham,
    // *Accuracy and Stability of Numerical Algorithms*, 2nd ed., section 12.2)
    let mut x = lk.solve(&kx);
    let mut r = crate::mul_sparse(k, &x, par);
    for j in 0..q {
        for i in 0..n {
            r[(i, j)] = kx[(i, j)] - r[(i, j)];
        }
    }
    x += lk.solve(&r);
    let mut mx = mass.mul(x.as_ref());
    // each column to unit M-norm, K X and M X with it
    for c in 0..q {
        let norm = (0..n).map(|r| x[(r, c)] * mx[(r, c)]).sum::<f64>().sqrt();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(no_convergence());
        }
        for r in 0..n {
            x[(r, c)] /= norm;
            mx[(r, c)] /= norm;
            kx[(r, c)] /= norm;
        }
    }
    // Rayleigh-Ritz in the K-form: X' K X = R R', R^-1 (X' M X) R^-T u = mu u, y = R^-T u / sqrt(mu)
    let kr = crate::symmetrise(crate::mul(x.transpose(), &kx, par));
    let mr = crate::mul(x.transpose(), &mx, par);
    let lr = Llt::new(&kr, "X' K X", par)?;
    let (mu, u) = self_adjoint_eigen(reduced(lr.l(), mr.as_ref(), par), par)?;
    let kept = mu
        .iter()
        .rev()
        .take_while(|&&v| v > 0.0 && v.is_finite())
        .count();
    if kept == 0 {
        return Err(no_convergence());
    }
    let mut w2 = Vec::with_capacity(kept);
    let mut y = Mat::zeros(q, kept);
    for c in 0..kept {
        let i = q - 1 - c;
        let s = 1.0 / mu[i].sqrt();
        for r in 0..q {
            y[(r, c)] = u[(r, i)] * s;
        }
        w2.push(1.0 / mu[i]);
    }
    solve_upper_triangular_in_place(lr.l().transpose(), y.as_mut(), par);
    Ok((w2, crate::mul(&x, &y, par)))
}

/// M, kept as its diagonal when lumped, as its Cholesky factor otherwise.
enum Mass {
    /// `m_i` and `sqrt(m_i)`.
    Lumped {
        diag: Vec<f64>,
        sqrt: Vec<f64>,
    },
    Full {
        m: Mat<f64>,
        llt: Llt,
        par: Par,
    },
}

impl Mass {
    fn new(m: MatRef<'_, f64>, par: Par) -> Result<Self, DenseError> {
        let n = m.nrows();
        let lumped = (0..n).all(|j| (0..n).all(|i| i == j || m[(i, j)] == 0.0));
        if lumped {
            let diag: Vec<f64> = (0..n).map(|i| m[(i, i)]).collect();
            if diag.iter().any(|d| !(*d > 0.0 && d.is_finite())) {
                return Err(DenseError::NotPositiveDefinite { what: "M" });
            }
            let sqrt = diag.iter().map(|d| d.sqrt()).collect();
            Ok(Self::Lumped { diag, sqrt })
        } else {
            Ok(Self::Full {
                m: m.to_owned(),
                llt: Llt::new(m, "M", par)?,
                par,
            })
        }
    }

    /// `L^-1 K L^-T` (symmetrised).
    fn reduced(&self, k: MatRef<'_, f64>) -> Mat<f64> {
        match self {
            Self::Lumped { sqrt, .. } => Mat::from_fn(k.nrows(), k.ncols(), |i, j| {
                0.5 * (k[(i, j)] + k[(j, i)]) / (sqrt[i] * sqrt[j])
            }),
            Self::Full { llt, par, .. } => reduced(llt.l(), k, *par),
        }
    }

    /// `L^-T V`.
    fn back(&self, mut v: Mat<f64>) -> Mat<f64> {
        match self {
            Self::Lumped { sqrt, .. } => {
                for c in 0..v.ncols() {
                    for (r, s) in sqrt.iter().enumerate() {
                        v[(r, c)] /= s;
                    }
                }
            }
            Self::Full { llt, par, .. } => {
                solve_upper_triangular_in_place(llt.l().transpose(), v.as_mut(), *par)
            }
        }
        v
    }

    /// `M X`.
    fn mul(&self, x: MatRef<'_, f64>) -> Mat<f64> {
        match self {
            Self::Lumped { diag, .. } => {
                Mat::from_fn(x.nrows(), x.ncols(), |r, c| diag[r] * x[(r, c)])
            }
            Self::Full { m, par, .. } => crate::mul(m, x, *par),
        }
    }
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

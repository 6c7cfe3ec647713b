//! The structural model's own dense steps (the shared helpers are plumb-dense's): the
//! symmetry rule for user matrices, Cholesky-based solves and the symmetric eigenproblem.

use faer::{Mat, MatRef};
use plumb_dense::{Llt, Parallelism};

use crate::StructureError;

/// Symmetry tolerance (relative, `||A - A'||_F / ||A||_F`) for user matrices.
pub(crate) const SYMMETRY_TOL: f64 = 1e-10;

/// Checks that a user matrix is symmetric within [`SYMMETRY_TOL`].
pub(crate) fn check_symmetric(a: MatRef<f64>, what: &'static str) -> Result<(), StructureError> {
    Ok(plumb_dense::check_symmetric(a, what, SYMMETRY_TOL)?)
}

/// Lower Cholesky factor L of a symmetric positive definite matrix (A = L L').
pub(crate) fn cholesky(a: MatRef<f64>, what: &'static str) -> Result<Mat<f64>, StructureError> {
    let par = Parallelism::Auto.par(a.nrows());
    let llt = Llt::new(a, what, par)?;
    Ok(llt.l().to_owned())
}

/// Solves `L X = B` for lower-triangular L (forward substitution).
pub(crate) fn solve_lower(l: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    let n = l.nrows();
    let mut x = b.to_owned();
    for c in 0..x.ncols() {
        for i in 0..n {
            let mut s = x[(i, c)];
            for k in 0..i {
                s -= l[(i, k)] * x[(k, c)];
            }
            x[(i, c)] = s / l[(i, i)];
        }
    }
    x
}

/// Solves `L' X = B` for lower-triangular L (back substitution).
pub(crate) fn solve_lower_transpose(l: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    let n = l.nrows();
    let mut x = b.to_owned();
    for c in 0..x.ncols() {
        for i in (0..n).rev() {
            let mut s = x[(i, c)];
            for k in i + 1..n {
                s -= l[(k, i)] * x[(k, c)];
            }
            x[(i, c)] = s / l[(i, i)];
        }
    }
    x
}

/// `M^-1 B` from the Cholesky factor of M.
pub(crate) fn spd_solve(l: MatRef<f64>, b: MatRef<f64>) -> Mat<f64> {
    let y = solve_lower(l, b);
    solve_lower_transpose(l, y.as_ref())
}

/// Eigenvalues (ascending) and orthonormal eigenvectors of a symmetric matrix.
pub(crate) fn sym_eigen(
    a: MatRef<f64>,
    what: &'static str,
) -> Result<(Vec<f64>, Mat<f64>), StructureError> {
    let par = Parallelism::Auto.par(a.nrows());
    let (vals, vecs) =
        plumb_dense::self_adjoint_eigen(a, par).map_err(|e| StructureError::Numerical {
            what,
            detail: e.to_string(),
        })?;
    // faer returns nondecreasing order; sort defensively anyway.
    let mut idx: Vec<usize> = (0..vals.len()).collect();
    idx.sort_by(|&i, &j| vals[i].total_cmp(&vals[j]));
    let sorted_vals = idx.iter().map(|&i| vals[i]).collect();
    let sorted_vecs = Mat::from_fn(vecs.nrows(), vecs.ncols(), |r, c| vecs[(r, idx[c])]);
    Ok((sorted_vals, sorted_vecs))
}

pub(crate) fn check_list(values: &[f64], what: &'static str) -> Result<(), StructureError> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            return Err(StructureError::NonFinite { what, index: i + 1 });
        }
    }
    Ok(())
}

pub(crate) fn check_positive_list(
    values: &[f64],
    what: &'static str,
) -> Result<(), StructureError> {
    check_list(values, what)?;
    for (i, &v) in values.iter().enumerate() {
        if v <= 0.0 {
            return Err(StructureError::NonPositive {
                what,
                index: i + 1,
                value: v,
            });
        }
    }
    Ok(())
}

/// Frequencies (rad/s, ascending) and mass-normalised mode shapes of K phi = w^2 M phi from the
/// lower Cholesky factor L of M, by reduction to the standard symmetric problem
/// (L^-1 K L^-T) v = w^2 v, phi = L^-T v (Golub & Van Loan, *Matrix Computations*, 4th ed.,
/// section 8.7.2, algorithm 8.7.1). Each shape's sign makes `pivot . phi` positive (the roof's
/// displacement, say); where that vanishes (to 1e-12 of the shape's largest entry), its
/// largest entry positive. Every eigenvalue must be positive (K positive definite).
pub(crate) fn mk_eigen(
    l: MatRef<f64>,
    k: MatRef<f64>,
    pivot: &[f64],
) -> Result<(Vec<f64>, Mat<f64>), StructureError> {
    let n = l.nrows();
    let x = solve_lower(l, k); // L^-1 K
    let xt = x.transpose().to_owned(); // K L^-T
    let a = solve_lower(l, xt.as_ref()); // L^-1 K L^-T
    let (lam, v) = sym_eigen(a.as_ref(), "modal analysis")?;
    let mut w = Vec::with_capacity(n);
    for (i, &l2) in lam.iter().enumerate() {
        if l2.is_nan() || l2 <= 0.0 || !l2.is_finite() {
            return Err(StructureError::Numerical {
                what: "modal analysis",
                detail: format!("eigenvalue {} of (K, M) is {l2:e}", i + 1),
            });
        }
        w.push(l2.sqrt());
    }
    let mut phi = solve_lower_transpose(l, v.as_ref());
    orient(&mut phi, pivot);
    Ok((w, phi))
}

/// Frequencies (rad/s, ascending) and M-orthonormal shapes of K phi = w^2 M phi accurate at
/// both ends of a wide spectrum (plumb-dense's [`plumb_dense::generalized_eigen`]: the low modes
/// in the K-reduced, the high ones in the M-reduced problem), signed as [`mk_eigen`].
pub(crate) fn mk_eigen_graded(
    m: MatRef<f64>,
    k: MatRef<f64>,
    pivot: &[f64],
) -> Result<(Vec<f64>, Mat<f64>), StructureError> {
    let par = Parallelism::Auto.par(m.nrows());
    let (w2, mut phi) =
        plumb_dense::generalized_eigen(m, k, par).map_err(|e| StructureError::Numerical {
            what: "modal analysis",
            detail: e.to_string(),
        })?;
    orient(&mut phi, pivot);
    Ok((w2.iter().map(|v| v.sqrt()).collect(), phi))
}

/// Signs each column so that `pivot . phi` is positive (the largest entry where that
/// vanishes to 1e-12 of the column's largest entry).
fn orient(phi: &mut Mat<f64>, pivot: &[f64]) {
    let n = phi.nrows();
    for c in 0..phi.ncols() {
        let along: f64 = (0..n)
            .filter(|&r| pivot[r] != 0.0)
            .map(|r| pivot[r] * phi[(r, c)])
            .sum();
        let scale = (0..n).fold(0.0f64, |a, r| a.max(phi[(r, c)].abs()));
        let sign = if along.abs() > 1e-12 * scale {
            along
        } else {
            let mut best = 0.0f64;
            for r in 0..n {
                if phi[(r, c)].abs() > best.abs() + 1e-12 * scale {
                    best = phi[(r, c)];
                }
            }
            best
        };
        if sign < 0.0 {
            for r in 0..n {
                phi[(r, c)] = -phi[(r, c)];
            }
        }
    }
}

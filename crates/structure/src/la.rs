//! Small dense helpers on faer matrices (private).

use faer::{Mat, MatRef, Side};

use crate::StructureError;

pub(crate) fn max_abs(a: MatRef<f64>) -> f64 {
    let mut m = 0.0f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            m = m.max(a[(i, j)].abs());
        }
    }
    m
}

pub(crate) fn check_finite_mat(a: MatRef<f64>, what: &'static str) -> Result<(), StructureError> {
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            if !a[(i, j)].is_finite() {
                return Err(StructureError::NonFiniteMatrix {
                    what,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

pub(crate) fn check_shape(
    a: MatRef<f64>,
    what: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), StructureError> {
    if a.nrows() != rows || a.ncols() != cols {
        return Err(StructureError::Dimension {
            what,
            expected_rows: rows,
            expected_cols: cols,
            rows: a.nrows(),
            cols: a.ncols(),
        });
    }
    Ok(())
}

/// Relative asymmetry `max|A - A'| / max|A|` (0 for the zero matrix).
pub(crate) fn asymmetry(a: MatRef<f64>) -> f64 {
    let scale = max_abs(a);
    if scale == 0.0 {
        return 0.0;
    }
    let n = a.nrows();
    let mut d = 0.0f64;
    for j in 0..n {
        for i in 0..j {
            d = d.max((a[(i, j)] - a[(j, i)]).abs());
        }
    }
    d / scale
}

/// Symmetry tolerance (relative) for user matrices.
pub(crate) const SYMMETRY_TOL: f64 = 1e-10;

pub(crate) fn check_symmetric(a: MatRef<f64>, what: &'static str) -> Result<(), StructureError> {
    let asym = asymmetry(a);
    if asym > SYMMETRY_TOL {
        return Err(StructureError::NotSymmetric {
            what,
            asymmetry: asym,
        });
    }
    Ok(())
}

/// `(A + A') / 2`.
pub(crate) fn symmetrise(a: MatRef<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

/// Lower Cholesky factor L of a symmetric positive definite matrix (A = L L').
pub(crate) fn cholesky(a: MatRef<f64>, what: &'static str) -> Result<Mat<f64>, StructureError> {
    let llt = a
        .llt(Side::Lower)
        .map_err(|_| StructureError::NotPositiveDefinite { what })?;
    let l = llt.L().to_owned();
    // faer leaves the strict upper triangle of L unspecified in some paths: clear it.
    Ok(Mat::from_fn(l.nrows(), l.ncols(), |i, j| {
        if i >= j {
            l[(i, j)]
        } else {
            0.0
        }
    }))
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
    let s = symmetrise(a);
    let evd = s
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| StructureError::Numerical {
            what,
            detail: format!("{e:?}"),
        })?;
    let vals: Vec<f64> = (0..s.nrows()).map(|i| evd.S().column_vector()[i]).collect();
    let vecs = evd.U().to_owned();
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

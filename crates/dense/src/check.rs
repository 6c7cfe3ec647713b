//! Input checks and symmetry.

use faer::Mat;

use crate::{fro, AsRealMat, DenseError};

/// Checks that `m` is `rows x cols`.
pub fn check_shape(
    m: impl AsRealMat,
    what: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), DenseError> {
    let m = m.as_mat_ref();
    if m.nrows() != rows || m.ncols() != cols {
        return Err(DenseError::Dimension {
            what,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    Ok(())
}

/// Checks that `m` is square and returns its order.
pub fn check_square(m: impl AsRealMat, what: &'static str) -> Result<usize, DenseError> {
    let m = m.as_mat_ref();
    let n = m.nrows();
    check_shape(m, what, n, n)?;
    Ok(n)
}

/// Checks that every entry of `m` is finite; the error names the first offender in
/// column-major order.
pub fn check_finite(m: impl AsRealMat, what: &'static str) -> Result<(), DenseError> {
    let m = m.as_mat_ref();
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(DenseError::NonFinite {
                    what,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// True when every entry of `m` is finite.
pub fn all_finite(m: impl AsRealMat) -> bool {
    check_finite(m, "").is_ok()
}

/// Relative asymmetry `||M - M'||_F / ||M||_F` of a square matrix (0 for the zero matrix).
pub fn asymmetry(m: impl AsRealMat) -> f64 {
    let m = m.as_mat_ref();
    let n = m.nrows();
    let mut d = 0.0;
    for j in 0..n {
        for i in 0..n {
            let e = m[(i, j)] - m[(j, i)];
            d += e * e;
        }
    }
    let nm = fro(m);
    if nm == 0.0 {
        0.0
    } else {
        d.sqrt() / nm
    }
}

/// Checks that [`asymmetry`] is at most `tol`.
pub fn check_symmetric(m: impl AsRealMat, what: &'static str, tol: f64) -> Result<(), DenseError> {
    let a = asymmetry(m);
    if a > tol {
        return Err(DenseError::NotSymmetric { what, asymmetry: a });
    }
    Ok(())
}

/// The symmetric part `(M + M') / 2`.
pub fn symmetrise(m: impl AsRealMat) -> Mat<f64> {
    let m = m.as_mat_ref();
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

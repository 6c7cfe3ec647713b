//! Small dense helpers on faer: input checks, Frobenius norms, checked LU inverses.

use faer::linalg::solvers::DenseSolveCore;
use faer::{Mat, MatRef};

use crate::RiccatiError;

/// Checks that `m` is `rows x cols`.
pub(crate) fn check_shape(
    m: MatRef<f64>,
    what: &'static str,
    rows: usize,
    cols: usize,
) -> Result<(), RiccatiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(RiccatiError::Dimension {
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
pub(crate) fn check_square(m: MatRef<f64>, what: &'static str) -> Result<usize, RiccatiError> {
    let n = m.nrows();
    check_shape(m, what, n, n)?;
    Ok(n)
}

/// Checks that every entry of `m` is finite.
pub(crate) fn check_finite(m: MatRef<f64>, what: &'static str) -> Result<(), RiccatiError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(RiccatiError::NonFinite {
                    what,
                    row: i,
                    col: j,
                });
            }
        }
    }
    Ok(())
}

/// Relative asymmetry `||M - M'||_F / ||M||_F` (0 for the zero matrix).
pub(crate) fn asymmetry(m: MatRef<f64>) -> f64 {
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

/// Checks symmetry within `tol` (relative, Frobenius).
pub(crate) fn check_symmetric(
    m: MatRef<f64>,
    which: &'static str,
    tol: f64,
) -> Result<(), RiccatiError> {
    let a = asymmetry(m);
    if a > tol {
        return Err(RiccatiError::NotSymmetric {
            which,
            asymmetry: a,
        });
    }
    Ok(())
}

/// `(M + M') / 2`.
pub(crate) fn symmetrised(m: MatRef<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| 0.5 * (m[(i, j)] + m[(j, i)]))
}

/// Frobenius norm.
pub(crate) fn fro(m: MatRef<f64>) -> f64 {
    m.norm_l2()
}

/// 1-norm (maximum column sum).
pub(crate) fn norm1(m: MatRef<f64>) -> f64 {
    let mut best = 0.0f64;
    for j in 0..m.ncols() {
        let mut s = 0.0;
        for i in 0..m.nrows() {
            s += m[(i, j)].abs();
        }
        best = best.max(s);
    }
    best
}

/// An inverse from partial-pivoting LU together with `log |det M|`; `Err(Singular)` when a
/// pivot is zero or below `n * eps` times the largest pivot.
pub(crate) fn inverse_logdet(m: MatRef<f64>, what: &str) -> Result<(Mat<f64>, f64), RiccatiError> {
    let n = m.nrows();
    if n == 0 {
        return Ok((Mat::zeros(0, 0), 0.0));
    }
    let lu = m.partial_piv_lu();
    let u = lu.U();
    let mut umax = 0.0f64;
    for i in 0..n {
        umax = umax.max(u[(i, i)].abs());
    }
    let mut logdet = 0.0;
    for i in 0..n {
        let p = u[(i, i)].abs();
        if !(p > (n as f64) * f64::EPSILON * umax) {
            return Err(RiccatiError::Singular {
                what: format!("{what} (LU pivot {p:.3e}, largest {umax:.3e})"),
            });
        }
        logdet += p.ln();
    }
    let inv = lu.inverse();
    check_finite(inv.as_ref(), "inverse").map_err(|_| RiccatiError::Singular {
        what: format!("{what} (non-finite inverse)"),
    })?;
    Ok((inv, logdet))
}

/// `A' X + X A - X G X + Q` (the Riccati residual) and the scale
/// `||Q|| + 2 ||A' X|| + ||X G X||` it is measured against (Frobenius).
pub(crate) fn care_residual(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    x: MatRef<f64>,
) -> (Mat<f64>, f64) {
    let atx = a.transpose() * x;
    let xgx = x * g * x;
    let r = &atx + atx.transpose() - &xgx + q;
    let scale = fro(q) + 2.0 * fro(atx.as_ref()) + fro(xgx.as_ref());
    (r, scale)
}

/// Relative Riccati residual `||A'X + XA - XGX + Q||_F / (||Q|| + 2||A'X|| + ||XGX||)`.
pub(crate) fn care_relative_residual(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    x: MatRef<f64>,
) -> f64 {
    let (r, scale) = care_residual(a, g, q, x);
    let nr = fro(r.as_ref());
    if scale == 0.0 {
        nr
    } else {
        nr / scale
    }
}

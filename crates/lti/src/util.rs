//! Small dense helpers on faer matrices shared by the modules of this crate.

use faer::linalg::solvers::Solve;
use faer::{c64, Mat, MatRef};

use crate::LtiError;

/// Matrix 1-norm: the largest absolute column sum.
pub(crate) fn norm1(a: MatRef<'_, f64>) -> f64 {
    (0..a.ncols())
        .map(|j| (0..a.nrows()).map(|i| a[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// True when every entry is finite.
pub(crate) fn all_finite(a: MatRef<'_, f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

/// Singular values (non-increasing) of a real matrix; empty for an empty matrix.
pub(crate) fn singular_values(
    a: MatRef<'_, f64>,
    what: &'static str,
) -> Result<Vec<f64>, LtiError> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(Vec::new());
    }
    a.singular_values().map_err(|e| LtiError::Numerical {
        what,
        detail: format!("SVD failed: {e:?}"),
    })
}

/// Largest singular value of a complex matrix (0 for an empty one).
pub(crate) fn sigma_max_c(a: MatRef<'_, c64>) -> Result<f64, LtiError> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(0.0);
    }
    let s = a.singular_values().map_err(|e| LtiError::Numerical {
        what: "singular values of the frequency response",
        detail: format!("SVD failed: {e:?}"),
    })?;
    Ok(s.first().copied().unwrap_or(0.0))
}

/// Solves `a x = b` for square `a` after checking that `a` is well conditioned:
/// `sigma_min(a) / max(sigma_max(a), scale)` must exceed `threshold`. `scale` is the size of
/// the data `a` was formed from (for a loop matrix `I - D22 Dk`, `1 + ||D22|| ||Dk||`), so
/// that cancellation in forming `a` counts as ill-conditioning.
pub(crate) fn checked_solve(
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
    what: &'static str,
    scale: f64,
    threshold: f64,
) -> Result<Mat<f64>, LtiError> {
    if a.nrows() == 0 {
        return Ok(Mat::zeros(0, b.ncols()));
    }
    let s = singular_values(a, what)?;
    let (hi, lo) = (s[0], s[s.len() - 1]);
    let denom = hi.max(scale);
    let rc = if denom > 0.0 { lo / denom } else { 0.0 };
    if rc.is_nan() || rc <= threshold {
        return Err(LtiError::Singular {
            what,
            rcond: rc,
            threshold,
        });
    }
    let x = a.partial_piv_lu().solve(b);
    if !all_finite(x.as_ref()) {
        return Err(LtiError::Singular {
            what,
            rcond: rc,
            threshold,
        });
    }
    Ok(x)
}

/// Largest singular value of a real matrix (0 for an empty one).
pub(crate) fn sigma_max(a: MatRef<'_, f64>, what: &'static str) -> Result<f64, LtiError> {
    Ok(singular_values(a, what)?.first().copied().unwrap_or(0.0))
}

/// Block matrix from a grid of blocks; `None` entries are zero blocks. Row heights and
/// column widths are given explicitly so that empty or zero blocks need no shape.
pub(crate) fn blocks(
    rows: &[usize],
    cols: &[usize],
    grid: &[&[Option<MatRef<'_, f64>>]],
) -> Mat<f64> {
    let nr: usize = rows.iter().sum();
    let nc: usize = cols.iter().sum();
    let mut out = Mat::<f64>::zeros(nr, nc);
    let mut r0 = 0;
    for (bi, &h) in rows.iter().enumerate() {
        let mut c0 = 0;
        for (bj, &w) in cols.iter().enumerate() {
            if let Some(blk) = grid[bi][bj] {
                debug_assert_eq!((blk.nrows(), blk.ncols()), (h, w));
                out.as_mut().submatrix_mut(r0, c0, h, w).copy_from(blk);
            }
            c0 += w;
        }
        r0 += h;
    }
    out
}

/// Identity matrix of order n.
pub(crate) fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

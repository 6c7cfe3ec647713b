//! Small dense helpers on faer used by the synthesis formulas.

use faer::linalg::solvers::DenseSolveCore;
use faer::{c64, Mat, MatRef, Side};

use crate::SynthesisError;

pub(crate) fn t(a: &Mat<f64>) -> Mat<f64> {
    a.transpose().to_owned()
}

pub(crate) fn mul(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    a * b
}

pub(crate) fn mul3(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>) -> Mat<f64> {
    &(a * b) * c
}

pub(crate) fn scale(s: f64, a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| s * a[(i, j)])
}

pub(crate) fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

pub(crate) fn block(a: &Mat<f64>, r0: usize, nr: usize, c0: usize, nc: usize) -> Mat<f64> {
    a.as_ref().submatrix(r0, c0, nr, nc).to_owned()
}

pub(crate) fn rows(a: &Mat<f64>, r0: usize, nr: usize) -> Mat<f64> {
    block(a, r0, nr, 0, a.ncols())
}

pub(crate) fn cols(a: &Mat<f64>, c0: usize, nc: usize) -> Mat<f64> {
    block(a, 0, a.nrows(), c0, nc)
}

pub(crate) fn hcat(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let (m, na) = (a.nrows().max(b.nrows()), a.ncols());
    Mat::from_fn(m, na + b.ncols(), |i, j| {
        if j < na {
            a[(i, j)]
        } else {
            b[(i, j - na)]
        }
    })
}

pub(crate) fn vcat(a: &Mat<f64>, b: &Mat<f64>) -> Mat<f64> {
    let (ma, n) = (a.nrows(), a.ncols().max(b.ncols()));
    Mat::from_fn(ma + b.nrows(), n, |i, j| {
        if i < ma {
            a[(i, j)]
        } else {
            b[(i - ma, j)]
        }
    })
}

/// Symmetric part (M + M') / 2.
pub(crate) fn sym(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

pub(crate) fn fro(a: &Mat<f64>) -> f64 {
    a.norm_l2()
}

/// Singular values, nonincreasing.
pub(crate) fn singular_values(a: MatRef<f64>) -> Result<Vec<f64>, SynthesisError> {
    if a.nrows() == 0 || a.ncols() == 0 {
        return Ok(vec![]);
    }
    a.singular_values().map_err(|_| SynthesisError::Numerical {
        what: "singular values",
    })
}

pub(crate) fn sigma_max(a: &Mat<f64>) -> Result<f64, SynthesisError> {
    Ok(singular_values(a.as_ref())?.first().copied().unwrap_or(0.0))
}

/// Smallest singular value of a complex matrix (0 when it has more rows than columns is not
/// implied: the caller chooses the orientation).
pub(crate) fn sigma_min_c(a: &Mat<c64>) -> Result<f64, SynthesisError> {
    let s = a.singular_values().map_err(|_| SynthesisError::Numerical {
        what: "complex singular values",
    })?;
    Ok(s.last().copied().unwrap_or(0.0))
}

/// Eigenvalues of a real square matrix.
pub(crate) fn eigenvalues(a: &Mat<f64>) -> Result<Vec<c64>, SynthesisError> {
    if a.nrows() == 0 {
        return Ok(vec![]);
    }
    plumb_riccati::schur::eigvals(a.as_ref()).map_err(|_| SynthesisError::Numerical {
        what: "eigenvalues",
    })
}

/// (min, max) eigenvalue of the symmetric part of `a`.
pub(crate) fn sym_eig_range(a: &Mat<f64>) -> Result<(f64, f64), SynthesisError> {
    if a.nrows() == 0 {
        return Ok((0.0, 0.0));
    }
    let s = sym(a);
    let e = s
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| SynthesisError::Numerical {
            what: "symmetric eigenvalues",
        })?;
    Ok((e[0], e[e.len() - 1]))
}

pub(crate) fn spectral_radius(a: &Mat<f64>) -> Result<f64, SynthesisError> {
    Ok(eigenvalues(a)?.iter().map(|z| z.norm()).fold(0.0, f64::max))
}

/// Inverse of a small square matrix, refused when its reciprocal 2-norm condition number is
/// below 1e-14.
pub(crate) fn inv(a: &Mat<f64>, what: &'static str) -> Result<Mat<f64>, SynthesisError> {
    let n = a.nrows();
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let s = singular_values(a.as_ref())?;
    let rcond = if s[0] > 0.0 { s[n - 1] / s[0] } else { 0.0 };
    if !(rcond > 1e-14) {
        return Err(SynthesisError::Singular { what, rcond });
    }
    Ok(a.full_piv_lu().inverse())
}

pub(crate) fn all_finite(a: &Mat<f64>) -> bool {
    (0..a.ncols()).all(|j| (0..a.nrows()).all(|i| a[(i, j)].is_finite()))
}

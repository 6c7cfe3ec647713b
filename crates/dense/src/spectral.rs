//! Singular values, the SVD and symmetric eigenvalues through faer's lower-level routines
//! with an explicit parallelism (faer's `Mat::svd`, `singular_values` and `self_adjoint_eigen`
//! read the global one). The eigenvalues of a general matrix are plumb-riccati's
//! (`plumb_riccati::schur::eigvals`, plumb's one entry point for them).

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::{evd, svd as fsvd};
use faer::mat::AsMatRef;
use faer::traits::ComplexField;
use faer::{Auto, Mat, Par};

use crate::{symmetrise, AsRealMat, DenseError};

/// The singular values, non-increasing, of a real or complex matrix (empty for an empty one).
pub fn singular_values<T: ComplexField<Real = f64>>(
    a: impl AsMatRef<T = T, Rows = usize, Cols = usize>,
    par: Par,
) -> Result<Vec<f64>, DenseError> {
    let a = a.as_mat_ref();
    let (m, n) = a.shape();
    if m == 0 || n == 0 {
        return Ok(Vec::new());
    }
    let no = fsvd::ComputeSvdVectors::No;
    let mut s = Diag::<T>::zeros(m.min(n));
    let req = fsvd::svd_scratch::<T>(m, n, no, no, par, Default::default());
    fsvd::svd(
        a,
        s.as_mut(),
        None,
        None,
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|_| DenseError::NoConvergence { what: "SVD" })?;
    Ok(s.column_vector()
        .iter()
        .map(faer::traits::math_utils::real)
        .collect())
}

/// The largest singular value (0 for an empty matrix).
pub fn sigma_max<T: ComplexField<Real = f64>>(
    a: impl AsMatRef<T = T, Rows = usize, Cols = usize>,
    par: Par,
) -> Result<f64, DenseError> {
    Ok(singular_values(a, par)?.first().copied().unwrap_or(0.0))
}

/// The smallest singular value, `min(rows, cols)`-th (0 for an empty matrix).
pub fn sigma_min<T: ComplexField<Real = f64>>(
    a: impl AsMatRef<T = T, Rows = usize, Cols = usize>,
    par: Par,
) -> Result<f64, DenseError> {
    Ok(singular_values(a, par)?.last().copied().unwrap_or(0.0))
}

/// A full singular value decomposition `A = U diag(s) V'`.
#[derive(Debug, Clone)]
pub struct Svd {
    /// Left singular vectors, rows x rows.
    pub u: Mat<f64>,
    /// Singular values, non-increasing, `min(rows, cols)` of them.
    pub s: Vec<f64>,
    /// Right singular vectors, cols x cols.
    pub v: Mat<f64>,
}

/// The full SVD of a real matrix.
pub fn svd(a: impl AsRealMat, par: Par) -> Result<Svd, DenseError> {
    let a = a.as_mat_ref();
    let (m, n) = a.shape();
    let full = fsvd::ComputeSvdVectors::Full;
    let mut u = Mat::zeros(m, m);
    let mut v = Mat::zeros(n, n);
    let mut s = Diag::<f64>::zeros(m.min(n));
    let req = fsvd::svd_scratch::<f64>(m, n, full, full, par, Default::default());
    fsvd::svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|_| DenseError::NoConvergence { what: "SVD" })?;
    let s = s.column_vector().iter().copied().collect();
    Ok(Svd { u, s, v })
}

/// Eigenvalues (non-decreasing) and, with `vectors`, orthonormal eigenvectors of the
/// symmetric part of a real square matrix, by the implicit QR algorithm on the tridiagonal
/// form at every order (Golub & Van Loan, *Matrix Computations*, 4th ed., algorithm 8.3.3,
/// backward stable). faer's default switches to divide and conquer above order 128, whose
/// pairs on a strongly graded matrix are far from backward stable: on the ASCE 20-story
/// benchmark frame's M-reduced stiffness (order 291) residuals of 9e-4 `||A||` and
/// eigenvalues 1e-5 `||A||` off, against 1e-15 by QR (`tests/self_adjoint.rs` and
/// plumb-structure's `tests/benchmark20.rs` keep both).
fn symmetric_evd(
    a: impl AsRealMat,
    vectors: bool,
    par: Par,
) -> Result<(Vec<f64>, Option<Mat<f64>>), DenseError> {
    let mut params = <evd::SelfAdjointEvdParams as Auto<f64>>::auto();
    params.recursion_threshold = usize::MAX;
    let s = symmetrise(a);
    let n = s.nrows();
    let mut u = vectors.then(|| Mat::zeros(n, n));
    let mut d = Diag::<f64>::zeros(n);
    let compute = if vectors {
        evd::ComputeEigenvectors::Yes
    } else {
        evd::ComputeEigenvectors::No
    };
    let req = evd::self_adjoint_evd_scratch::<f64>(n, compute, par, params.into());
    evd::self_adjoint_evd(
        s.as_ref(),
        d.as_mut(),
        u.as_mut().map(|u| u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        params.into(),
    )
    .map_err(|_| DenseError::NoConvergence {
        what: "symmetric eigenvalues",
    })?;
    Ok((d.column_vector().iter().copied().collect(), u))
}

/// Eigenvalues (non-decreasing) and orthonormal eigenvectors (columns, in the same order) of
/// the symmetric part of a real square matrix, by the tridiagonal QR algorithm at every order
/// (faer's divide and conquer is not backward stable on graded matrices: see `symmetric_evd`).
pub fn self_adjoint_eigen(a: impl AsRealMat, par: Par) -> Result<(Vec<f64>, Mat<f64>), DenseError> {
    let (d, u) = symmetric_evd(a, true, par)?;
    Ok((d, u.unwrap_or_else(|| Mat::zeros(0, 0))))
}

/// Eigenvalues (non-decreasing) of the symmetric part of a real square matrix.
pub fn self_adjoint_eigenvalues(a: impl AsRealMat, par: Par) -> Result<Vec<f64>, DenseError> {
    Ok(symmetric_evd(a, false, par)?.0)
}

//! Small complex dense kernels on faer with an explicit `Par` (private): LU solves, Hermitian
//! eigendecompositions, SVDs and eigenvalues of the frequency-wise mu problems.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors};
use faer::linalg::lu::partial_pivoting::{factor as lu_factor, solve as lu_solve};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::traits::Conjugate;
use faer::{c64, Mat, MatRef, Par};

pub(crate) const ZERO: c64 = c64 { re: 0.0, im: 0.0 };

/// `a x = b` by LU with partial pivoting; None when a is singular or the solution is not
/// finite.
pub(crate) fn solve(a: MatRef<'_, c64>, b: MatRef<'_, c64>, par: Par) -> Option<Mat<c64>> {
    let n = a.nrows();
    let mut lu = a.to_owned();
    let mut perm = vec![0usize; n];
    let mut perm_inv = vec![0usize; n];
    let req = lu_factor::lu_in_place_scratch::<usize, c64>(n, n, par, Default::default()).or(
        lu_solve::solve_in_place_scratch::<usize, c64>(n, b.ncols(), par),
    );
    let mut mem = MemBuffer::new(req);
    let stack = MemStack::new(&mut mem);
    let (_, p) = lu_factor::lu_in_place(
        lu.as_mut(),
        &mut perm,
        &mut perm_inv,
        par,
        stack,
        Default::default(),
    );
    let mut x = b.to_owned();
    lu_solve::solve_in_place(lu.as_ref(), lu.as_ref(), p, x.as_mut(), par, stack);
    all_finite(x.as_ref()).then_some(x)
}

pub(crate) fn all_finite(a: MatRef<'_, c64>) -> bool {
    (0..a.ncols())
        .all(|j| (0..a.nrows()).all(|i| a[(i, j)].re.is_finite() && a[(i, j)].im.is_finite()))
}

/// Eigenvalues (ascending) and, if asked, orthonormal eigenvectors of a Hermitian matrix (its
/// lower triangle is read).
pub(crate) fn herm_eig(
    h: MatRef<'_, c64>,
    vectors: bool,
    par: Par,
) -> Option<(Vec<f64>, Option<Mat<c64>>)> {
    let n = h.nrows();
    let want = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let mut s = Diag::<c64>::zeros(n);
    let mut u = vectors.then(|| Mat::<c64>::zeros(n, n));
    let mut mem = MemBuffer::new(evd::self_adjoint_evd_scratch::<c64>(
        n,
        want,
        par,
        Default::default(),
    ));
    evd::self_adjoint_evd(
        h,
        s.as_mut(),
        u.as_mut().map(|u| u.as_mut()),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .ok()?;
    let vals: Vec<f64> = (0..n).map(|i| s[i].re).collect();
    vals.iter().all(|v| v.is_finite()).then_some((vals, u))
}

/// Thin SVD: singular values (non-increasing), U (p x k), V (m x k), k = min(p, m).
pub(crate) fn svd_thin(a: MatRef<'_, c64>, par: Par) -> Option<(Vec<f64>, Mat<c64>, Mat<c64>)> {
    let (p, m) = a.shape();
    let k = p.min(m);
    if k == 0 {
        return Some((Vec::new(), Mat::zeros(p, 0), Mat::zeros(m, 0)));
    }
    let mut s = Diag::<c64>::zeros(k);
    let mut u = Mat::<c64>::zeros(p, k);
    let mut v = Mat::<c64>::zeros(m, k);
    let mut mem = MemBuffer::new(svd::svd_scratch::<c64>(
        p,
        m,
        ComputeSvdVectors::Thin,
        ComputeSvdVectors::Thin,
        par,
        Default::default(),
    ));
    svd::svd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        Some(v.as_mut()),
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .ok()?;
    let vals: Vec<f64> = (0..k).map(|i| s[i].re).collect();
    vals.iter().all(|v| v.is_finite()).then_some((vals, u, v))
}

/// Largest singular value (0 for an empty matrix).
pub(crate) fn sigma_max(a: MatRef<'_, c64>, par: Par) -> Option<f64> {
    Some(svd_thin(a, par)?.0.first().copied().unwrap_or(0.0))
}

/// Eigenvalues of a square complex matrix.
pub(crate) fn eigvals(a: MatRef<'_, c64>, par: Par) -> Option<Vec<c64>> {
    let n = a.nrows();
    if n == 0 {
        return Some(Vec::new());
    }
    let mut s = Diag::<c64>::zeros(n);
    let mut mem = MemBuffer::new(evd::evd_scratch::<c64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        par,
        Default::default(),
    ));
    evd::evd_cplx(
        a,
        s.as_mut(),
        None,
        None,
        par,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .ok()?;
    let v: Vec<c64> = (0..n).map(|i| s[i]).collect();
    v.iter()
        .all(|z| z.re.is_finite() && z.im.is_finite())
        .then_some(v)
}

/// `a b` with an explicit `Par`.
pub(crate) fn mul<L, R>(a: MatRef<'_, L>, b: MatRef<'_, R>, par: Par) -> Mat<c64>
where
    L: Conjugate<Canonical = c64>,
    R: Conjugate<Canonical = c64>,
{
    let mut c = Mat::<c64>::zeros(a.nrows(), b.ncols());
    faer::linalg::matmul::matmul(
        c.as_mut(),
        faer::Accum::Replace,
        a,
        b,
        c64::new(1.0, 0.0),
        par,
    );
    c
}

/// Euclidean norm of a complex vector slice.
pub(crate) fn norm2(v: &[c64]) -> f64 {
    v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()
}

/// The complex matrix of a real one.
pub(crate) fn complexify(a: MatRef<'_, f64>) -> Mat<c64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| c64::new(a[(i, j)], 0.0))
}

//! LU, Cholesky and column-pivoted QR factorisations through faer's lower-level routines,
//! which take the parallelism explicitly (faer's `partial_piv_lu`, `llt`, `col_piv_qr` and
//! their `solve` / `inverse` read the global one). Each stores factors in the layout of
//! faer's own solver types, so results are those of faer's high-level API run with `par`.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::{cholesky, lu, qr};
use faer::perm::PermRef;
use faer::traits::ComplexField;
use faer::{c64, Conj, Mat, MatRef, Par};

use crate::{singular_values, AsRealMat, DenseError};

/// Splits a packed factorisation `[L\U]` into unit-lower L and upper U, as faer's solvers do.
fn split_lu<T: ComplexField>(packed: Mat<T>) -> (Mat<T>, Mat<T>) {
    let (m, n) = packed.shape();
    let size = m.min(n);
    let l = Mat::from_fn(m, size, |i, j| match i.cmp(&j) {
        std::cmp::Ordering::Greater => packed[(i, j)].clone(),
        std::cmp::Ordering::Equal => T::one_impl(),
        std::cmp::Ordering::Less => T::zero_impl(),
    });
    let u = Mat::from_fn(size, n, |i, j| {
        if i <= j {
            packed[(i, j)].clone()
        } else {
            T::zero_impl()
        }
    });
    (l, u)
}

/// Partial-pivoting LU factors `(L, U, perm, perm_inv)` of `a`.
fn lu_factor<T: ComplexField>(
    a: MatRef<'_, T>,
    par: Par,
) -> (Mat<T>, Mat<T>, Vec<usize>, Vec<usize>) {
    let mut packed = a.to_owned();
    let (m, n) = packed.shape();
    let mut fwd = vec![0usize; m];
    let mut bwd = vec![0usize; m];
    let req = lu::partial_pivoting::factor::lu_in_place_scratch::<usize, T>(
        m,
        n,
        par,
        Default::default(),
    );
    lu::partial_pivoting::factor::lu_in_place(
        packed.as_mut(),
        &mut fwd,
        &mut bwd,
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    );
    let (l, u) = split_lu(packed);
    (l, u, fwd, bwd)
}

/// `L U X = P B` solved in place of `x`.
fn lu_solve_in_place<T: ComplexField>(
    l: MatRef<'_, T>,
    u: MatRef<'_, T>,
    p: PermRef<'_, usize>,
    x: &mut Mat<T>,
    par: Par,
) {
    let n = l.nrows();
    assert!(u.ncols() == n && x.nrows() == n, "LU solve: shapes");
    let req = lu::partial_pivoting::solve::solve_in_place_scratch::<usize, T>(n, x.ncols(), par);
    lu::partial_pivoting::solve::solve_in_place_with_conj(
        l,
        u,
        p,
        Conj::No,
        x.as_mut(),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
    );
}

/// `A^-1 B` for a complex square A by LU with partial pivoting (entries are inf / NaN when A
/// is singular: the caller checks).
pub fn lu_solve_complex(a: MatRef<'_, c64>, b: MatRef<'_, c64>, par: Par) -> Mat<c64> {
    let (l, u, fwd, bwd) = lu_factor(a, par);
    let mut x = b.to_owned();
    lu_solve_in_place(l.as_ref(), u.as_ref(), perm(&fwd, &bwd), &mut x, par);
    x
}

fn perm<'a>(fwd: &'a [usize], bwd: &'a [usize]) -> PermRef<'a, usize> {
    // SAFETY: the two arrays come from one faer factorisation, which returns a permutation
    // and its inverse.
    unsafe { PermRef::new_unchecked(fwd, bwd, fwd.len()) }
}

/// LU factorisation with partial (row) pivoting, `P A = L U`.
pub struct Lu {
    l: Mat<f64>,
    u: Mat<f64>,
    fwd: Vec<usize>,
    bwd: Vec<usize>,
    par: Par,
}

impl Lu {
    /// Factorises `a` (any shape).
    pub fn new(a: impl AsRealMat, par: Par) -> Self {
        let (l, u, fwd, bwd) = lu_factor(a.as_mat_ref(), par);
        Self {
            l,
            u,
            fwd,
            bwd,
            par,
        }
    }

    /// The upper factor U.
    pub fn u(&self) -> MatRef<'_, f64> {
        self.u.as_ref()
    }

    /// `A^-1 B` (A square).
    pub fn solve(&self, b: impl AsRealMat) -> Mat<f64> {
        let mut x = b.as_mat_ref().to_owned();
        lu_solve_in_place(
            self.l.as_ref(),
            self.u.as_ref(),
            perm(&self.fwd, &self.bwd),
            &mut x,
            self.par,
        );
        x
    }

    /// `A^-1` (A square).
    pub fn inverse(&self) -> Mat<f64> {
        let n = self.l.nrows();
        assert!(self.u.ncols() == n, "Lu::inverse: not square");
        let mut out = Mat::zeros(n, n);
        let req = lu::partial_pivoting::inverse::inverse_scratch::<usize, f64>(n, self.par);
        lu::partial_pivoting::inverse::inverse(
            out.as_mut(),
            self.l.as_ref(),
            self.u.as_ref(),
            perm(&self.fwd, &self.bwd),
            self.par,
            MemStack::new(&mut MemBuffer::new(req)),
        );
        out
    }
}

/// The inverse of a square matrix by LU with full pivoting (faer's `full_piv_lu().inverse()`
/// with `par`). The caller decides beforehand whether the matrix is invertible enough.
pub fn inverse(a: impl AsRealMat, par: Par) -> Mat<f64> {
    let mut packed = a.as_mat_ref().to_owned();
    let (m, n) = packed.shape();
    assert_eq!(m, n, "inverse: not square");
    let (mut rf, mut rb) = (vec![0usize; n], vec![0usize; n]);
    let (mut cf, mut cb) = (vec![0usize; n], vec![0usize; n]);
    let req =
        lu::full_pivoting::factor::lu_in_place_scratch::<usize, f64>(n, n, par, Default::default());
    lu::full_pivoting::factor::lu_in_place(
        packed.as_mut(),
        &mut rf,
        &mut rb,
        &mut cf,
        &mut cb,
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    );
    let (l, u) = split_lu(packed);
    let mut out = Mat::zeros(n, n);
    let req = lu::full_pivoting::inverse::inverse_scratch::<usize, f64>(n, par);
    lu::full_pivoting::inverse::inverse(
        out.as_mut(),
        l.as_ref(),
        u.as_ref(),
        perm(&rf, &rb),
        perm(&cf, &cb),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
    );
    out
}

/// Reciprocal 2-norm condition number `sigma_min / sigma_max` at or below which
/// [`inverse_checked`] refuses to invert (about 100 eps: the inverse would carry no correct
/// digit relative to its size).
pub const INVERSE_MIN_RCOND: f64 = 1e-14;

/// [`inverse`] after checking that `sigma_min / sigma_max` exceeds [`INVERSE_MIN_RCOND`]
/// (`Singular` naming `what` otherwise); the inverse of a 0 x 0 matrix is empty.
pub fn inverse_checked(
    a: impl AsRealMat,
    what: &'static str,
    par: Par,
) -> Result<Mat<f64>, DenseError> {
    let a = a.as_mat_ref();
    let n = a.nrows();
    if n == 0 {
        return Ok(Mat::zeros(0, 0));
    }
    let s = singular_values(a, par)?;
    let rcond = if s[0] > 0.0 { s[n - 1] / s[0] } else { 0.0 };
    if !(rcond > INVERSE_MIN_RCOND) {
        return Err(DenseError::Singular { what, rcond });
    }
    Ok(inverse(a, par))
}

/// Cholesky factorisation `A = L L'` of a symmetric positive definite matrix (its lower
/// triangle is read).
pub struct Llt {
    l: Mat<f64>,
    par: Par,
}

impl Llt {
    /// Factorises `a`; `NotPositiveDefinite` when a pivot is not positive.
    pub fn new(a: impl AsRealMat, what: &'static str, par: Par) -> Result<Self, DenseError> {
        let a = a.as_mat_ref();
        let n = a.nrows();
        assert_eq!(n, a.ncols(), "Llt::new: not square");
        let mut l = Mat::zeros(n, n);
        l.copy_from_triangular_lower(a);
        let req =
            cholesky::llt::factor::cholesky_in_place_scratch::<f64>(n, par, Default::default());
        cholesky::llt::factor::cholesky_in_place(
            l.as_mut(),
            Default::default(),
            par,
            MemStack::new(&mut MemBuffer::new(req)),
            Default::default(),
        )
        .map_err(|_| DenseError::NotPositiveDefinite { what })?;
        for j in 0..n {
            for i in 0..j {
                l[(i, j)] = 0.0;
            }
        }
        Ok(Self { l, par })
    }

    /// The lower factor L (its strict upper triangle zero).
    pub fn l(&self) -> MatRef<'_, f64> {
        self.l.as_ref()
    }

    /// `A^-1 B`.
    pub fn solve(&self, b: impl AsRealMat) -> Mat<f64> {
        let mut x = b.as_mat_ref().to_owned();
        let req = cholesky::llt::solve::solve_in_place_scratch::<f64>(
            self.l.nrows(),
            x.ncols(),
            self.par,
        );
        cholesky::llt::solve::solve_in_place_with_conj(
            self.l.as_ref(),
            Conj::No,
            x.as_mut(),
            self.par,
            MemStack::new(&mut MemBuffer::new(req)),
        );
        x
    }
}

/// QR factorisation with column pivoting, `A P = Q R`, of a matrix with at least as many rows
/// as columns.
pub struct ColPivQr {
    basis: Mat<f64>,
    coeff: Mat<f64>,
    r: Mat<f64>,
    fwd: Vec<usize>,
    bwd: Vec<usize>,
    par: Par,
}

impl ColPivQr {
    /// Factorises `a`.
    pub fn new(a: impl AsRealMat, par: Par) -> Self {
        let mut packed = a.as_mat_ref().to_owned();
        let (m, n) = packed.shape();
        let size = m.min(n);
        let bs = qr::no_pivoting::factor::recommended_block_size::<f64>(m, n);
        let mut coeff = Mat::zeros(bs, size);
        let (mut fwd, mut bwd) = (vec![0usize; n], vec![0usize; n]);
        let req = qr::col_pivoting::factor::qr_in_place_scratch::<usize, f64>(
            m,
            n,
            bs,
            par,
            Default::default(),
        );
        qr::col_pivoting::factor::qr_in_place(
            packed.as_mut(),
            coeff.as_mut(),
            &mut fwd,
            &mut bwd,
            par,
            MemStack::new(&mut MemBuffer::new(req)),
            Default::default(),
        );
        let (basis, r) = split_lu(packed);
        Self {
            basis,
            coeff,
            r,
            fwd,
            bwd,
            par,
        }
    }

    /// The upper-triangular factor R.
    pub fn r(&self) -> MatRef<'_, f64> {
        self.r.as_ref()
    }

    /// The least-squares solution of `A X = B`.
    pub fn solve_lstsq(&self, b: impl AsRealMat) -> Mat<f64> {
        let mut x = b.as_mat_ref().to_owned();
        let (m, n) = (self.basis.nrows(), self.r.ncols());
        assert!(x.nrows() == m && m >= n, "ColPivQr::solve_lstsq: shapes");
        let req = qr::col_pivoting::solve::solve_lstsq_in_place_scratch::<usize, f64>(
            m,
            n,
            self.coeff.nrows(),
            x.ncols(),
            self.par,
        );
        qr::col_pivoting::solve::solve_lstsq_in_place_with_conj(
            self.basis.as_ref(),
            self.coeff.as_ref(),
            self.r.as_ref(),
            perm(&self.fwd, &self.bwd),
            Conj::No,
            x.as_mut(),
            self.par,
            MemStack::new(&mut MemBuffer::new(req)),
        );
        x.subrows(0, n).to_owned()
    }
}

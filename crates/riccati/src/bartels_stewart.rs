//! Sylvester `A X + X B + C = 0` and Lyapunov `A X + X A' + Q = 0` equations by the
//! Bartels-Stewart algorithm (Bartels & Stewart 1972, "Solution of the matrix equation
//! AX + XB = C", Comm. ACM 15(9), Alg. 432): with real Schur forms `A = U S U'`,
//! `B = V T V'`, solve the quasi-triangular `S Y + Y T = F = -U' C V` block column by block
//! column (Golub, Nash & Van Loan 1979, "A Hessenberg-Schur method for the problem
//! AX + XB = C", IEEE TAC 24(6), sec. 2, for the 1x1/2x2 block back substitution; LAPACK
//! dtrsyl), and return `X = U Y V'`.
//!
//! For Lyapunov, B = A' needs no second Schur form: `T = S'` is lower quasi-triangular and
//! the block columns are processed from the last one.

use faer::linalg::matmul::matmul;
use faer::reborrow::Reborrow;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use plumb_dense::{max_abs, mul3};

use crate::schur::{blocks, real_schur_par};
use crate::small::small_sylvester;
use crate::RiccatiError;

/// The B side of the quasi-triangular equation: T, or S' (Lyapunov).
#[derive(Clone, Copy)]
enum Side<'a> {
    Upper(MatRef<'a, f64>),
    TransposeOf(MatRef<'a, f64>),
}

impl Side<'_> {
    fn n(&self) -> usize {
        match self {
            Side::Upper(t) | Side::TransposeOf(t) => t.nrows(),
        }
    }
    fn get(&self, i: usize, j: usize) -> f64 {
        match self {
            Side::Upper(t) => t[(i, j)],
            Side::TransposeOf(t) => t[(j, i)],
        }
    }
    fn blocks(&self) -> Vec<(usize, usize)> {
        match self {
            Side::Upper(t) | Side::TransposeOf(t) => blocks(*t),
        }
    }
    /// The submatrix rows `r0..r0+nr`, columns `c0..c0+nc` of this side.
    fn sub(&self, r0: usize, c0: usize, nr: usize, nc: usize) -> MatRef<'_, f64> {
        match self {
            Side::Upper(t) => t.submatrix(r0, c0, nr, nc),
            Side::TransposeOf(t) => t.submatrix(c0, r0, nc, nr).transpose(),
        }
    }
}

/// Solves `S Y + Y T = F` in place of F (S upper quasi-triangular n x n, T as `side`).
fn solve_quasi_triangular(
    s: MatRef<f64>,
    side: Side,
    f: &mut Mat<f64>,
    par: Par,
) -> Result<(), RiccatiError> {
    let n = s.nrows();
    let m = side.n();
    let sblocks = blocks(s);
    let mut tblocks = side.blocks();
    let lower = matches!(side, Side::TransposeOf(_));
    if lower {
        tblocks.reverse();
    }
    let tnorm = match side {
        Side::Upper(t) | Side::TransposeOf(t) => max_abs(t),
    };
    let smin = (f64::EPSILON * (max_abs(s) + tnorm)).max(f64::MIN_POSITIVE) * 4.0;
    // plain column-major copies for the scalar loops
    let sv: Vec<f64> = (0..n * n).map(|k| s[(k % n, k / n)]).collect();
    let mut fv: Vec<f64> = (0..n * m).map(|k| f[(k % n, k / n)]).collect();
    for &(l0, nl) in &tblocks {
        let mut tl = [0.0; 4];
        for jj in 0..nl {
            for ii in 0..nl {
                tl[ii + 2 * jj] = side.get(l0 + ii, l0 + jj);
            }
        }
        // back substitution over the block rows of S, from the bottom
        for &(k0, nk) in sblocks.iter().rev() {
            let mut sk = [0.0; 4];
            let mut rhs = [0.0; 4];
            for jj in 0..nk {
                for ii in 0..nk {
                    sk[ii + 2 * jj] = sv[(k0 + ii) + (k0 + jj) * n];
                }
            }
            for jj in 0..nl {
                for ii in 0..nk {
                    rhs[ii + 2 * jj] = fv[(k0 + ii) + (l0 + jj) * n];
                }
            }
            let y = small_sylvester(nk, nl, &sk, &tl, 1.0, &rhs, smin).ok_or_else(|| {
                RiccatiError::Singular {
                    what: "Sylvester/Lyapunov equation: eigenvalues of A and -B (nearly) \
                           coincide, no unique solution"
                        .into(),
                }
            })?;
            for jj in 0..nl {
                for ii in 0..nk {
                    fv[(k0 + ii) + (l0 + jj) * n] = y[ii + 2 * jj];
                }
            }
            // rows above: F[0..k0, l] -= S[0..k0, k] Y_kl
            for jj in 0..nl {
                let fcol = &mut fv[(l0 + jj) * n..(l0 + jj) * n + k0];
                for ii in 0..nk {
                    let yv = y[ii + 2 * jj];
                    if yv != 0.0 {
                        let scol = &sv[(k0 + ii) * n..(k0 + ii) * n + k0];
                        for (fr, sr) in fcol.iter_mut().zip(scol) {
                            *fr -= sr * yv;
                        }
                    }
                }
            }
        }
        // columns not yet solved: F[:, J] -= Y_l T[l, J]
        let (j0, nj) = if lower {
            (0, l0)
        } else {
            (l0 + nl, m - l0 - nl)
        };
        if nj > 0 {
            let fm = MatMut::from_column_major_slice_mut(&mut fv, n, m);
            let yl = fm.rb().submatrix(0, l0, n, nl).to_owned();
            let tlj = side.sub(l0, j0, nl, nj);
            matmul(
                fm.submatrix_mut(0, j0, n, nj),
                Accum::Add,
                yl.as_ref(),
                tlj,
                -1.0,
                par,
            );
        }
    }
    *f = Mat::from_fn(n, m, |i, j| fv[i + j * n]);
    Ok(())
}

/// Solves `S Y + Y T = F` in place of F for upper quasi-triangular S and T.
pub(crate) fn solve_upper(
    s: MatRef<f64>,
    t: MatRef<f64>,
    f: &mut Mat<f64>,
    par: Par,
) -> Result<(), RiccatiError> {
    solve_quasi_triangular(s, Side::Upper(t), f, par)
}

/// Bartels-Stewart Sylvester solve (inputs checked by the caller).
pub(crate) fn sylvester_bs(
    a: MatRef<f64>,
    b: MatRef<f64>,
    c: MatRef<f64>,
    par: Par,
) -> Result<Mat<f64>, RiccatiError> {
    let sa = real_schur_par(a, par)?;
    let sb = real_schur_par(b, par)?;
    // F = -U' C V
    let mut f = -mul3(sa.z.transpose(), c, &sb.z, par);
    solve_quasi_triangular(sa.t.as_ref(), Side::Upper(sb.t.as_ref()), &mut f, par)?;
    Ok(mul3(&sa.z, &f, sb.z.transpose(), par))
}

/// Bartels-Stewart Lyapunov solve `A X + X A' + Q = 0` (inputs checked by the caller).
pub(crate) fn lyap_bs(a: MatRef<f64>, q: MatRef<f64>, par: Par) -> Result<Mat<f64>, RiccatiError> {
    let sa = real_schur_par(a, par)?;
    let mut f = -mul3(sa.z.transpose(), q, &sa.z, par);
    solve_quasi_triangular(sa.t.as_ref(), Side::TransposeOf(sa.t.as_ref()), &mut f, par)?;
    Ok(mul3(&sa.z, &f, sa.z.transpose(), par))
}

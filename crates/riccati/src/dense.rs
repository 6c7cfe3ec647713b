//! Dense kernels of the Riccati solvers: the checked inverse of the sign iterations and the
//! Riccati residual (the general helpers live in plumb-dense).

use faer::{Mat, MatRef, Par};
use plumb_dense::{check_finite, fro, mul, Lu};

use crate::RiccatiError;

/// Up to this order [`inverse_logdet`] runs its own Gauss-Jordan inversion on contiguous
/// storage: faer's blocked and recursive routines spend much of their work on set-up at these
/// sizes (instruction counts on the seed's hinfsyn: benches/results/kernel-choices.md).
const SMALL_LU_MAX_N: usize = 64;

/// An inverse from partial-pivoting LU together with `log |det M|`; `Err(Singular)` when a
/// pivot is zero or below `n * eps` times the largest pivot ([`logdet_of_pivots`]).
pub(crate) fn inverse_logdet(
    m: MatRef<f64>,
    what: &str,
    par: Par,
) -> Result<(Mat<f64>, f64), RiccatiError> {
    let n = m.nrows();
    if n == 0 {
        return Ok((Mat::zeros(0, 0), 0.0));
    }
    let (inv, pivots) = if n <= SMALL_LU_MAX_N {
        small_lu_inverse(m)
    } else {
        let lu = Lu::new(m, par);
        let u = lu.u();
        let pivots: Vec<f64> = (0..n).map(|i| u[(i, i)].abs()).collect();
        (lu.inverse(), pivots)
    };
    let logdet = logdet_of_pivots(&pivots, what, "LU")?;
    check_finite(inv.as_ref(), "inverse").map_err(|_| RiccatiError::Singular {
        what: format!("{what} (non-finite inverse)"),
    })?;
    Ok((inv, logdet))
}

/// The singularity rule of every inverse of the sign iterations: `Err(Singular)` when a pivot
/// modulus is zero or below `n eps` times the largest; otherwise `log |det|`, the sum of the
/// pivots' logarithms. `kind` names the factorisation in the message.
pub(crate) fn logdet_of_pivots(
    pivots: &[f64],
    what: &str,
    kind: &str,
) -> Result<f64, RiccatiError> {
    let n = pivots.len();
    let pmax = pivots.iter().fold(0.0f64, |a, &p| a.max(p));
    let mut logdet = 0.0;
    for &p in pivots {
        if !(p > (n as f64) * f64::EPSILON * pmax) {
            return Err(RiccatiError::Singular {
                what: format!("{what} ({kind} pivot {p:.3e}, largest {pmax:.3e})"),
            });
        }
        logdet += p.ln();
    }
    Ok(logdet)
}

/// `M^-1` by [`gauss_jordan_in_place`] on a contiguous copy, with the pivot moduli.
fn small_lu_inverse(m: MatRef<f64>) -> (Mat<f64>, Vec<f64>) {
    let n = m.nrows();
    // column by column (a flat_map collect here cost more than a fifth of the inverse)
    let mut a: Vec<f64> = Vec::with_capacity(n * n);
    for j in 0..n {
        match m.col(j).try_as_col_major() {
            Some(col) => a.extend_from_slice(col.as_slice()),
            None => a.extend((0..n).map(|i| m[(i, j)])),
        }
    }
    let mut work = GaussJordanWork::new(n);
    if !gauss_jordan_in_place(&mut a, &mut work) {
        return (Mat::from_fn(n, n, |_, _| f64::NAN), work.pivots);
    }
    let mut inv = Mat::<f64>::zeros(n, n);
    for (j, col) in a.chunks_exact(n).enumerate() {
        inv.col_as_slice_mut(j).copy_from_slice(col);
    }
    (inv, work.pivots)
}

/// Workspace of [`gauss_jordan_in_place`] for order n; after a call, `pivots` holds the
/// pivot moduli.
pub(crate) struct GaussJordanWork {
    ipiv: Vec<usize>,
    col: Vec<f64>,
    pub(crate) pivots: Vec<f64>,
}

impl GaussJordanWork {
    pub(crate) fn new(n: usize) -> Self {
        Self {
            ipiv: vec![0; n],
            col: vec![0.0; n],
            pivots: vec![0.0; n],
        }
    }
}

/// Overwrites the n x n column-major `a` with its inverse by Gauss-Jordan elimination with
/// partial (row) pivoting, and `work.pivots` with `|pivot_k|` (the pivots of LU with partial
/// pivoting, so `prod |pivot_k| = |det a|`). Step k turns column k into e_k and updates every
/// column by one contiguous, full-length axpy, so the work is n^2 vectorisable axpys of length
/// n; the row exchanges are undone on the columns at the end (Higham, *Accuracy and Stability
/// of Numerical Algorithms*, 2nd ed., sec. 14.4: the inverse is as accurate as from LU).
/// Returns false at a zero pivot (then `a` is garbage and the pivots not reached are 0). The
/// loops run in the widest instruction set the processor has (pulp's runtime dispatch, as
/// faer's kernels); each entry is computed by the same operations whatever the vector width
/// (no fused multiply-add), so the result does not depend on the machine.
pub(crate) fn gauss_jordan_in_place(a: &mut [f64], work: &mut GaussJordanWork) -> bool {
    struct Op<'a>(&'a mut [f64], &'a mut GaussJordanWork);
    impl pulp::WithSimd for Op<'_> {
        type Output = bool;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> bool {
            gauss_jordan_kernel(self.0, self.1)
        }
    }
    pulp::Arch::new().dispatch(Op(a, work))
}

#[inline(always)]
fn gauss_jordan_kernel(a: &mut [f64], work: &mut GaussJordanWork) -> bool {
    let n = work.col.len();
    debug_assert_eq!(a.len(), n * n);
    let c = &mut work.col;
    for k in 0..n {
        let p = {
            let col = &a[k * n..(k + 1) * n];
            (k..n).fold(k, |b, i| if col[i].abs() > col[b].abs() { i } else { b })
        };
        work.ipiv[k] = p;
        if p != k {
            for colj in a.chunks_exact_mut(n) {
                colj.swap(k, p);
            }
        }
        let piv = a[k * n + k];
        work.pivots[k] = piv.abs();
        if piv == 0.0 {
            // the pivots not reached are no one's: none left from a previous matrix
            work.pivots[k + 1..].fill(0.0);
            return false;
        }
        // c = column k without its pivot; column k becomes e_k, then row k is scaled
        c.copy_from_slice(&a[k * n..(k + 1) * n]);
        c[k] = 0.0;
        a[k * n..(k + 1) * n].fill(0.0);
        a[k * n + k] = 1.0;
        let inv_piv = 1.0 / piv;
        for colj in a.chunks_exact_mut(n) {
            let r = colj[k] * inv_piv;
            // c[k] = 0 leaves entry k to the store after the axpy: a scalar store just before
            // the axpy's vector loads of the same column would stall their store forwarding
            if r != 0.0 {
                for (x, ci) in colj.iter_mut().zip(c.iter()) {
                    *x -= ci * r;
                }
            }
            colj[k] = r;
        }
    }
    // (P M)^-1 = M^-1 P^T: undo the exchanges on the columns, last first
    for k in (0..n).rev() {
        let p = work.ipiv[k];
        if p != k {
            for i in 0..n {
                a.swap(k * n + i, p * n + i);
            }
        }
    }
    true
}

/// `A' X + X A - X G X + Q` (the Riccati residual) and the scale
/// `||Q|| + 2 ||A' X|| + ||X G X||` it is measured against (Frobenius).
pub(crate) fn care_residual(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    x: MatRef<f64>,
    par: Par,
) -> (Mat<f64>, f64) {
    let atx = mul(a.transpose(), x, par);
    let xgx = mul(mul(x, g, par), x, par);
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
    par: Par,
) -> f64 {
    let (r, scale) = care_residual(a, g, q, x, par);
    let nr = fro(r.as_ref());
    if scale == 0.0 {
        nr
    } else {
        nr / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::linalg::solvers::DenseSolveCore;
    use plumb_dense::norm1;

    /// The small LU inverse against faer's (blocked) one and the definition: `||M X - I||`,
    /// `log |det M|`, pivoting (a zero leading entry), and a singular matrix.
    #[test]
    fn small_lu_inverse_matches_faer() {
        for n in [1usize, 2, 5, 20, 33, 64] {
            let m = Mat::from_fn(n, n, |i, j| {
                let v = ((i * 37 + j * 11 + 3) % 17) as f64 - 8.0;
                if n > 1 && i == 0 && j == 0 {
                    0.0 // forces a row exchange at the first step
                } else {
                    v / 5.0 + if i == j { 0.5 } else { 0.0 }
                }
            });
            let (x, logdet) = inverse_logdet(m.as_ref(), "test", Par::Seq).unwrap();
            let lu = m.partial_piv_lu();
            let xf = lu.inverse();
            let u = lu.U();
            let logdet_f: f64 = (0..n).map(|i| u[(i, i)].abs().ln()).sum();
            let mut res = &m * &x;
            for i in 0..n {
                res[(i, i)] -= 1.0;
            }
            let cond = norm1(m.as_ref()) * norm1(x.as_ref());
            assert!(
                norm1(res.as_ref()) <= 1e2 * n as f64 * f64::EPSILON * cond,
                "n {n}"
            );
            let diff = norm1((&x - &xf).as_ref()) / norm1(xf.as_ref());
            assert!(diff <= 1e3 * f64::EPSILON * cond, "n {n}: {diff:e}");
            assert!(
                (logdet - logdet_f).abs() <= 1e-12 * (1.0 + logdet_f.abs()),
                "n {n}"
            );
        }
        let singular = Mat::from_fn(4, 4, |i, j| (i + j) as f64);
        assert!(matches!(
            inverse_logdet(singular.as_ref(), "test", Par::Seq),
            Err(RiccatiError::Singular { .. })
        ));
    }

    /// The dispatched kernel (the widest instruction set the machine has) gives bit for bit
    /// the result of the same kernel compiled for the baseline target: the inverse does not
    /// depend on the processor it runs on.
    #[test]
    fn gauss_jordan_is_the_same_on_every_instruction_set() {
        for n in [3usize, 7, 20, 41, 64] {
            let m: Vec<f64> = (0..n * n)
                .map(|k| {
                    (((k * 7919) % 101) as f64 - 50.0) / 17.0
                        + if k % (n + 1) == 0 { 3.0 } else { 0.0 }
                })
                .collect();
            let (mut wide, mut base) = (m.clone(), m);
            let (mut ww, mut wb) = (GaussJordanWork::new(n), GaussJordanWork::new(n));
            assert!(gauss_jordan_in_place(&mut wide, &mut ww));
            assert!(gauss_jordan_kernel(&mut base, &mut wb));
            assert!(
                wide.iter()
                    .zip(&base)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "n {n}"
            );
            assert_eq!(ww.pivots, wb.pivots);
        }
    }
}

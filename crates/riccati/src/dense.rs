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
/// pivot is zero or below `n * eps` times the largest pivot.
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
    let umax = pivots.iter().fold(0.0f64, |a, &p| a.max(p));
    let mut logdet = 0.0;
    for &p in &pivots {
        if !(p > (n as f64) * f64::EPSILON * umax) {
            return Err(RiccatiError::Singular {
                what: format!("{what} (LU pivot {p:.3e}, largest {umax:.3e})"),
            });
        }
        logdet += p.ln();
    }
    check_finite(inv.as_ref(), "inverse").map_err(|_| RiccatiError::Singular {
        what: format!("{what} (non-finite inverse)"),
    })?;
    Ok((inv, logdet))
}

/// `M^-1` by Gauss-Jordan elimination with partial (row) pivoting, in place, with `|pivot_k|`
/// (the pivots of LU with partial pivoting, so `prod |pivot_k| = |det M|`). Step k turns
/// column k into e_k and updates every column by one contiguous, full-length axpy, so the work
/// is n^2 vectorisable axpys of length n; the row exchanges are undone on the columns at the
/// end (Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., sec. 14.4). A zero
/// pivot leaves a zero in the pivots, which the caller reports.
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
    let mut ipiv = vec![0usize; n];
    let mut pivots = vec![0.0; n];
    let mut c = vec![0.0; n];
    for k in 0..n {
        let p = {
            let col = &a[k * n..(k + 1) * n];
            (k..n).fold(k, |b, i| if col[i].abs() > col[b].abs() { i } else { b })
        };
        ipiv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(j * n + k, j * n + p);
            }
        }
        let piv = a[k * n + k];
        pivots[k] = piv.abs();
        if piv == 0.0 {
            return (Mat::from_fn(n, n, |_, _| f64::NAN), pivots);
        }
        // c = column k without its pivot; column k becomes e_k, then row k is scaled
        c.copy_from_slice(&a[k * n..(k + 1) * n]);
        c[k] = 0.0;
        a[k * n..(k + 1) * n].fill(0.0);
        a[k * n + k] = 1.0;
        let inv_piv = 1.0 / piv;
        for colj in a.chunks_exact_mut(n) {
            let r = colj[k] * inv_piv;
            colj[k] = r;
            if r != 0.0 {
                for (x, ci) in colj.iter_mut().zip(&c) {
                    *x -= ci * r;
                }
            }
        }
    }
    // (P M)^-1 = M^-1 P^T: undo the exchanges on the columns, last first
    for k in (0..n).rev() {
        let p = ipiv[k];
        if p != k {
            for i in 0..n {
                a.swap(k * n + i, p * n + i);
            }
        }
    }
    let mut inv = Mat::<f64>::zeros(n, n);
    for (j, col) in a.chunks_exact(n).enumerate() {
        for (i, &x) in col.iter().enumerate() {
            inv[(i, j)] = x;
        }
    }
    (inv, pivots)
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
}

//! Matrix products with an explicit parallelism.

use faer::linalg::matmul::matmul;
use faer::{c64, Accum, Mat, MatRef, Par};

use crate::AsRealMat;

/// `A B`, computed by faer's `matmul` with `par` (exactly what `&a * &b` computes with faer's
/// global parallelism set to `par`).
pub fn mul(a: impl AsRealMat, b: impl AsRealMat, par: Par) -> Mat<f64> {
    let (a, b) = (a.as_mat_ref(), b.as_mat_ref());
    assert_eq!(a.ncols(), b.nrows(), "mul: inner dimensions differ");
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, 1.0, par);
    c
}

/// `A B` for a sparse A (a frame's stiffness, Rayleigh damping): only A's nonzero entries
/// are visited, column by column (`nnz(A) ncols(B)` multiply-adds); faer's dense `matmul`
/// with `par` when more than a quarter of A is nonzero. The sums run in another order than
/// `matmul`'s, so the two agree to rounding, not bitwise.
///
/// ```
/// use faer::mat;
/// use plumb_dense::{mul, mul_sparse, Par};
///
/// let a = mat![[2.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 3.0, 0.0, 0.0]];
/// let b = mat![[1.0, 2.0], [3.0, 4.0], [5.0, 6.0], [7.0, 8.0]];
/// assert_eq!(mul_sparse(&a, &b, Par::Seq), mul(&a, &b, Par::Seq));
/// ```
pub fn mul_sparse(a: impl AsRealMat, b: impl AsRealMat, par: Par) -> Mat<f64> {
    let (a, b) = (a.as_mat_ref(), b.as_mat_ref());
    assert_eq!(a.ncols(), b.nrows(), "mul_sparse: inner dimensions differ");
    let (m, k) = a.shape();
    // the nonzeros of A by column
    let (mut rows, mut vals) = (Vec::new(), Vec::new());
    let mut start = Vec::with_capacity(k + 1);
    for j in 0..k {
        start.push(rows.len());
        let col = a.col(j);
        for i in 0..m {
            let v = col[i];
            if v != 0.0 {
                rows.push(i);
                vals.push(v);
            }
        }
        if 4 * rows.len() > m * k {
            return mul(a, b, par);
        }
    }
    start.push(rows.len());
    let mut c = Mat::zeros(m, b.ncols());
    let mut bj = vec![0.0; k];
    for col in 0..b.ncols() {
        for (dst, src) in bj.iter_mut().zip(b.col(col).iter()) {
            *dst = *src;
        }
        let dst = c
            .col_mut(col)
            .try_as_col_major_mut()
            .expect("a new Mat is column-major");
        let dst = dst.as_slice_mut();
        for (j, &x) in bj.iter().enumerate() {
            if x == 0.0 {
                continue;
            }
            let span = start[j]..start[j + 1];
            for (&i, &v) in rows[span.clone()].iter().zip(&vals[span]) {
                dst[i] += v * x;
            }
        }
    }
    c
}

/// `(A B) C`.
pub fn mul3(a: impl AsRealMat, b: impl AsRealMat, c: impl AsRealMat, par: Par) -> Mat<f64> {
    mul(mul(a, b, par), c, par)
}

/// `A B` of complex matrices.
pub fn mul_complex(a: MatRef<'_, c64>, b: MatRef<'_, c64>, par: Par) -> Mat<c64> {
    assert_eq!(a.ncols(), b.nrows(), "mul_complex: inner dimensions differ");
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, c64::new(1.0, 0.0), par);
    c
}

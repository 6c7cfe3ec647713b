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

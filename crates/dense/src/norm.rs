//! Matrix norms.

use crate::AsRealMat;

/// Frobenius norm.
pub fn fro(m: impl AsRealMat) -> f64 {
    m.as_mat_ref().norm_l2()
}

/// 1-norm: the largest absolute column sum (0 for an empty matrix).
pub fn norm1(m: impl AsRealMat) -> f64 {
    let m = m.as_mat_ref();
    let mut best = 0.0f64;
    for j in 0..m.ncols() {
        let mut s = 0.0;
        for i in 0..m.nrows() {
            s += m[(i, j)].abs();
        }
        best = best.max(s);
    }
    best
}

/// Infinity norm: the largest absolute row sum (0 for an empty matrix).
pub fn norm_inf(m: impl AsRealMat) -> f64 {
    norm1(m.as_mat_ref().transpose())
}

/// The largest absolute entry (0 for an empty matrix).
pub fn max_abs(m: impl AsRealMat) -> f64 {
    let m = m.as_mat_ref();
    let mut best = 0.0f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            best = best.max(m[(i, j)].abs());
        }
    }
    best
}

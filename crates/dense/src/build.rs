//! Identity and block matrices.

use faer::{Mat, MatRef};

use crate::AsRealMat;

/// The identity of order n.
pub fn eye(n: usize) -> Mat<f64> {
    Mat::identity(n, n)
}

/// Block matrix from a grid of blocks; `None` entries are zero blocks. Row heights and
/// column widths are given explicitly so that empty or zero blocks need no shape.
pub fn blocks(rows: &[usize], cols: &[usize], grid: &[&[Option<MatRef<'_, f64>>]]) -> Mat<f64> {
    let nr: usize = rows.iter().sum();
    let nc: usize = cols.iter().sum();
    let mut out = Mat::<f64>::zeros(nr, nc);
    let mut r0 = 0;
    for (bi, &h) in rows.iter().enumerate() {
        let mut c0 = 0;
        for (bj, &w) in cols.iter().enumerate() {
            if let Some(blk) = grid[bi][bj] {
                assert_eq!((blk.nrows(), blk.ncols()), (h, w), "block ({bi}, {bj})");
                out.as_mut().submatrix_mut(r0, c0, h, w).copy_from(blk);
            }
            c0 += w;
        }
        r0 += h;
    }
    out
}

/// `[A B]`; a block with fewer rows than the other is padded with zeros.
pub fn hcat(a: impl AsRealMat, b: impl AsRealMat) -> Mat<f64> {
    let (a, b) = (a.as_mat_ref(), b.as_mat_ref());
    let (m, na) = (a.nrows().max(b.nrows()), a.ncols());
    Mat::from_fn(m, na + b.ncols(), |i, j| {
        if j < na {
            if i < a.nrows() {
                a[(i, j)]
            } else {
                0.0
            }
        } else if i < b.nrows() {
            b[(i, j - na)]
        } else {
            0.0
        }
    })
}

/// `[A; B]`; a block with fewer columns than the other is padded with zeros.
pub fn vcat(a: impl AsRealMat, b: impl AsRealMat) -> Mat<f64> {
    hcat(a.as_mat_ref().transpose(), b.as_mat_ref().transpose())
        .transpose()
        .to_owned()
}

/// `A'` as an owned matrix.
pub fn transposed(a: impl AsRealMat) -> Mat<f64> {
    a.as_mat_ref().transpose().to_owned()
}

/// The `nr x nc` block of `a` at `(r0, c0)`, owned.
pub fn submatrix(a: impl AsRealMat, r0: usize, nr: usize, c0: usize, nc: usize) -> Mat<f64> {
    a.as_mat_ref().submatrix(r0, c0, nr, nc).to_owned()
}

/// Rows `r0 .. r0 + nr` of `a`, owned.
pub fn rows(a: impl AsRealMat, r0: usize, nr: usize) -> Mat<f64> {
    let a = a.as_mat_ref();
    submatrix(a, r0, nr, 0, a.ncols())
}

/// Columns `c0 .. c0 + nc` of `a`, owned.
pub fn cols(a: impl AsRealMat, c0: usize, nc: usize) -> Mat<f64> {
    let a = a.as_mat_ref();
    submatrix(a, 0, a.nrows(), c0, nc)
}

/// `s A`.
pub fn scaled(s: f64, a: impl AsRealMat) -> Mat<f64> {
    let a = a.as_mat_ref();
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| s * a[(i, j)])
}

//! The inverse of a symmetric indefinite matrix from its Bunch-Kaufman factorisation
//! `P M P' = L B L'` (L unit lower triangular, B block diagonal with 1x1 and 2x2 blocks;
//! Bunch & Kaufman 1977, "Some stable methods for calculating inertia and solving symmetric
//! linear systems", Math. Comp. 31; Golub & Van Loan, "Matrix Computations", 4th ed.,
//! sec. 4.4.4), with `log |det M|` from the blocks of B. Used by the structured sign iteration
//! of the Hamiltonian, whose iterate `J Z` is symmetric.
//!
//! `M^-1 = P' L^-T B^-1 L^-1 P`: the factorisation (N^3/3 flops, faer's blocked LBL'), the
//! unit triangular inverse `K = L^-1` (N^3/3) and the product `K' (B^-1 K)` of which only one
//! triangle is formed (N^3/3): about half the flops of an inverse from LU (2 N^3), all of them
//! in faer's blocked kernels, the same as LAPACK dsytrf + dsytri. Up to order
//! [`GAUSS_JORDAN_MAX_N`] the full matrix is inverted by Gauss-Jordan elimination instead and
//! its symmetric part kept: more flops, far fewer instructions at these orders.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::lblt::factor as bk;
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::{Accum, Mat, MatRef, Par};

use crate::dense::{gauss_jordan_in_place, logdet_of_pivots, GaussJordanWork};
use crate::RiccatiError;

/// Up to this order the inverse is formed by Gauss-Jordan elimination in one contiguous
/// buffer instead of the factorisation: twice the flops of the symmetric path, all of them in
/// full-length column axpys, where the factorisation's pivot search, block handling and short
/// triangular loops cost far more than their flops; above it the symmetric path is faster
/// (measurements: benches/results/kernel-choices.md).
const GAUSS_JORDAN_MAX_N: usize = 64;

/// Workspace of [`SymInverse::invert`], reused across the steps of an iteration (the orders
/// of a sign iteration do not change).
pub(crate) struct SymInverse {
    n: usize,
    /// Whether this order takes the Gauss-Jordan path (`n <= GAUSS_JORDAN_MAX_N`).
    gauss_jordan: bool,
    /// The factor L in its strict lower triangle, B's diagonal on the diagonal.
    lb: Mat<f64>,
    /// `K = L^-1` in its strict lower triangle (unit diagonal implied).
    k: Mat<f64>,
    /// `C = B^-1 K`.
    c: Mat<f64>,
    /// Lower triangle of `L^-T B^-1 L^-1`.
    m: Mat<f64>,
    subdiag: Vec<f64>,
    /// Moduli of B's pivots (of its 1x1 blocks and the eigenvalues of its 2x2 blocks).
    pivots: Vec<f64>,
    /// B^-1 by blocks: (first row, e00, e01, e11, size 1 or 2).
    blocks: Vec<(usize, f64, f64, f64, usize)>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    /// Gauss-Jordan path: the matrix and then its inverse, column-major, and its workspace.
    gj: Vec<f64>,
    gj_work: GaussJordanWork,
    buf: MemBuffer,
    par: Par,
}

impl SymInverse {
    pub(crate) fn new(n: usize, par: Par) -> Self {
        let gauss_jordan = n <= GAUSS_JORDAN_MAX_N;
        let req = if gauss_jordan {
            faer::dyn_stack::StackReq::EMPTY
        } else {
            bk::cholesky_in_place_scratch::<usize, f64>(n, par, Default::default())
        };
        // each path allocates only its own workspace
        let (gj_n, bk_n) = if gauss_jordan { (n, 0) } else { (0, n) };
        Self {
            n,
            gauss_jordan,
            lb: Mat::zeros(bk_n, bk_n),
            k: Mat::zeros(bk_n, bk_n),
            c: Mat::zeros(bk_n, bk_n),
            m: Mat::zeros(bk_n, bk_n),
            subdiag: vec![0.0; bk_n],
            pivots: Vec::with_capacity(bk_n),
            blocks: Vec::with_capacity(bk_n),
            perm: vec![0; n],
            perm_inv: (0..n).collect(),
            gj: vec![0.0; gj_n * gj_n],
            gj_work: GaussJordanWork::new(gj_n),
            buf: MemBuffer::new(req),
            par,
        }
    }

    /// Factors the symmetric `a` (only its lower triangle is read) and forms the inverse;
    /// returns `log |det a|`. `Err(Singular)` when a pivot of B (an eigenvalue of a 1x1 or 2x2
    /// block) is zero or below `n eps` times the largest in modulus. The inverse is then read
    /// by [`SymInverse::get`].
    pub(crate) fn invert(&mut self, a: MatRef<f64>, what: &str) -> Result<f64, RiccatiError> {
        let n = self.n;
        debug_assert!(a.nrows() == n && a.ncols() == n);
        if n == 0 {
            return Ok(0.0);
        }
        if self.gauss_jordan {
            return self.invert_gauss_jordan(a, what);
        }
        for j in 0..n {
            let dst = &mut self.lb.col_as_slice_mut(j)[j..];
            match a.col(j).try_as_col_major() {
                Some(src) => dst.copy_from_slice(&src.as_slice()[j..]),
                None => dst.iter_mut().zip(j..n).for_each(|(d, i)| *d = a[(i, j)]),
            }
        }
        let mut sub = faer::ColMut::from_slice_mut(&mut self.subdiag);
        sub.fill(0.0);
        bk::cholesky_in_place(
            self.lb.as_mut(),
            sub.as_diagonal_mut(),
            &mut self.perm,
            &mut self.perm_inv,
            self.par,
            MemStack::new(&mut self.buf),
            Default::default(),
        );
        // pivots: |d| of a 1x1 block, the eigenvalue moduli of a 2x2 block
        self.pivots.clear();
        let mut i = 0;
        while i < n {
            let d0 = self.lb[(i, i)];
            if i + 1 < n && self.subdiag[i] != 0.0 {
                let (d1, s) = (self.lb[(i + 1, i + 1)], self.subdiag[i]);
                let mean = 0.5 * (d0 + d1);
                let rad = (0.5 * (d0 - d1)).hypot(s);
                self.pivots.extend([(mean + rad).abs(), (mean - rad).abs()]);
                i += 2;
            } else {
                self.pivots.push(d0.abs());
                i += 1;
            }
        }
        let logdet = logdet_of_pivots(&self.pivots, what, "LBL'")?;
        // K = L^-1 (the unit lower triangle of lb; its diagonal holds B, not read)
        faer::linalg::triangular_inverse::invert_unit_lower_triangular(
            self.k.as_mut(),
            self.lb.as_ref(),
            self.par,
        );
        // K as a full column-major matrix: unit diagonal, zero above it (never written there)
        for j in 0..n {
            self.k[(j, j)] = 1.0;
        }
        // B^-1 as 1x1 entries and 2x2 blocks: blocks[i] = (e00, e01, e11, size)
        self.blocks.clear();
        let mut i = 0;
        while i < n {
            let d0 = self.lb[(i, i)];
            if i + 1 < n && self.subdiag[i] != 0.0 {
                let (d1, s) = (self.lb[(i + 1, i + 1)], self.subdiag[i]);
                let det = d0 * d1 - s * s;
                self.blocks.push((i, d1 / det, -s / det, d0 / det, 2));
                i += 2;
            } else {
                self.blocks.push((i, 1.0 / d0, 0.0, 0.0, 1));
                i += 1;
            }
        }
        // C = B^-1 K, column by column; column j of K is zero above row j, so the blocks
        // from the one holding row j on
        for j in 0..n {
            let kc = self.k.col_as_slice(j);
            let cc = self.c.col_as_slice_mut(j);
            let first = self.blocks.partition_point(|b| b.0 + b.4 <= j);
            cc[..self.blocks.get(first).map_or(n, |b| b.0)].fill(0.0);
            for &(i, e00, e01, e11, size) in &self.blocks[first..] {
                if size == 2 {
                    let (x0, x1) = (kc[i], kc[i + 1]);
                    cc[i] = e00 * x0 + e01 * x1;
                    cc[i + 1] = e01 * x0 + e11 * x1;
                } else {
                    cc[i] = e00 * kc[i];
                }
            }
        }
        matmul(
            self.m.as_mut(),
            BlockStructure::TriangularLower,
            Accum::Replace,
            self.k.as_ref().transpose(),
            BlockStructure::UnitTriangularUpper,
            self.c.as_ref(),
            BlockStructure::Rectangular,
            1.0,
            self.par,
        );
        // mirror the lower triangle: row j of the upper part is column j of the lower
        for j in 0..n {
            for i in j + 1..n {
                let v = self.m.col_as_slice(j)[i];
                self.m.col_as_slice_mut(i)[j] = v;
            }
        }
        Ok(logdet)
    }

    /// The small-order path of [`SymInverse::invert`]: the full matrix (mirrored from its
    /// lower triangle) inverted in place by [`gauss_jordan_in_place`], then replaced by its
    /// symmetric part (the permutation is the identity).
    fn invert_gauss_jordan(&mut self, a: MatRef<f64>, what: &str) -> Result<f64, RiccatiError> {
        let n = self.n;
        for j in 0..n {
            let col = a.col(j);
            let dst = &mut self.gj[n * j..n * (j + 1)];
            match col.try_as_col_major() {
                Some(src) => dst[j..].copy_from_slice(&src.as_slice()[j..]),
                None => dst[j..]
                    .iter_mut()
                    .zip(j..n)
                    .for_each(|(d, i)| *d = a[(i, j)]),
            }
        }
        mirror_lower(&mut self.gj, n, |lower, _| lower);
        let finished = gauss_jordan_in_place(&mut self.gj, &mut self.gj_work);
        let logdet = logdet_of_pivots(&self.gj_work.pivots, what, "Gauss-Jordan")?;
        debug_assert!(
            finished,
            "a zero pivot is below the singularity rule's bound"
        );
        mirror_lower(&mut self.gj, n, |lower, upper| 0.5 * (lower + upper));
        Ok(logdet)
    }

    /// The inverse formed by the last [`SymInverse::invert`] is `P' S P` with the symmetric
    /// `S` returned here: entry (i, j) of the inverse is `S[(p[i], p[j])]`, p the slice
    /// returned with it.
    pub(crate) fn factors(&self) -> (MatRef<'_, f64>, &[usize]) {
        if self.gauss_jordan {
            let gj = MatRef::from_column_major_slice(&self.gj, self.n, self.n);
            (gj, &self.perm_inv)
        } else {
            (self.m.as_ref(), &self.perm_inv)
        }
    }

    /// Entry (i, j) of the inverse formed by the last [`SymInverse::invert`].
    #[cfg(test)]
    pub(crate) fn get(&self, i: usize, j: usize) -> f64 {
        let (s, p) = self.factors();
        s[(p[i], p[j])]
    }
}

/// Sets both triangles of the column-major n x n `a` to `f(lower, upper)` of each mirrored
/// pair (the diagonal is left alone).
fn mirror_lower(a: &mut [f64], n: usize, f: impl Fn(f64, f64) -> f64) {
    for j in 0..n {
        for i in j + 1..n {
            let v = f(a[i + n * j], a[j + n * i]);
            a[i + n * j] = v;
            a[j + n * i] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plumb_dense::norm1;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn full_inverse(inv: &SymInverse) -> Mat<f64> {
        Mat::from_fn(inv.n, inv.n, |i, j| inv.get(i, j))
    }

    /// Symmetric indefinite test matrices: random, the saddle-point form `[[0, A], [A', 0]]`
    /// (zero diagonal, so every pivot is a 2x2 block or needs an exchange) and `J H` of a
    /// random Hamiltonian.
    fn cases(n: usize, seed: u64) -> Vec<(&'static str, Mat<f64>)> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut r = move || rng.random_range(-1.0..1.0);
        let s = Mat::from_fn(n, n, |_, _| r());
        let sym = Mat::from_fn(n, n, |i, j| s[(i, j)] + s[(j, i)]);
        let h = n / 2;
        let a = Mat::from_fn(h, n - h, |_, _| r());
        let saddle = Mat::from_fn(n, n, |i, j| match (i < h, j < h) {
            (true, false) => a[(i, j - h)],
            (false, true) => a[(j, i - h)],
            _ => 0.0,
        });
        let mut out = vec![("random", sym)];
        if n.is_multiple_of(2) {
            out.push(("saddle", saddle));
            let g = Mat::from_fn(h, h, |_, _| r());
            let q = Mat::from_fn(h, h, |_, _| r());
            let aa = Mat::from_fn(h, h, |_, _| r());
            // J H = [[-Q, -A'], [-A, G]] with G = g + g', Q = q + q'
            let jh = Mat::from_fn(n, n, |i, j| match (i < h, j < h) {
                (true, true) => -(q[(i, j)] + q[(j, i)]),
                (true, false) => -aa[(j - h, i)],
                (false, true) => -aa[(i - h, j)],
                (false, false) => g[(i - h, j - h)] + g[(j - h, i - h)],
            });
            out.push(("JH", jh));
        }
        out
    }

    /// Against the definition (`||M X - I||_1` at rounding level times the condition number)
    /// and nalgebra's LU (inverse and `log |det|`), from the scalar path to faer's blocked one.
    #[test]
    fn inverse_matches_nalgebra() {
        for (seed, n) in [1usize, 2, 3, 7, 16, 40, 64, 65, 130, 200]
            .into_iter()
            .enumerate()
        {
            for (name, m) in cases(n, seed as u64) {
                let mut inv = SymInverse::new(n, Par::Seq);
                let logdet = inv.invert(m.as_ref(), "test").unwrap();
                let x = full_inverse(&inv);
                let mut res = &m * &x;
                for i in 0..n {
                    res[(i, i)] -= 1.0;
                }
                let cond = norm1(m.as_ref()) * norm1(x.as_ref());
                let tol = 1e2 * n as f64 * f64::EPSILON * cond;
                assert!(
                    norm1(res.as_ref()) <= tol,
                    "{name} n {n}: ||MX - I|| too large"
                );
                let na = nalgebra::DMatrix::from_fn(n, n, |i, j| m[(i, j)]);
                let ni = na.clone().try_inverse().expect("nalgebra inverse");
                let diff = (0..n)
                    .flat_map(|i| (0..n).map(move |j| (i, j)))
                    .map(|(i, j)| (x[(i, j)] - ni[(i, j)]).abs())
                    .fold(0.0, f64::max);
                let scale = ni.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                assert!(
                    diff <= tol * scale,
                    "{name} n {n}: differs from nalgebra by {diff:e}"
                );
                let ld = na.determinant().abs().ln();
                assert!(
                    (logdet - ld).abs() <= 1e-9 * (1.0 + ld.abs()),
                    "{name} n {n}: log|det| {logdet} vs {ld}"
                );
                // symmetric by construction
                assert!((0..n).all(|i| (0..n).all(|j| x[(i, j)] == x[(j, i)])));
            }
        }
    }

    /// The workspace is reused: a second matrix of the same order gives its own inverse.
    #[test]
    fn workspace_reuse() {
        let n = 12;
        let cs = cases(n, 9);
        let mut inv = SymInverse::new(n, Par::Seq);
        for (_, m) in &cs {
            inv.invert(m.as_ref(), "test").unwrap();
            let mut res = m * full_inverse(&inv);
            for i in 0..n {
                res[(i, i)] -= 1.0;
            }
            assert!(norm1(res.as_ref()) < 1e-10);
        }
    }

    #[test]
    fn singular_is_an_error() {
        let n = 6;
        let v: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let w: Vec<f64> = (0..n).map(|i| (i * i) as f64 * 0.1 - 1.0).collect();
        // rank 2 and indefinite: v v' - w w'
        let m = Mat::from_fn(n, n, |i, j| v[i] * v[j] - w[i] * w[j]);
        let mut inv = SymInverse::new(n, Par::Seq);
        assert!(matches!(
            inv.invert(m.as_ref(), "test"),
            Err(RiccatiError::Singular { .. })
        ));
        let z = Mat::<f64>::zeros(n, n);
        assert!(inv.invert(z.as_ref(), "test").is_err());
    }
}

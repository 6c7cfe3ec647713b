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
//! in faer's blocked kernels, the same as LAPACK dsytrf + dsytri.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::lblt::factor as bk;
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::{Accum, Mat, MatRef, Par};

use crate::RiccatiError;

/// Up to this order the triangular inverse and product run as plain column loops: faer's
/// recursive kernels spend most of their instructions on set-up at these sizes (callgrind, the
/// CARE at n = 10: three quarters of the inverse's instructions).
const SMALL_MAX_N: usize = 64;

/// Workspace of [`SymInverse::invert`], reused across the steps of an iteration (the orders
/// of a sign iteration do not change).
pub(crate) struct SymInverse {
    n: usize,
    /// The factor L in its strict lower triangle, B's diagonal on the diagonal.
    lb: Mat<f64>,
    /// `K = L^-1` in its strict lower triangle (unit diagonal implied).
    k: Mat<f64>,
    /// `C = B^-1 K`.
    c: Mat<f64>,
    /// Lower triangle of `L^-T B^-1 L^-1`.
    m: Mat<f64>,
    subdiag: Vec<f64>,
    /// B^-1 by blocks: (first row, e00, e01, e11, size 1 or 2).
    blocks: Vec<(usize, f64, f64, f64, usize)>,
    perm: Vec<usize>,
    perm_inv: Vec<usize>,
    buf: MemBuffer,
    par: Par,
}

impl SymInverse {
    pub(crate) fn new(n: usize, par: Par) -> Self {
        let req = bk::cholesky_in_place_scratch::<usize, f64>(n, par, Default::default());
        Self {
            n,
            lb: Mat::zeros(n, n),
            k: Mat::zeros(n, n),
            c: Mat::zeros(n, n),
            m: Mat::zeros(n, n),
            subdiag: vec![0.0; n],
            blocks: Vec::with_capacity(n),
            perm: vec![0; n],
            perm_inv: vec![0; n],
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
        let mut logdet = 0.0;
        let mut pmax = 0.0f64;
        let mut pmin = f64::INFINITY;
        let mut i = 0;
        while i < n {
            let d0 = self.lb[(i, i)];
            if i + 1 < n && self.subdiag[i] != 0.0 {
                let (d1, s) = (self.lb[(i + 1, i + 1)], self.subdiag[i]);
                let mean = 0.5 * (d0 + d1);
                let rad = (0.5 * (d0 - d1)).hypot(s);
                let (l0, l1) = ((mean + rad).abs(), (mean - rad).abs());
                pmax = pmax.max(l0.max(l1));
                pmin = pmin.min(l0.min(l1));
                logdet += l0.ln() + l1.ln();
                i += 2;
            } else {
                pmax = pmax.max(d0.abs());
                pmin = pmin.min(d0.abs());
                logdet += d0.abs().ln();
                i += 1;
            }
        }
        if !(pmin > (n as f64) * f64::EPSILON * pmax) {
            return Err(RiccatiError::Singular {
                what: format!("{what} (LBL' pivot {pmin:.3e}, largest {pmax:.3e})"),
            });
        }
        // K = L^-1 (the unit lower triangle of lb; its diagonal holds B, not read)
        if n <= SMALL_MAX_N {
            small_unit_lower_inverse(self.lb.as_ref(), &mut self.k);
        } else {
            faer::linalg::triangular_inverse::invert_unit_lower_triangular(
                self.k.as_mut(),
                self.lb.as_ref(),
                self.par,
            );
        }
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
        if n <= SMALL_MAX_N {
            small_lower_of_kt_c(&self.k, &self.c, &mut self.m);
        } else {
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
        }
        // mirror the lower triangle: row j of the upper part is column j of the lower
        for j in 0..n {
            for i in j + 1..n {
                let v = self.m.col_as_slice(j)[i];
                self.m.col_as_slice_mut(i)[j] = v;
            }
        }
        Ok(logdet)
    }

    /// The inverse formed by the last [`SymInverse::invert`] is `P' S P` with the symmetric
    /// `S` returned here: entry (i, j) of the inverse is `S[(p[i], p[j])]`, p the slice
    /// returned with it.
    pub(crate) fn factors(&self) -> (MatRef<'_, f64>, &[usize]) {
        (self.m.as_ref(), &self.perm_inv)
    }

    /// Entry (i, j) of the inverse formed by the last [`SymInverse::invert`].
    #[cfg(test)]
    pub(crate) fn get(&self, i: usize, j: usize) -> f64 {
        self.m[(self.perm_inv[i], self.perm_inv[j])]
    }
}

/// `K = L^-1` for the unit lower triangular L held in the strict lower triangle of `l`, by
/// columns: column j of K is `L^-1 e_j`, forward substitution as contiguous axpys with the
/// columns of L (Golub & Van Loan, Alg. 3.1.3, column form). The diagonal of K is not written.
fn small_unit_lower_inverse(l: MatRef<f64>, k: &mut Mat<f64>) {
    let n = l.nrows();
    for j in 0..n {
        let x = &mut k.col_as_slice_mut(j)[j..];
        x.fill(0.0);
        x[0] = 1.0;
        for p in 0..n - j {
            let xp = x[p];
            if xp != 0.0 {
                let lcol = &l
                    .col(j + p)
                    .try_as_col_major()
                    .expect("contiguous")
                    .as_slice()[j + p + 1..];
                for (xi, li) in x[p + 1..].iter_mut().zip(lcol) {
                    *xi -= li * xp;
                }
            }
        }
    }
}

/// The lower triangle of `K' C` (K unit lower triangular, its diagonal implied): entry (i, j),
/// i >= j, is the contiguous dot product of `K[i.., i]` and `C[i.., j]`.
fn small_lower_of_kt_c(k: &Mat<f64>, c: &Mat<f64>, m: &mut Mat<f64>) {
    let n = k.nrows();
    for j in 0..n {
        let ccol = c.col_as_slice(j);
        for i in j..n {
            let kcol = &k.col_as_slice(i)[i + 1..];
            let dot = dot(kcol, &ccol[i + 1..]);
            m[(i, j)] = ccol[i] + dot;
        }
    }
}

/// A dot product in four independent sums (vectorisable; the order of a single sum is not).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, ra) = a.split_at(a.len() / 4 * 4);
    let (cb, rb) = b.split_at(ca.len());
    for (x, y) in ca.chunks_exact(4).zip(cb.chunks_exact(4)) {
        for l in 0..4 {
            acc[l] += x[l] * y[l];
        }
    }
    let tail: f64 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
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
        for (seed, n) in [1usize, 2, 3, 7, 16, 40, 65, 130, 200]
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

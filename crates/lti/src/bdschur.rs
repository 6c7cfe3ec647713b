//! Block diagonalisation by well-conditioned similarity, `A = V D V^-1` with D block
//! diagonal (MATLAB's `bdschur`, SLICOT MB03RD): C. Bavely & G. W. Stewart, "An algorithm for
//! computing reducing subspaces by block diagonalization", SIAM J. Numer. Anal. 16(2), 1979;
//! Golub & Van Loan, *Matrix Computations*, 4th ed., sec. 7.6.3.
//!
//! 1. Balance A by a diagonal similarity (powers of two, exact) and take its real Schur form
//!    `T = Z' A Z` (plumb-riccati).
//! 2. From the top, the leading block `T11` (a 1x1 or 2x2 block at first) is decoupled from
//!    the trailing part by `Y = [I P; 0 I]`, `T11 P - P T22 = -T12` (plumb-riccati's
//!    quasi-triangular Sylvester solve), which zeroes `T12`. The step is accepted only when
//!    `max |P_ij| <= pmax`: then `Y` has condition at most about `(1 + pmax sqrt(k l))^2`.
//!    Otherwise the block of `T22` whose eigenvalues are nearest to those of `T11` ("closest
//!    neighbour") is moved next to it by orthogonal swaps and the two are merged, and the
//!    step is tried again. Clusters of close eigenvalues so end up in one diagonal block.
//! 3. `V` is the product of the balancing, Z, the swaps and the `Y`s; `V^-1` is computed by
//!    an LU factorisation with full pivoting, and the condition number and both residuals
//!    are measured on the result rather than bounded a priori (a product of well-conditioned
//!    factors need not be well conditioned).

use faer::linalg::matmul::matmul;
use faer::{c64, Accum, Mat, MatRef, Par};

use crate::balance::balance_matrix;
use crate::LtiError;
use plumb_dense::{check_finite, check_square, inverse, norm1, Parallelism};

/// Options of [`bdschur_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct BdschurOptions {
    /// Largest entry accepted in a decoupling solution P (Bavely and Stewart's bound).
    /// Default 100, so that each elementary transformation has condition number of order
    /// 1e4 at most.
    pub pmax: f64,
    /// Largest diagonal block: when merging would exceed it, the whole trailing part is kept
    /// as one block (the result is still a valid block-diagonal form). Default unlimited.
    pub max_block: usize,
    /// Balance A by a diagonal similarity first (default true).
    pub balance: bool,
    /// Parallelism of the Schur form, the decoupling products and the inverse (default
    /// [`Parallelism::Auto`]: sequential at every order at present). The result does not
    /// depend on it beyond rounding.
    pub parallelism: Parallelism,
}

impl BdschurOptions {
    /// Sets [`parallelism`](Self::parallelism).
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
}

impl Default for BdschurOptions {
    fn default() -> Self {
        Self {
            pmax: 100.0,
            max_block: usize::MAX,
            balance: true,
            parallelism: Parallelism::Auto,
        }
    }
}

/// The result of [`bdschur`]: `A = v d v_inv`.
#[derive(Debug, Clone)]
pub struct BlockDiagonal {
    /// Block diagonal; each diagonal block is upper quasi-triangular (a real Schur form, 2x2
    /// blocks in standard form for complex pairs).
    pub d: Mat<f64>,
    /// The transformation.
    pub v: Mat<f64>,
    /// Its computed inverse.
    pub v_inv: Mat<f64>,
    /// The diagonal blocks of `d` as `(start, size)`.
    pub blocks: Vec<(usize, usize)>,
    /// `||v||_1 ||v_inv||_1`.
    pub cond: f64,
    /// `||A v - v d||_1 / (||A||_1 ||v||_1)`.
    pub residual: f64,
    /// `||I - v_inv v||_1`.
    pub inverse_residual: f64,
}

impl BlockDiagonal {
    /// The largest diagonal block.
    pub fn largest_block(&self) -> usize {
        self.blocks.iter().map(|b| b.1).max().unwrap_or(0)
    }
}

fn numerical(what: &'static str) -> impl Fn(plumb_riccati::RiccatiError) -> LtiError {
    move |e| LtiError::Numerical {
        what,
        detail: e.to_string(),
    }
}

fn mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    plumb_dense::mul(a, b, par)
}

/// Size of the diagonal block of the quasi-triangular `t` starting at row `i`.
fn block_size(t: &Mat<f64>, i: usize) -> usize {
    if i + 1 < t.nrows() && t[(i + 1, i)] != 0.0 {
        2
    } else {
        1
    }
}

/// Eigenvalues of the diagonal blocks of `t` in rows `i0..i1`.
fn eigenvalues(t: &Mat<f64>, i0: usize, i1: usize) -> Vec<c64> {
    let mut out = Vec::new();
    let mut i = i0;
    while i < i1 {
        if block_size(t, i) == 1 {
            out.push(c64::new(t[(i, i)], 0.0));
            i += 1;
        } else {
            let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
            let mean = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            if disc >= 0.0 {
                out.push(c64::new(mean + disc.sqrt(), 0.0));
                out.push(c64::new(mean - disc.sqrt(), 0.0));
            } else {
                out.push(c64::new(mean, (-disc).sqrt()));
                out.push(c64::new(mean, -(-disc).sqrt()));
            }
            i += 2;
        }
    }
    out
}

/// Tries to decouple rows/columns `i0..i1` of the quasi-triangular `t` from `i1..n`:
/// returns P with `T11 P - P T22 = -T12` if it exists and `max |P| <= pmax`.
fn decoupling(
    t: &Mat<f64>,
    i0: usize,
    i1: usize,
    pmax: f64,
    parallelism: Parallelism,
) -> Option<Mat<f64>> {
    let n = t.nrows();
    let (k, l) = (i1 - i0, n - i1);
    let t11 = t.as_ref().submatrix(i0, i0, k, k);
    let neg_t22 = Mat::from_fn(l, l, |i, j| -t[(i1 + i, i1 + j)]);
    let neg_t12 = Mat::from_fn(k, l, |i, j| -t[(i0 + i, i1 + j)]);
    let p = plumb_riccati::sylvester_quasi_triangular(
        t11,
        neg_t22.as_ref(),
        neg_t12.as_ref(),
        parallelism,
    )
    .ok()?;
    let big = (0..l).any(|j| (0..k).any(|i| p[(i, j)].is_nan() || p[(i, j)].abs() > pmax));
    (!big).then_some(p)
}

/// [`bdschur_with`] with the default [`BdschurOptions`].
pub fn bdschur(a: MatRef<'_, f64>) -> Result<BlockDiagonal, LtiError> {
    bdschur_with(a, &BdschurOptions::default())
}

/// Block diagonalisation `A = V D V^-1` by the Bavely-Stewart algorithm (see the module
/// documentation). Errors on a non-square or non-finite A, or if the Schur form fails.
pub fn bdschur_with(a: MatRef<'_, f64>, opts: &BdschurOptions) -> Result<BlockDiagonal, LtiError> {
    let n = check_square(a, "bdschur: A")?;
    check_finite(a, "bdschur: A")?;
    if opts.pmax.is_nan() || opts.pmax < 1.0 {
        return Err(LtiError::InvalidArgument {
            what: "bdschur: pmax",
            value: opts.pmax,
            expected: "a bound >= 1",
        });
    }
    let mut ab = a.to_owned();
    let scale = if opts.balance {
        balance_matrix(&mut ab)
    } else {
        vec![1.0; n]
    };
    let schur = plumb_riccati::schur::real_schur_with(ab.as_ref(), opts.parallelism)
        .map_err(numerical("bdschur: real Schur form"))?;
    let (mut t, mut v) = (schur.t, schur.z);
    let max_block = opts.max_block.max(1);
    let par = opts.parallelism.par(n);
    let mut blocks = Vec::new();
    let mut i0 = 0;
    while i0 < n {
        let mut i1 = i0 + block_size(&t, i0);
        loop {
            if i1 == n {
                break;
            }
            if let Some(p) = decoupling(&t, i0, i1, opts.pmax, opts.parallelism) {
                // V[:, i1..] += V[:, i0..i1] P; T12 = 0.
                let (k, l) = (i1 - i0, n - i1);
                let vc = v.as_ref().submatrix(0, i0, n, k).to_owned();
                matmul(
                    v.as_mut().submatrix_mut(0, i1, n, l),
                    Accum::Add,
                    vc.as_ref(),
                    p.as_ref(),
                    1.0,
                    par,
                );
                for j in i1..n {
                    for i in i0..i1 {
                        t[(i, j)] = 0.0;
                    }
                }
                break;
            }
            // Merge the nearest block of T22 (closest neighbour), unless too large.
            let inside = eigenvalues(&t, i0, i1);
            let mut best = (f64::INFINITY, i1);
            let mut j = i1;
            while j < n {
                let size = block_size(&t, j);
                let d = eigenvalues(&t, j, j + size)
                    .iter()
                    .flat_map(|e| inside.iter().map(move |f| (e - f).norm()))
                    .fold(f64::INFINITY, f64::min);
                if d < best.0 {
                    best = (d, j);
                }
                j += size;
            }
            let size = block_size(&t, best.1);
            if i1 - i0 + size > max_block
                || plumb_riccati::schur::move_block(&mut t, &mut v, best.1, i1).is_err()
            {
                i1 = n;
                break;
            }
            i1 += block_size(&t, i1);
        }
        blocks.push((i0, i1 - i0));
        i0 = i1;
    }
    // Undo the balancing: A = S Ab S^-1, so V = S V_b.
    for i in 0..n {
        for j in 0..n {
            v[(i, j)] *= scale[i];
        }
    }
    let v_inv = inverse(&v, par);
    let mut d = Mat::zeros(n, n);
    for &(s, k) in &blocks {
        for j in s..s + k {
            for i in s..s + k {
                d[(i, j)] = t[(i, j)];
            }
        }
    }
    let av = mul(a, v.as_ref(), par);
    let vd = mul(v.as_ref(), d.as_ref(), par);
    let residual =
        norm1((&av - &vd).as_ref()) / (norm1(a) * norm1(v.as_ref())).max(f64::MIN_POSITIVE);
    let mut f = mul(v_inv.as_ref(), v.as_ref(), par);
    for i in 0..n {
        f[(i, i)] -= 1.0;
    }
    let cond = norm1(v.as_ref()) * norm1(v_inv.as_ref());
    Ok(BlockDiagonal {
        d,
        inverse_residual: norm1(f.as_ref()),
        cond: if cond.is_finite() {
            cond
        } else {
            f64::INFINITY
        },
        residual,
        v,
        v_inv,
        blocks,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn check(a: &Mat<f64>, bd: &BlockDiagonal) {
        let n = a.nrows();
        assert!(bd.residual < 1e-13, "residual {}", bd.residual);
        assert!(
            bd.inverse_residual < 1e-11 * bd.cond.max(1.0),
            "{}",
            bd.inverse_residual
        );
        // d really is block diagonal with the reported blocks
        let owner: Vec<usize> = bd
            .blocks
            .iter()
            .enumerate()
            .flat_map(|(b, &(_, k))| std::iter::repeat_n(b, k))
            .collect();
        assert_eq!(owner.len(), n);
        for i in 0..n {
            for j in 0..n {
                if owner[i] != owner[j] {
                    assert_eq!(bd.d[(i, j)], 0.0);
                }
            }
        }
    }

    #[test]
    fn the_parallelism_does_not_change_the_result() {
        // a faer product or Hessenberg step may round differently on rayon; the blocks
        // found and the form must not change beyond that rounding
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 40;
        let a = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
        let seq = bdschur_with(
            a.as_ref(),
            &BdschurOptions::default().with_parallelism(Parallelism::Sequential),
        )
        .unwrap();
        for par in [Parallelism::Auto, Parallelism::Rayon { threads: 2 }] {
            let other =
                bdschur_with(a.as_ref(), &BdschurOptions::default().with_parallelism(par)).unwrap();
            check(&a, &other);
            assert_eq!(other.blocks, seq.blocks, "{par:?}");
            let scale = norm1(seq.d.as_ref());
            let diff = norm1((&other.d - &seq.d).as_ref());
            // rounding of O(n) products of O(1) entries: 1e-12 of the norm is ~100x observed
            assert!(diff <= 1e-12 * scale, "{par:?}: {diff:e}");
        }
    }

    #[test]
    fn random_matrices_split_into_small_blocks() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for n in [1, 2, 5, 20, 60] {
            let a = Mat::from_fn(n, n, |_, _| rng.random_range(-1.0..1.0));
            let bd = bdschur(a.as_ref()).unwrap();
            check(&a, &bd);
            assert!(bd.largest_block() <= 2, "n = {n}: {:?}", bd.blocks);
            assert!(bd.cond < 1e6, "n = {n}: cond {}", bd.cond);
            // eigenvalues of d's blocks match nalgebra's of A
            let na = nalgebra::DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
            let mut ours: Vec<(f64, f64)> = eigenvalues(&bd.d, 0, n)
                .iter()
                .map(|e| (e.re, e.im))
                .collect();
            let mut theirs: Vec<(f64, f64)> = na
                .complex_eigenvalues()
                .iter()
                .map(|e| (e.re, e.im))
                .collect();
            let key = |x: &(f64, f64), y: &(f64, f64)| (x.0, x.1).partial_cmp(&(y.0, y.1)).unwrap();
            ours.sort_by(key);
            theirs.sort_by(key);
            for (x, y) in ours.iter().zip(&theirs) {
                assert!((x.0 - y.0).abs() + (x.1 - y.1).abs() < 1e-10, "{x:?} {y:?}");
            }
        }
    }

    #[test]
    fn a_jordan_block_stays_one_cluster() {
        // J = 0.5 I + N (one defective eigenvalue) next to a well-separated 2x2 rotation.
        let n = 6;
        let mut a = Mat::<f64>::zeros(n, n);
        for i in 0..4 {
            a[(i, i)] = 0.5;
            if i + 1 < 4 {
                a[(i, i + 1)] = 1.0;
            }
        }
        a[(4, 4)] = -2.0;
        a[(5, 5)] = -2.0;
        a[(4, 5)] = 3.0;
        a[(5, 4)] = -3.0;
        // hide the structure behind an orthogonal similarity
        let q = Mat::from_fn(n, n, |i, j| ((i * n + j) as f64 * 0.7).sin())
            .qr()
            .compute_Q();
        let a = q.transpose() * &a * &q;
        let bd = bdschur(a.as_ref()).unwrap();
        check(&a, &bd);
        let mut sizes: Vec<usize> = bd.blocks.iter().map(|b| b.1).collect();
        sizes.sort();
        assert_eq!(sizes, vec![2, 4], "{:?}", bd.blocks);
    }

    #[test]
    fn max_block_keeps_the_rest_together() {
        let mut a = Mat::<f64>::zeros(5, 5);
        for i in 0..5 {
            a[(i, i)] = 1.0;
            if i + 1 < 5 {
                a[(i, i + 1)] = 1.0;
            }
        }
        let opts = BdschurOptions {
            max_block: 2,
            ..BdschurOptions::default()
        };
        let bd = bdschur_with(a.as_ref(), &opts).unwrap();
        check(&a, &bd);
        assert_eq!(bd.blocks, vec![(0, 5)]);
    }

    #[test]
    fn bad_input_is_a_typed_error() {
        let a = Mat::from_fn(2, 3, |_, _| 1.0);
        assert!(matches!(
            bdschur(a.as_ref()),
            Err(LtiError::Dense(plumb_dense::DenseError::Dimension { .. }))
        ));
        let mut a = Mat::<f64>::identity(2, 2);
        a[(1, 0)] = f64::NAN;
        assert!(matches!(
            bdschur(a.as_ref()),
            Err(LtiError::Dense(plumb_dense::DenseError::NonFinite {
                row: 1,
                col: 0,
                ..
            }))
        ));
    }
}

//! Eigenvalues of a real Hamiltonian matrix by a structure-preserving method: the symplectic
//! URV decomposition and the periodic Schur form of Benner, Mehrmann and Xu.
//!
//! P. Benner, V. Mehrmann, H. Xu, "A numerically stable, structure preserving method for
//! computing the eigenvalues of real Hamiltonian or symplectic pencils", Numer. Math.
//! 78:329-358, 1998 (the implementations read: SLICOT's MB03XD, MB04TS and MB03XP/MB03YD/MB03YA,
//! from HAPACK's DHAESU, DGESUV and DLAPQR, by Kressner and Benner).
//!
//! For `H = [A G; Q -A']` (G, Q symmetric, order 2n) there are orthogonal symplectic U, V
//! (`U = [U1 U2; -U2 U1]`, `U'U = I`) with
//!
//! ```text
//!   U' H V = R = [ R11  R12 ]     R11 upper triangular, R22 upper Hessenberg
//!                [  0   R22']
//! ```
//!
//! (the URV decomposition, built here by the reflectors `diag(W, W)` and the rotations in the
//! planes `(i, n+i)`, which are the orthogonal symplectic elementary transformations). As H is
//! Hamiltonian, `H' = J H J` with `J = [0 I; -I 0]`, and U, V commute with J, so
//! `V' H U = J R' J` and
//!
//! ```text
//!   U' H^2 U = R (J R' J) = [ -R11 R22   * ]
//!                           [    0       * ]
//! ```
//!
//! The eigenvalues of H are therefore `+-sqrt(-mu)` over the eigenvalues `mu` of the product
//! `R11 R22` (or of `R22 R11`), which the periodic QR algorithm computes on the two factors
//! without forming the product (Bojanczyk, Golub and Van Dooren 1992; the implicit double-shift
//! sweep and the deflations of MB03YD / MB03YA). Backward stable in the factors: the computed
//! `mu` are exact for `(R11 + E1)(R22 + E2)` with `||Ei|| ~ eps ||H||`, so no accuracy is lost
//! to squaring (unlike Van Loan's square-reduced method), and the structure is kept exactly:
//!
//! - every eigenvalue comes with its partner `-lambda`;
//! - a real `mu > 0` (a 1x1 block of the periodic Schur form, or a 2x2 block with real
//!   eigenvalues) gives the pair `+-j sqrt(mu)` with real part exactly 0: a simple imaginary
//!   pair stays on the axis under rounding, and leaves it only by meeting another one (two
//!   crossings of a level merging). A crossing is never moved off the axis by the unstructured
//!   rounding of the QR algorithm on H itself (which perturbs it by `eps ||H||` in any direction).
//!
//! Before the reduction H is balanced by the symplectic diagonal similarity `diag(D, D^-1)`
//! (powers of two, Benner 2000) and a scalar `diag(I, s I)`, both exact and Hamiltonian-preserving,
//! and scaled by a power of two to unit largest entry (as MB03XD), so that the squares of the
//! periodic form cannot overflow.
//!
//! Cost: the URV decomposition `80/3 n^3` flops (unblocked: Householder and rotation updates
//! on columns), the periodic QR about twice a double-shift QR of order n, against about
//! `80 n^3` for the QR algorithm on H of order 2n. Sequential (no faer kernel inside):
//! `benches/results/hamiltonian.md` has the times against the QR path.

use faer::{c64, MatRef};
use plumb_dense::{
    check_finite, check_shape, check_square, check_symmetric, DenseError, Parallelism,
};

use crate::balance::symplectic_balance;
use crate::schur::Sq as Square;
use crate::small::{givens, householder, standardise_2x2};
use crate::RiccatiError;

/// The eigenvalues of a Hamiltonian matrix of order 2n, as n representatives of the pairs
/// `(lambda, -lambda)`.
#[derive(Debug, Clone, PartialEq)]
pub struct HamiltonianEigenvalues {
    /// One eigenvalue of each pair `(lambda, -lambda)`: `Re lambda > 0`, or `Re lambda = 0`
    /// (exactly) and `Im lambda >= 0`. Complex quadruples give two entries, `lambda` and
    /// `conj(lambda)`. The spectrum is these and their negatives.
    pub half: Vec<c64>,
    /// `||H||_1` of the balanced, scaled-back matrix whose eigenvalues these are (the scale
    /// of the backward error `~ eps ||H||`).
    pub norm: f64,
}

impl HamiltonianEigenvalues {
    /// All 2n eigenvalues: each of [`half`](Self::half), then its negative.
    pub fn all(&self) -> Vec<c64> {
        let mut out = self.half.clone();
        out.extend(self.half.iter().map(|l| -*l));
        out
    }

    /// The frequencies `w >= 0` of the imaginary pairs `+-j w` (real part exactly zero),
    /// sorted; a zero eigenvalue pair gives `w = 0`.
    pub fn imaginary(&self) -> Vec<f64> {
        let mut w: Vec<f64> = self
            .half
            .iter()
            .filter(|l| l.re == 0.0)
            .map(|l| l.im)
            .collect();
        w.sort_by(f64::total_cmp);
        w
    }
}

/// The eigenvalues of the Hamiltonian `H = [A G; Q -A']` (A, G, Q of order n, G and Q
/// symmetric up to rounding: their symmetric parts are used) by the structure-preserving
/// method of the module docs. Errors on bad shapes, non-finite entries, G or Q far from
/// symmetric (relative asymmetry above 1e-10), or a periodic QR that does not converge.
///
/// ```
/// use faer::mat;
/// use plumb_riccati::hamiltonian;
///
/// // H = [0 1; -4 0] = [A G; Q -A'] with A = 0, G = 1, Q = -4: eigenvalues +-2j, exactly
/// // on the axis
/// let (a, g, q) = (mat![[0.0]], mat![[1.0]], mat![[-4.0]]);
/// let e = hamiltonian::eigvals(a.as_ref(), g.as_ref(), q.as_ref())?;
/// assert_eq!(e.half[0].re, 0.0);
/// assert!((e.half[0].im - 2.0).abs() < 1e-15);
/// assert_eq!(e.imaginary().len(), 1);
/// # Ok::<(), plumb_riccati::RiccatiError>(())
/// ```
pub fn eigvals(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
) -> Result<HamiltonianEigenvalues, RiccatiError> {
    eigvals_with(a, g, q, Parallelism::Auto)
}

/// [`eigvals`] with a chosen parallelism. The kernels are sequential at every order (the
/// unblocked URV and periodic QR): the argument is accepted for the uniformity of plumb's
/// options and changes nothing.
pub fn eigvals_with(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    parallelism: Parallelism,
) -> Result<HamiltonianEigenvalues, RiccatiError> {
    let _ = parallelism;
    let n = check_square(a, "A")?;
    check_shape(g, "G", n, n)?;
    check_shape(q, "Q", n, n)?;
    check_finite(a, "A")?;
    check_finite(g, "G")?;
    check_finite(q, "Q")?;
    check_symmetric(g, "G", 1e-10)?;
    check_symmetric(q, "Q", 1e-10)?;
    if n == 0 {
        return Ok(HamiltonianEigenvalues {
            half: Vec::new(),
            norm: 0.0,
        });
    }
    // symplectic balancing: T = diag(D, D^-1) diag(I, s I); T^-1 H T has blocks
    // D^-1 A D, s D^-1 G D^-1, D Q D / s (the CARE's balancing, written for [A -G; -Q -A'],
    // sees only magnitudes)
    let (d, s) = symplectic_balance(a, g, q);
    let nn = 2 * n;
    let mut h = vec![0.0f64; nn * nn];
    let mut big = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            let aij = a[(i, j)] * d[j] / d[i];
            let gij = 0.5 * (g[(i, j)] + g[(j, i)]) * s / (d[i] * d[j]);
            let qij = 0.5 * (q[(i, j)] + q[(j, i)]) * d[i] * d[j] / s;
            h[i + j * nn] = aij;
            h[i + (n + j) * nn] = gij;
            h[n + i + j * nn] = qij;
            h[n + j + (n + i) * nn] = -aij;
            big = big.max(aij.abs()).max(gij.abs()).max(qij.abs());
        }
    }
    if !big.is_finite() {
        let at = h.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(DenseError::NonFinite {
            what: "balanced Hamiltonian",
            row: at % nn,
            col: at / nn,
        }
        .into());
    }
    // unit largest entry, by a power of two (exact)
    let scale = if big > 0.0 {
        2f64.powi(big.log2().round() as i32)
    } else {
        1.0
    };
    let mut norm1 = 0.0f64;
    for j in 0..nn {
        let col = &mut h[j * nn..(j + 1) * nn];
        let mut sum = 0.0;
        for x in col.iter_mut() {
            sum += x.abs();
            *x /= scale;
        }
        norm1 = norm1.max(sum);
    }
    urv(&mut h, n);
    let (mut r11, mut r22) = urv_factors(&h, n);
    drop(h);
    // eigenvalues mu of R22 R11 (= those of R11 R22); lambda^2 = -mu
    let mu = periodic_qr(&mut r22, &mut r11)?;
    let mut half = Vec::with_capacity(n);
    for m in mu {
        match m {
            Mu::Real { a, b } => {
                // mu = a b, lambda = +-sqrt(-a b): the square root of each factor, no overflow
                let root = a.abs().sqrt() * b.abs().sqrt() * scale;
                let mu_positive = (a > 0.0) == (b > 0.0) && a != 0.0 && b != 0.0;
                if mu_positive {
                    half.push(c64::new(0.0, root));
                } else {
                    half.push(c64::new(root, 0.0));
                }
            }
            Mu::Complex { re, im } => {
                // lambda = sqrt(-mu), the principal root (Re > 0 since Im mu != 0); the
                // conjugate mu, next in the list, gives conj(lambda)
                let l = c64::new(-re, -im).sqrt() * scale;
                half.push(c64::new(l.re.abs(), l.im));
            }
        }
    }
    Ok(HamiltonianEigenvalues { half, norm: norm1 })
}

/// `x'y` with eight partial sums in a fixed order (so that it vectorises, and gives the same
/// bits at every vector width).
#[inline(always)]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0f64; 8];
    let (xc, yc) = (x.chunks_exact(8), y.chunks_exact(8));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for k in 0..8 {
            acc[k] += a[k] * b[k];
        }
    }
    let mut tail = 0.0;
    for (a, b) in xr.iter().zip(yr) {
        tail += a * b;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `x <- (I - tau v v') x` for a vector `x` (`v[0] = 1`).
#[inline(always)]
fn reflect(x: &mut [f64], v: &[f64], tau: f64) {
    if tau == 0.0 {
        return;
    }
    let s = dot(x, v);
    let f = tau * s;
    for (a, b) in x.iter_mut().zip(v) {
        *a -= f * b;
    }
}

/// A reflector `I - tau v v'` (`v[0] = 1`).
struct Reflector<'a> {
    v: &'a [f64],
    tau: f64,
}

/// Rows per block of the right-hand updates: a block's part of the two column blocks (64 rows
/// by 2 (n - i) columns, 820 kB at n = 800) stays in a 1 MB L2 cache through the step.
const ROW_BLOCK: usize = 64;

/// Applies the right-hand transformations of one URV step to the rows `rows` of `h` (leading
/// dimension `ld`): on the column blocks `lo = lo0..lo0 + len` and `hi = hi0..hi0 + len`, the
/// reflector `hv` on both, the rotation `[c s; -s c]` of columns `lo0`, `hi0`
/// (`x <- c x - s y`, `y <- s x + c y`), then the reflector `fv` on both. The rows are taken
/// in blocks of `ROW_BLOCK`, each block's part of the two column blocks staying in cache through
/// all three transformations (one pass over memory instead of five); `w` is workspace.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn right_step(
    h: &mut [f64],
    ld: usize,
    rows: std::ops::Range<usize>,
    lo0: usize,
    hi0: usize,
    len: usize,
    hv: &Reflector,
    rot: (f64, f64),
    fv: &Reflector,
    w: &mut [f64],
) {
    let mut r0 = rows.start;
    while r0 < rows.end {
        let r1 = (r0 + ROW_BLOCK).min(rows.end);
        let nb = r1 - r0;
        let w = &mut w[..nb];
        for c0 in [lo0, hi0] {
            block_reflect_cols(h, ld, r0, nb, c0, len, hv, w);
        }
        let (c, s) = rot;
        {
            let (a, b) = h.split_at_mut(hi0 * ld);
            let x = &mut a[lo0 * ld + r0..lo0 * ld + r1];
            let y = &mut b[r0..r1];
            for (xi, yi) in x.iter_mut().zip(y.iter_mut()) {
                let (p, q) = (*xi, *yi);
                *xi = c * p - s * q;
                *yi = s * p + c * q;
            }
        }
        for c0 in [hi0, lo0] {
            block_reflect_cols(h, ld, r0, nb, c0, len, fv, w);
        }
        r0 = r1;
    }
}

/// `M <- M (I - tau v v')` on the rows `r0..r0 + nb`, columns `c0..c0 + len` (`nb` at most
/// `ROW_BLOCK`; a full block takes the fixed-length path, which the compiler unrolls).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn block_reflect_cols(
    h: &mut [f64],
    ld: usize,
    r0: usize,
    nb: usize,
    c0: usize,
    len: usize,
    refl: &Reflector,
    w: &mut [f64],
) {
    if refl.tau == 0.0 {
        return;
    }
    let v = &refl.v[..len];
    let cols = &mut h[c0 * ld..(c0 + len) * ld];
    if nb == ROW_BLOCK {
        let mut acc = [0.0f64; ROW_BLOCK];
        for (col, &vk) in cols.chunks_exact(ld).zip(v) {
            let x: &[f64; ROW_BLOCK] = col[r0..r0 + ROW_BLOCK].try_into().unwrap();
            for r in 0..ROW_BLOCK {
                acc[r] += vk * x[r];
            }
        }
        for (col, &vk) in cols.chunks_exact_mut(ld).zip(v) {
            let f = refl.tau * vk;
            let x: &mut [f64; ROW_BLOCK] = (&mut col[r0..r0 + ROW_BLOCK]).try_into().unwrap();
            for r in 0..ROW_BLOCK {
                x[r] -= f * acc[r];
            }
        }
        return;
    }
    let w = &mut w[..nb];
    w.fill(0.0);
    for (col, &vk) in cols.chunks_exact(ld).zip(v) {
        for (wi, x) in w.iter_mut().zip(&col[r0..r0 + nb]) {
            *wi += vk * x;
        }
    }
    for (col, &vk) in cols.chunks_exact_mut(ld).zip(v) {
        let f = refl.tau * vk;
        for (x, wi) in col[r0..r0 + nb].iter_mut().zip(w.iter()) {
            *x -= f * wi;
        }
    }
}

/// The symplectic URV decomposition in place (the module docs): `h` is the 2n x 2n matrix
/// `[A G; Q B]`, column-major; on return its top-left block is R11 (upper triangular), its
/// bottom-left block zero and its bottom-right block `R22'` (lower Hessenberg). Step i
/// annihilates column i below the diagonal from the left (`diag(HU, HU)` on the Q block's
/// column, the rotation in the plane `(i, n+i)`, `diag(FU, FU)` on the A block's column) and
/// row `n+i` from the right (`diag(HV, HV)` on the Q block's row, the rotation in the plane
/// `(i+1, n+i+1)`, `diag(FV, FV)` on the B block's row), each applied only where it meets
/// nonzero entries. The three left transformations are all determined by column i and the
/// three right ones by row n+i, so each side is found first on its column (row) and then
/// applied to the rest of the matrix in one pass: column by column on the left, in blocks of
/// rows on the right. The loops run in the widest instruction set the processor has (pulp's
/// runtime dispatch, as faer's kernels), every entry by the same operations at any width.
fn urv(h: &mut [f64], n: usize) {
    struct Op<'a>(&'a mut [f64], usize);
    impl pulp::WithSimd for Op<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) {
            urv_kernel(self.0, self.1)
        }
    }
    pulp::Arch::new().dispatch(Op(h, n))
}

#[inline(always)]
fn urv_kernel(h: &mut [f64], n: usize) {
    let ld = 2 * n;
    let mut vh = vec![0.0f64; n];
    let mut vf = vec![0.0f64; n];
    let mut w = vec![0.0f64; ld];
    let mut row = vec![0.0f64; ld];
    for i in 0..n {
        let len = n - i;
        // --- left: the three transformations from column i
        let col = &mut h[i * ld..(i + 1) * ld];
        vh[0] = 1.0;
        let tau_h = if len > 1 {
            vh[1..len].copy_from_slice(&col[n + i + 1..2 * n]);
            let (beta, tau) = householder(col[n + i], &mut vh[1..len]);
            col[n + i] = beta;
            col[n + i + 1..2 * n].fill(0.0);
            reflect(&mut col[i..n], &vh[..len], tau);
            tau
        } else {
            0.0
        };
        let (cu, su) = givens(col[i], col[n + i]);
        col[i] = cu * col[i] + su * col[n + i];
        col[n + i] = 0.0;
        vf[0] = 1.0;
        let tau_f = if len > 1 {
            vf[1..len].copy_from_slice(&col[i + 1..n]);
            let (beta, tau) = householder(col[i], &mut vf[1..len]);
            col[i] = beta;
            col[i + 1..n].fill(0.0);
            tau
        } else {
            0.0
        };
        for j in i + 1..ld {
            let col = &mut h[j * ld..(j + 1) * ld];
            let (upper, lower) = col.split_at_mut(n);
            let (top, bot) = (&mut upper[i..n], &mut lower[i..n]);
            reflect(bot, &vh[..len], tau_h);
            reflect(top, &vh[..len], tau_h);
            let (x, y) = (top[0], bot[0]);
            top[0] = cu * x + su * y;
            bot[0] = cu * y - su * x;
            reflect(top, &vf[..len], tau_f);
            reflect(bot, &vf[..len], tau_f);
        }
        if i + 1 >= n {
            continue;
        }
        // --- right: the three transformations from row n+i (its Q part is zero in columns
        // 0..=i), found on a copy of the row
        let r = n + i;
        let len = n - i - 1;
        for k in 0..len {
            row[k] = h[r + (i + 1 + k) * ld];
            row[n + k] = h[r + (n + i + 1 + k) * ld];
        }
        vh[0] = 1.0;
        let (beta, tau_hv) = if len > 1 {
            vh[1..len].copy_from_slice(&row[1..len]);
            householder(row[0], &mut vh[1..len])
        } else {
            (row[0], 0.0)
        };
        row[0] = beta;
        row[1..len].fill(0.0);
        reflect(&mut row[n..n + len], &vh[..len], tau_hv);
        let (qv, bv) = (row[0], row[n]);
        let (cv, sv) = givens(bv, qv);
        row[0] = 0.0;
        row[n] = cv * bv + sv * qv;
        vf[0] = 1.0;
        let (beta, tau_fv) = if len > 1 {
            vf[1..len].copy_from_slice(&row[n + 1..n + len]);
            householder(row[n], &mut vf[1..len])
        } else {
            (row[n], 0.0)
        };
        row[n] = beta;
        row[n + 1..n + len].fill(0.0);
        for k in 0..len {
            h[r + (i + 1 + k) * ld] = row[k];
            h[r + (n + i + 1 + k) * ld] = row[n + k];
        }
        let hv = Reflector {
            v: &vh[..len],
            tau: tau_hv,
        };
        let fv = Reflector {
            v: &vf[..len],
            tau: tau_fv,
        };
        // rows n..n+i are zero in these columns, row n+i is done
        for rows in [0..n, r + 1..ld] {
            right_step(
                h,
                ld,
                rows,
                i + 1,
                n + i + 1,
                len,
                &hv,
                (cv, sv),
                &fv,
                &mut w,
            );
        }
    }
}

/// An eigenvalue of the product A B from the periodic Schur form: a real one as the two
/// diagonal factors (`mu = a b`, kept apart so that its square root needs no product), or one
/// of a complex pair (`re +- j im`, both returned).
#[derive(Debug, Clone, Copy)]
enum Mu {
    Real { a: f64, b: f64 },
    Complex { re: f64, im: f64 },
}

/// The URV factors of the 2n x 2n column-major `h` after [`urv`]: R11 (upper triangular, top
/// left) and R22 = (bottom right)' (upper Hessenberg).
fn urv_factors(h: &[f64], n: usize) -> (Square, Square) {
    let nn = 2 * n;
    let mut r11 = Square::zeros(n);
    let mut r22 = Square::zeros(n);
    for j in 0..n {
        for i in 0..=j {
            r11[(i, j)] = h[i + j * nn];
        }
        for i in 0..(j + 2).min(n) {
            // R22(i, j) = bottom-right(j, i)
            r22[(i, j)] = h[n + j + (n + i) * nn];
        }
    }
    (r11, r22)
}

/// The eigenvalues of the product `A B` of an upper Hessenberg A and an upper triangular B
/// (both overwritten) by the implicit double-shift periodic QR algorithm, eigenvalues only:
/// each sweep chases a bulge through both factors, `A <- V' A W`, `B <- W' B V`, so that
/// `A B <- V' (A B) V`. Deflation on a negligible subdiagonal entry of A, or on a negligible
/// diagonal entry of B (a zero eigenvalue), which zero-shifted QR and RQ sweeps move out
/// (MB03YA). The shifts are the eigenvalues of the trailing 2x2 block of the product.
/// A complex pair yields one `Mu::Complex` per eigenvalue (conjugates, adjacent). Runs under
/// pulp's runtime dispatch, as the URV.
fn periodic_qr(a: &mut Square, b: &mut Square) -> Result<Vec<Mu>, RiccatiError> {
    struct Op<'a>(&'a mut Square, &'a mut Square);
    impl pulp::WithSimd for Op<'_> {
        type Output = Result<Vec<Mu>, RiccatiError>;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
            periodic_qr_kernel(self.0, self.1)
        }
    }
    pulp::Arch::new().dispatch(Op(a, b))
}

#[inline(always)]
fn periodic_qr_kernel(a: &mut Square, b: &mut Square) -> Result<Vec<Mu>, RiccatiError> {
    let n = a.n;
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let mut out: Vec<Option<Mu>> = vec![None; n];
    let mut budget = 30 * n.max(10);
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut i = n - 1; // active block l..=i
    loop {
        let mut l = 0usize;
        let mut its = 0usize;
        loop {
            // a negligible subdiagonal entry of A
            let mut k = i;
            while k > l {
                let mut tst = a[(k - 1, k - 1)].abs() + a[(k, k)].abs();
                if tst == 0.0 {
                    tst = block_norm(a, l, i);
                }
                if a[(k, k - 1)].abs() <= (ulp * tst).max(smlnum) {
                    break;
                }
                k -= 1;
            }
            // a negligible diagonal entry of B in the trailing block k..=i
            if i > k {
                let mut kk = i + 1;
                for c in (k..=i).rev() {
                    let mut tst = if c == i {
                        b[(c - 1, c)].abs()
                    } else if c == k {
                        b[(c, c + 1)].abs()
                    } else {
                        b[(c - 1, c)].abs() + b[(c, c + 1)].abs()
                    };
                    if tst == 0.0 {
                        tst = block_norm(b, k, i);
                    }
                    if b[(c, c)].abs() <= (ulp * tst).max(smlnum) {
                        kk = c;
                        break;
                    }
                }
                if kk <= i {
                    b[(kk, kk)] = 0.0;
                    chase_zero(a, b, k, i, kk);
                    k = kk + 1;
                }
            }
            l = k;
            if l > 0 && l <= i {
                a[(l, l - 1)] = 0.0;
            }
            if l >= i || l + 1 == i {
                break;
            }
            if budget == 0 {
                return Err(RiccatiError::Convergence {
                    what: "periodic QR of the Hamiltonian's URV factors",
                    iterations: 30 * n.max(10),
                });
            }
            budget -= 1;
            let mut v = if its == 10 || its == 20 {
                // exceptional shift: a pseudo-random first column
                let mut r = [0.0f64; 3];
                for x in r.iter_mut() {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    *x = (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                }
                r
            } else {
                shift_vector(a, b, l, i)
            };
            its += 1;
            sweep(a, b, l, i, &mut v);
        }
        if l > i {
            // a zero of B at i moved out: A(i, i-1) is now zero, the same i again
            continue;
        }
        if l + 1 == i {
            let (x, y) = block_eigenvalues(a, b, i - 1);
            out[i - 1] = Some(x);
            out[i] = Some(y);
        } else if l == i {
            out[i] = Some(Mu::Real {
                a: a[(i, i)],
                b: b[(i, i)],
            });
        }
        if l < 2 {
            if l == 1 {
                out[0] = Some(Mu::Real {
                    a: a[(0, 0)],
                    b: b[(0, 0)],
                });
            }
            break;
        }
        i = l - 1;
    }
    Ok(out
        .into_iter()
        .map(|m| m.expect("every diagonal block is converged"))
        .collect())
}

/// The 1-norm of the block `lo..=hi` of a matrix (a deflation scale where the local one is 0).
fn block_norm(m: &Square, lo: usize, hi: usize) -> f64 {
    let mut best = 0.0f64;
    for j in lo..=hi {
        let s: f64 = (lo..=hi).map(|i| m[(i, j)].abs()).sum();
        best = best.max(s);
    }
    best
}

/// The first column (rows l..l+3) of `(P - s1)(P - s2)` for the product `P = A B`, the shifts
/// s1, s2 the eigenvalues of P's trailing 2x2 block at `i` (entries of P formed from the
/// factors: Hessenberg times triangular), scaled to unit 1-norm.
fn shift_vector(a: &Square, b: &Square, l: usize, i: usize) -> [f64; 3] {
    // P(r, c) = sum over k in max(r-1, l)..=c of A(r, k) B(k, c)
    let p = |r: usize, c: usize| -> f64 {
        let k0 = r.saturating_sub(1).max(l);
        (k0..=c).map(|k| a[(r, k)] * b[(k, c)]).sum()
    };
    let (h11, h12, h21, h22) = (p(i - 1, i - 1), p(i - 1, i), p(i, i - 1), p(i, i));
    let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
    let (rt1r, rt1i, rt2r, rt2i);
    if s == 0.0 {
        (rt1r, rt1i, rt2r, rt2i) = (0.0, 0.0, 0.0, 0.0);
    } else {
        let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
        let tr = 0.5 * (h11 + h22);
        let det = (h11 - tr) * (h22 - tr) - h12 * h21;
        let rtdisc = det.abs().sqrt();
        if det >= 0.0 {
            rt1r = tr * s;
            rt2r = rt1r;
            rt1i = rtdisc * s;
            rt2i = -rt1i;
        } else {
            // two real shifts: both the one nearer h22 (dlahqr)
            let (r1, r2) = (tr + rtdisc, tr - rtdisc);
            let r = if (r1 - h22).abs() <= (r2 - h22).abs() {
                r1
            } else {
                r2
            } * s;
            (rt1r, rt2r, rt1i, rt2i) = (r, r, 0.0, 0.0);
        }
    }
    let (p00, p01, p10, p11, p21) = (
        p(l, l),
        p(l, l + 1),
        p(l + 1, l),
        p(l + 1, l + 1),
        p(l + 2, l + 1),
    );
    let sc = (p00 - rt2r).abs() + rt2i.abs() + p10.abs();
    let sc = if sc > 0.0 { sc } else { 1.0 };
    let h21s = p10 / sc;
    let mut v = [
        h21s * p01 + (p00 - rt1r) * ((p00 - rt2r) / sc) - rt1i * (rt2i / sc),
        h21s * (p00 + p11 - rt1r - rt2r),
        h21s * p21,
    ];
    let t = v[0].abs() + v[1].abs() + v[2].abs();
    if t > 0.0 && t.is_finite() {
        for x in v.iter_mut() {
            *x /= t;
        }
    } else {
        v = [1.0, 0.0, 0.0];
    }
    v
}

/// One implicit double-shift sweep on the active block `l..=i` (eigenvalues only: updates
/// inside the block), first column `v` (rows l..l+3).
#[inline(always)]
fn sweep(a: &mut Square, b: &mut Square, l: usize, i: usize, v0: &mut [f64; 3]) {
    let mut v = *v0;
    for k in l..i {
        let nr = 3.min(i - k + 1);
        if k > l {
            for r in 0..nr {
                v[r] = a[(k + r, k - 1)];
            }
        }
        let (beta, tv) = householder(v[0], &mut v[1..nr]);
        if k > l {
            a[(k, k - 1)] = beta;
            a[(k + 1, k - 1)] = 0.0;
            if nr == 3 {
                a[(k + 2, k - 1)] = 0.0;
            }
        }
        let vv = [1.0, v[1], if nr == 3 { v[2] } else { 0.0 }];
        // V from the right on B's columns k..k+nr (rows l..=min(k+2, i)): fill below B's diagonal
        right3(b, &vv, tv, k, nr, l, (k + 2).min(i));
        // W annihilates that fill in B's column k
        let mut w = [
            b[(k, k)],
            b[(k + 1, k)],
            if nr == 3 { b[(k + 2, k)] } else { 0.0 },
        ];
        let (bw, tw) = householder(w[0], &mut w[1..nr]);
        b[(k, k)] = bw;
        b[(k + 1, k)] = 0.0;
        if nr == 3 {
            b[(k + 2, k)] = 0.0;
        }
        let ww = [1.0, w[1], if nr == 3 { w[2] } else { 0.0 }];
        left3(b, &ww, tw, k, nr, k + 1, i);
        left3(a, &vv, tv, k, nr, k, i);
        right3(a, &ww, tw, k, nr, l, (k + 3).min(i));
    }
    *v0 = v;
}

/// `(I - tau u u')` from the left on rows k..k+nr, columns c0..=c1 (`u[0] = 1`).
#[inline(always)]
fn left3(m: &mut Square, u: &[f64; 3], tau: f64, k: usize, nr: usize, c0: usize, c1: usize) {
    if tau == 0.0 || c0 > c1 {
        return;
    }
    let n = m.n;
    for col in m.d[c0 * n..(c1 + 1) * n].chunks_exact_mut(n) {
        if nr == 3 {
            let c = &mut col[k..k + 3];
            let f = tau * (c[0] + u[1] * c[1] + u[2] * c[2]);
            c[0] -= f;
            c[1] -= f * u[1];
            c[2] -= f * u[2];
        } else {
            let c = &mut col[k..k + 2];
            let f = tau * (c[0] + u[1] * c[1]);
            c[0] -= f;
            c[1] -= f * u[1];
        }
    }
}

/// `(I - tau u u')` from the right on columns k..k+nr, rows r0..=r1 (column slices).
#[inline(always)]
fn right3(m: &mut Square, u: &[f64; 3], tau: f64, k: usize, nr: usize, r0: usize, r1: usize) {
    if tau == 0.0 || r0 > r1 {
        return;
    }
    let n = m.n;
    let cols = &mut m.d[k * n..(k + nr) * n];
    let (c0, rest) = cols.split_at_mut(n);
    let (c1, c2) = rest.split_at_mut(n);
    let (c0, c1) = (&mut c0[r0..=r1], &mut c1[r0..=r1]);
    if nr == 3 {
        let c2 = &mut c2[r0..=r1];
        for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
            let f = tau * (*x0 + u[1] * *x1 + u[2] * *x2);
            *x0 -= f;
            *x1 -= f * u[1];
            *x2 -= f * u[2];
        }
    } else {
        for (x0, x1) in c0.iter_mut().zip(c1.iter_mut()) {
            let f = tau * (*x0 + u[1] * *x1);
            *x0 -= f;
            *x1 -= f * u[1];
        }
    }
}

/// Splits the block `lo..=hi` at a zero diagonal entry `B(pos, pos)` (MB03YA): a zero-shifted
/// QR sweep from the top makes `A(pos, pos-1)` zero, a zero-shifted RQ sweep from the bottom
/// `A(pos+1, pos)`, so that the zero eigenvalue `A(pos,pos) B(pos,pos)` stands alone.
fn chase_zero(a: &mut Square, b: &mut Square, lo: usize, hi: usize, pos: usize) {
    // QR: rotations on A's rows j, j+1 (annihilating A(j+1, j)), on B's columns from the right
    for j in lo..pos {
        let (c, s) = givens(a[(j, j)], a[(j + 1, j)]);
        a[(j, j)] = c * a[(j, j)] + s * a[(j + 1, j)];
        a[(j + 1, j)] = 0.0;
        for col in j + 1..=hi {
            let (x, y) = (a[(j, col)], a[(j + 1, col)]);
            a[(j, col)] = c * x + s * y;
            a[(j + 1, col)] = c * y - s * x;
        }
        // B <- B G' on columns j, j+1, rows lo..=min(j+1, pos-1) (B(pos, pos) = 0: no fill in row pos)
        let top = (j + 1).min(pos.saturating_sub(1));
        for row in lo..=top {
            let (x, y) = (b[(row, j)], b[(row, j + 1)]);
            b[(row, j)] = c * x + s * y;
            b[(row, j + 1)] = c * y - s * x;
        }
    }
    for j in lo..pos.saturating_sub(1) {
        let (c, s) = givens(b[(j, j)], b[(j + 1, j)]);
        b[(j, j)] = c * b[(j, j)] + s * b[(j + 1, j)];
        b[(j + 1, j)] = 0.0;
        for col in j + 1..=hi {
            let (x, y) = (b[(j, col)], b[(j + 1, col)]);
            b[(j, col)] = c * x + s * y;
            b[(j + 1, col)] = c * y - s * x;
        }
        for row in lo..=j + 1 {
            let (x, y) = (a[(row, j)], a[(row, j + 1)]);
            a[(row, j)] = c * x + s * y;
            a[(row, j + 1)] = c * y - s * x;
        }
    }
    // RQ: rotations on A's columns j-1, j (annihilating A(j, j-1)), on B's rows from the left
    for j in (pos + 1..=hi).rev() {
        let (c, s) = givens(a[(j, j)], a[(j, j - 1)]);
        a[(j, j)] = c * a[(j, j)] + s * a[(j, j - 1)];
        a[(j, j - 1)] = 0.0;
        for row in lo..j {
            let (x, y) = (a[(row, j)], a[(row, j - 1)]);
            a[(row, j)] = c * x + s * y;
            a[(row, j - 1)] = c * y - s * x;
        }
        for col in (j - 1).max(pos + 1)..=hi {
            let (x, y) = (b[(j, col)], b[(j - 1, col)]);
            b[(j, col)] = c * x + s * y;
            b[(j - 1, col)] = c * y - s * x;
        }
    }
    for j in (pos + 2..=hi).rev() {
        let (c, s) = givens(b[(j, j)], b[(j, j - 1)]);
        b[(j, j)] = c * b[(j, j)] + s * b[(j, j - 1)];
        b[(j, j - 1)] = 0.0;
        for row in lo..j {
            let (x, y) = (b[(row, j)], b[(row, j - 1)]);
            b[(row, j)] = c * x + s * y;
            b[(row, j - 1)] = c * y - s * x;
        }
        for col in j - 1..=hi {
            let (x, y) = (a[(j, col)], a[(j - 1, col)]);
            a[(j, col)] = c * x + s * y;
            a[(j - 1, col)] = c * y - s * x;
        }
    }
}

/// The eigenvalues of a converged 2x2 block `A(k..k+2, k..k+2) B(k..k+2, k..k+2)` (B upper
/// triangular there): the product's standardised Schur form (dlanv2) decides real or complex.
fn block_eigenvalues(a: &Square, b: &Square, k: usize) -> (Mu, Mu) {
    let (a11, a12, a21, a22) = (a[(k, k)], a[(k, k + 1)], a[(k + 1, k)], a[(k + 1, k + 1)]);
    let (b11, b12, b22) = (b[(k, k)], b[(k, k + 1)], b[(k + 1, k + 1)]);
    let p11 = a11 * b11;
    let p12 = a11 * b12 + a12 * b22;
    let p21 = a21 * b11;
    let p22 = a21 * b12 + a22 * b22;
    let ([x, y, z, w], _, _) = standardise_2x2(p11, p12, p21, p22);
    if z == 0.0 {
        (Mu::Real { a: x, b: 1.0 }, Mu::Real { a: w, b: 1.0 })
    } else {
        let im = y.abs().sqrt() * z.abs().sqrt();
        (Mu::Complex { re: x, im }, Mu::Complex { re: w, im: -im })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dispatched kernels (the widest instruction set the machine has) give bit for bit the
    /// results of the same kernels compiled for the baseline target: the eigenvalues do not
    /// depend on the processor.
    #[test]
    fn kernels_are_the_same_on_every_instruction_set() {
        for n in [3usize, 9, 40, 70] {
            let nn = 2 * n;
            let m: Vec<f64> = (0..nn * nn)
                .map(|k| (((k * 7919) % 101) as f64 - 50.0) / 17.0)
                .collect();
            let (mut wide, mut base) = (m.clone(), m);
            urv(&mut wide, n);
            urv_kernel(&mut base, n);
            assert!(
                wide.iter()
                    .zip(&base)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "urv, n {n}"
            );
            let (mut a1, mut b1) = urv_factors(&wide, n);
            let (mut a2, mut b2) = urv_factors(&wide, n);
            let x = periodic_qr(&mut b1, &mut a1).unwrap();
            let y = periodic_qr_kernel(&mut b2, &mut a2).unwrap();
            assert_eq!(format!("{x:?}"), format!("{y:?}"), "periodic QR, n {n}");
        }
    }
}

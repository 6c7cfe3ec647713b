//! The real Schur form `A = Z T Z'` (Z orthogonal, T upper quasi-triangular with standardised
//! 2x2 blocks for complex pairs) and its reordering.
//!
//! - Hessenberg reduction: faer's blocked Householder reduction
//!   (`faer::linalg::evd::hessenberg`); faer 0.24 keeps its own real Schur QR private, so
//! - the QR iteration is the implicit double-shift Francis algorithm as in LAPACK dlahqr
//!   (Golub & Van Loan, "Matrix Computations", 4th ed., Alg. 7.5.1-7.5.2; Ahues & Tisseur's
//!   deflation criterion, LAPACK Working Note 122), with 2x2 blocks standardised by dlanv2;
//! - reordering swaps adjacent 1x1/2x2 blocks as LAPACK dtrexc/dlaexc: solve the small
//!   Sylvester equation `T11 X - X T22 = T12`, an orthogonal Q from the QR factorisation of
//!   `[-X; I]` (Householder), with the swap rejected if it would perturb T by more than
//!   `10 eps ||T||` (Bai & Demmel 1993, "On swapping diagonal blocks in real Schur form",
//!   Linear Algebra Appl. 186).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::{c64, Mat, MatRef, Par};

use plumb_dense::{check_finite, check_square, Parallelism};

use crate::small::{givens, householder, small_sylvester, standardise_2x2};
use crate::RiccatiError;

/// A real Schur decomposition `A = Z T Z'`.
#[derive(Debug, Clone)]
pub struct RealSchur {
    /// Upper quasi-triangular; 2x2 diagonal blocks hold complex pairs, in standard form
    /// (equal diagonal, off-diagonal entries of opposite sign).
    pub t: Mat<f64>,
    /// Orthogonal.
    pub z: Mat<f64>,
}

impl RealSchur {
    /// Eigenvalues in the order of the diagonal of T.
    pub fn eigenvalues(&self) -> Vec<c64> {
        eigenvalues_of_quasi_triangular(self.t.as_ref())
    }

    /// Diagonal blocks of T as `(start, size)`.
    pub fn blocks(&self) -> Vec<(usize, usize)> {
        blocks(self.t.as_ref())
    }
}

/// Diagonal blocks `(start, size)` of a quasi-triangular matrix.
pub(crate) fn blocks(t: MatRef<f64>) -> Vec<(usize, usize)> {
    let n = t.nrows();
    let mut out = Vec::new();
    let mut j = 0;
    while j < n {
        let size = if j + 1 < n && t[(j + 1, j)] != 0.0 {
            2
        } else {
            1
        };
        out.push((j, size));
        j += size;
    }
    out
}

/// Eigenvalues of the diagonal blocks of a quasi-triangular matrix.
pub(crate) fn eigenvalues_of_quasi_triangular(t: MatRef<f64>) -> Vec<c64> {
    let mut out = Vec::with_capacity(t.nrows());
    for (j, size) in blocks(t) {
        if size == 1 {
            out.push(c64::new(t[(j, j)], 0.0));
        } else {
            let ([a, b, c, d], _, _) =
                standardise_2x2(t[(j, j)], t[(j, j + 1)], t[(j + 1, j)], t[(j + 1, j + 1)]);
            if c == 0.0 {
                out.push(c64::new(a, 0.0));
                out.push(c64::new(d, 0.0));
            } else {
                let im = b.abs().sqrt() * c.abs().sqrt();
                out.push(c64::new(a, im));
                out.push(c64::new(d, -im));
            }
        }
    }
    out
}

/// The real Schur decomposition of a square matrix.
pub fn real_schur(a: MatRef<f64>) -> Result<RealSchur, RiccatiError> {
    real_schur_with(a, Parallelism::Auto)
}

/// [`real_schur`] with a chosen parallelism (of the Hessenberg reduction).
pub fn real_schur_with(
    a: MatRef<f64>,
    parallelism: Parallelism,
) -> Result<RealSchur, RiccatiError> {
    real_schur_par(a, parallelism.par(a.nrows()))
}

/// [`real_schur`] with the parallelism of the Hessenberg reduction.
pub(crate) fn real_schur_par(a: MatRef<f64>, par: Par) -> Result<RealSchur, RiccatiError> {
    let n = check_square(a, "A")?;
    check_finite(a, "A")?;
    let mut t = a.to_owned();
    let mut z = Mat::<f64>::identity(n, n);
    if n <= 1 {
        return Ok(RealSchur { t, z });
    }
    hessenberg(&mut t, Some(&mut z), par);
    let mut ts = Sq::from_mat(t.as_ref());
    let mut zs = Sq::from_mat(z.as_ref());
    francis_qr(&mut ts, Some(&mut zs))?;
    Ok(RealSchur {
        t: ts.to_mat(),
        z: zs.to_mat(),
    })
}

/// The eigenvalues of a square matrix, by the same QR algorithm as [`real_schur`] without
/// the Schur form: LAPACK dlahqr with `wantt = wantz = false`, which updates only the
/// active diagonal block and accumulates no transformations (cheaper than [`real_schur`]).
/// Complex pairs are adjacent, positive imaginary
/// part first. [`eigvals`] runs it below [`BLOCKED_QR_MIN_ORDER`].
fn eigenvalues_par(a: MatRef<f64>, par: Par) -> Result<Vec<c64>, RiccatiError> {
    let n = check_square(a, "A")?;
    check_finite(a, "A")?;
    let mut t = a.to_owned();
    if n > 1 {
        hessenberg(&mut t, None, par);
    }
    let mut ts = Sq::from_mat(t.as_ref());
    if n > 1 {
        francis_qr(&mut ts, None)?;
    }
    Ok(eigenvalues_of_quasi_triangular(ts.to_mat().as_ref()))
}

/// Order from which [`eigvals`] uses faer's blocked multishift QR rather than plumb's unblocked
/// one (dlahqr without Schur vectors): where their times cross on dense random matrices
/// (benches/results/kernel-choices.md).
pub const BLOCKED_QR_MIN_ORDER: usize = 128;

/// The eigenvalues of a real square matrix: plumb's one entry point for them (complex pairs
/// adjacent, positive imaginary part first below [`BLOCKED_QR_MIN_ORDER`]).
///
/// By whichever QR algorithm is faster at the order: plumb's unblocked double-shift QR
/// without Schur vectors (LAPACK dlahqr with `wantt = wantz = false`) below
/// [`BLOCKED_QR_MIN_ORDER`], faer's should that fail to converge; faer's blocked multishift
/// QR with aggressive early deflation from it. Everything else
/// in plumb that needs eigenvalues of a general matrix uses it: `plumb_lti::StateSpace::poles`
/// (after balancing), the CARE's closed-loop eigenvalues, the level-set tests of hinfsyn.
/// For the eigenvalues together with the Schur form, [`real_schur`] and
/// [`RealSchur::eigenvalues`]; for symmetric matrices, `plumb_dense::self_adjoint_eigenvalues`.
///
/// ```
/// use faer::mat;
/// use plumb_riccati::schur::eigvals;
///
/// // x'' + 0.2 x' + 4 x = 0: -0.1 +- j sqrt(3.99)
/// let a = mat![[0.0, 1.0], [-4.0, -0.2]];
/// let l = eigvals(a.as_ref())?;
/// assert!((l[0].re + 0.1).abs() < 1e-14 && (l[0].im.abs() - 3.99f64.sqrt()).abs() < 1e-14);
/// assert_eq!(l[1], l[0].conj());
/// # Ok::<(), plumb_riccati::RiccatiError>(())
/// ```
pub fn eigvals(a: MatRef<f64>) -> Result<Vec<c64>, RiccatiError> {
    eigvals_with(a, Parallelism::Auto)
}

/// [`eigvals`] with a chosen parallelism (of the Hessenberg reduction and faer's QR).
pub fn eigvals_with(a: MatRef<f64>, parallelism: Parallelism) -> Result<Vec<c64>, RiccatiError> {
    let par = parallelism.par(a.nrows());
    let faer_qr = || faer_eigenvalues(a, par);
    if a.nrows() < BLOCKED_QR_MIN_ORDER {
        match eigenvalues_par(a, par) {
            Err(RiccatiError::Convergence { .. }) => faer_qr(),
            other => other,
        }
    } else {
        check_square(a, "A")?;
        check_finite(a, "A")?;
        faer_qr()
    }
}

/// faer's blocked multishift QR with aggressive early deflation, eigenvalues only (complex
/// pairs adjacent): what [`eigvals`] runs from [`BLOCKED_QR_MIN_ORDER`]. `a` is square and
/// finite.
fn faer_eigenvalues(a: MatRef<f64>, par: Par) -> Result<Vec<c64>, RiccatiError> {
    use faer::diag::Diag;
    use faer::linalg::evd;
    let n = a.nrows();
    if n == 0 {
        return Ok(Vec::new());
    }
    let no = evd::ComputeEigenvectors::No;
    let mut re = Diag::<f64>::zeros(n);
    let mut im = Diag::<f64>::zeros(n);
    let req = evd::evd_scratch::<f64>(n, no, no, par, Default::default());
    evd::evd_real(
        a,
        re.as_mut(),
        im.as_mut(),
        None,
        None,
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|_| RiccatiError::Convergence {
        what: "eigenvalues (faer's QR algorithm)",
        iterations: 0,
    })?;
    Ok(re
        .column_vector()
        .iter()
        .zip(im.column_vector().iter())
        .map(|(&r, &i)| c64::new(r, i))
        .collect())
}

/// The Hessenberg form `A = Z H Z'` (Z orthogonal, H upper Hessenberg): faer's blocked
/// Householder reduction, the first step of [`real_schur`]. Returns `(H, Z)`.
///
/// What it is for besides the QR algorithm: a transfer matrix evaluated at many points
/// (`C (s I - A)^-1 B` costs O(n^2) per point on H instead of O(n^3); Laub 1981).
pub fn hessenberg_form(
    a: MatRef<f64>,
    parallelism: Parallelism,
) -> Result<(Mat<f64>, Mat<f64>), RiccatiError> {
    let n = check_square(a, "A")?;
    check_finite(a, "A")?;
    let mut h = a.to_owned();
    let mut z = Mat::<f64>::identity(n, n);
    if n > 2 {
        hessenberg(&mut h, Some(&mut z), parallelism.par(n));
    }
    Ok((h, z))
}

/// Hessenberg reduction in place; `z`, when given, receives the orthogonal factor (z = I on
/// entry).
fn hessenberg(h: &mut Mat<f64>, z: Option<&mut Mat<f64>>, par: Par) {
    use faer::linalg::evd::hessenberg as hb;
    let n = h.nrows();
    let bs = faer::linalg::qr::no_pivoting::factor::recommended_block_size::<f64>(n - 1, n - 1);
    let mut householder_factor = Mat::<f64>::zeros(bs, n - 1);
    let req = hb::hessenberg_in_place_scratch::<f64>(n, bs, par, Default::default()).or(
        faer::linalg::householder::apply_block_householder_sequence_on_the_right_in_place_scratch::<
            f64,
        >(n - 1, bs, n - 1),
    );
    let mut buf = MemBuffer::new(req);
    let stack = MemStack::new(&mut buf);
    hb::hessenberg_in_place(
        h.as_mut(),
        householder_factor.as_mut(),
        par,
        stack,
        Default::default(),
    );
    if let Some(z) = z {
        faer::linalg::householder::apply_block_householder_sequence_on_the_right_in_place_with_conj(
            h.as_ref().submatrix(1, 0, n - 1, n - 1),
            householder_factor.as_ref(),
            faer::Conj::No,
            z.as_mut().submatrix_mut(1, 1, n - 1, n - 1),
            par,
            stack,
        );
    }
    for j in 0..n {
        for i in j + 2..n {
            h[(i, j)] = 0.0;
        }
    }
}

/// Applies the rotation `[c s; -s c]` to rows r1, r2 of `m`, columns `cols`.
fn rot_rows(m: &mut Sq, r1: usize, r2: usize, cols: std::ops::Range<usize>, c: f64, s: f64) {
    for j in cols {
        let x = m[(r1, j)];
        let y = m[(r2, j)];
        m[(r1, j)] = c * x + s * y;
        m[(r2, j)] = c * y - s * x;
    }
}

/// Applies the rotation to columns c1, c2 of `m`, rows `rows` (`M <- M [c -s; s c]`).
fn rot_cols(m: &mut Sq, c1: usize, c2: usize, rows: std::ops::Range<usize>, c: f64, s: f64) {
    for i in rows {
        let x = m[(i, c1)];
        let y = m[(i, c2)];
        m[(i, c1)] = c * x + s * y;
        m[(i, c2)] = c * y - s * x;
    }
}

/// Standardises the 2x2 block at rows/columns (k, k+1) of T; with `z` (the full Schur form)
/// also the rest of T and Z.
fn standardise_block(t: &mut Sq, z: Option<&mut Sq>, k: usize) {
    let n = t.nrows();
    let ([a, b, c, d], cs, sn) =
        standardise_2x2(t[(k, k)], t[(k, k + 1)], t[(k + 1, k)], t[(k + 1, k + 1)]);
    t[(k, k)] = a;
    t[(k, k + 1)] = b;
    t[(k + 1, k)] = c;
    t[(k + 1, k + 1)] = d;
    if let Some(z) = z {
        if k + 2 < n {
            rot_rows(t, k, k + 1, k + 2..n, cs, sn);
        }
        rot_cols(t, k, k + 1, 0..k, cs, sn);
        rot_cols(z, k, k + 1, 0..n, cs, sn);
    }
}

/// Implicit double-shift QR on an upper Hessenberg matrix (LAPACK dlahqr). With `z`
/// (`wantt = wantz = true`) the whole of H is updated to the Schur form T and the
/// transformations are accumulated into `z`; without (`wantt = wantz = false`) only the
/// active block is updated, which leaves the eigenvalues on the diagonal blocks.
fn francis_qr(h: &mut Sq, mut z: Option<&mut Sq>) -> Result<(), RiccatiError> {
    let n = h.nrows();
    let full = z.is_some();
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let itmax = 30 * n.max(10);
    let mut i = n - 1; // active block is l..=i
    let mut total_its = 0usize;
    loop {
        let mut l = 0usize;
        let mut converged = false;
        for its in 0..=itmax {
            // look for a single small subdiagonal element
            let mut k = i;
            while k > l {
                let hkk1 = h[(k, k - 1)].abs();
                if hkk1 <= smlnum {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= l + 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k < i {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                if hkk1 <= ulp * tst {
                    let ab = hkk1.max(h[(k - 1, k)].abs());
                    let ba = hkk1.min(h[(k - 1, k)].abs());
                    let diff = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
                    let aa = h[(k, k)].abs().max(diff);
                    let bb = h[(k, k)].abs().min(diff);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > 0 {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= i {
                converged = true;
                break;
            }
            total_its += 1;
            // shifts
            let (h11, h12, h21, h22);
            if its == 10 {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                h11 = 0.75 * s + h[(l, l)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else if its == 20 {
                let s = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
                h11 = 0.75 * s + h[(i, i)];
                h12 = -0.4375 * s;
                h21 = s;
                h22 = h11;
            } else {
                h11 = h[(i - 1, i - 1)];
                h21 = h[(i, i - 1)];
                h12 = h[(i - 1, i)];
                h22 = h[(i, i)];
            }
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i);
            if s == 0.0 {
                rt1r = 0.0;
                rt1i = 0.0;
                rt2r = 0.0;
                rt2i = 0.0;
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = (h11 + h22) / 2.0;
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    rt1r = tr * s;
                    rt2r = rt1r;
                    rt1i = rtdisc * s;
                    rt2i = -rt1i;
                } else {
                    let r1 = tr + rtdisc;
                    let r2 = tr - rtdisc;
                    let r = if (r1 - h22).abs() <= (r2 - h22).abs() {
                        r1
                    } else {
                        r2
                    } * s;
                    rt1r = r;
                    rt2r = r;
                    rt1i = 0.0;
                    rt2i = 0.0;
                }
            }
            // look for two consecutive small subdiagonal elements
            let mut m = i - 2;
            let mut v = [0.0f64; 3];
            loop {
                let h21s = h[(m + 1, m)];
                let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s)
                    - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                v[0] /= s;
                v[1] /= s;
                v[2] /= s;
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs()
                    * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // double-shift QR step; rows are updated on columns k..i2, columns on rows i1..,
            // with (i1, i2) = (0, n - 1) for the full Schur form and (l, i) otherwise
            let (i1, i2) = if full { (0, n - 1) } else { (l, i) };
            for k in m..i {
                let nr = 3.min(i - k + 1);
                if k > m {
                    for r in 0..nr {
                        v[r] = h[(k + r, k - 1)];
                    }
                }
                let (beta, t1) = householder(v[0], &mut v[1..nr]);
                if k > m {
                    h[(k, k - 1)] = beta;
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 2 <= i {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                let v2 = v[1];
                let t2 = t1 * v2;
                if nr == 3 {
                    let v3 = v[2];
                    let t3 = t1 * v3;
                    let t = [t1, t2, t3];
                    h.reflect_rows3(k, k..i2 + 1, [v2, v3], t);
                    h.reflect_cols3(k, i1..(k + 3).min(i) + 1, [v2, v3], t);
                    if let Some(z) = z.as_deref_mut() {
                        z.reflect_cols3(k, 0..n, [v2, v3], t);
                    }
                } else if nr == 2 {
                    h.reflect_rows2(k, k..i2 + 1, v2, [t1, t2]);
                    h.reflect_cols2(k, i1..i + 1, v2, [t1, t2]);
                    if let Some(z) = z.as_deref_mut() {
                        z.reflect_cols2(k, 0..n, v2, [t1, t2]);
                    }
                }
            }
        }
        if !converged {
            return Err(RiccatiError::Convergence {
                what: "real Schur QR iteration",
                iterations: total_its,
            });
        }
        if l + 1 == i {
            // 2x2 block at (i-1, i)
            standardise_block(h, z.as_deref_mut(), i - 1);
        }
        if l == 0 {
            break;
        }
        i = l - 1;
        if i == 0 {
            break;
        }
    }
    Ok(())
}

/// Applies the reflector `I - tau u u'` (u of length 3) from the left to rows r..r+3 of `m`,
/// columns `cols`.
fn reflect_left(m: &mut Sq, u: &[f64; 3], tau: f64, r: usize, cols: std::ops::Range<usize>) {
    for j in cols {
        let s = u[0] * m[(r, j)] + u[1] * m[(r + 1, j)] + u[2] * m[(r + 2, j)];
        let f = tau * s;
        m[(r, j)] -= f * u[0];
        m[(r + 1, j)] -= f * u[1];
        m[(r + 2, j)] -= f * u[2];
    }
}

/// Applies the reflector from the right to columns c..c+3, rows `rows`.
fn reflect_right(m: &mut Sq, u: &[f64; 3], tau: f64, c: usize, rows: std::ops::Range<usize>) {
    for i in rows {
        let s = u[0] * m[(i, c)] + u[1] * m[(i, c + 1)] + u[2] * m[(i, c + 2)];
        let f = tau * s;
        m[(i, c)] -= f * u[0];
        m[(i, c + 1)] -= f * u[1];
        m[(i, c + 2)] -= f * u[2];
    }
}

/// Swaps the adjacent diagonal blocks of sizes n1 (at j1) and n2 (at j1 + n1) of T (LAPACK
/// dlaexc), updating Z. Returns false (T, Z untouched) if the swap is rejected as too
/// ill-conditioned.
fn swap_blocks(t: &mut Sq, z: &mut Sq, j1: usize, n1: usize, n2: usize) -> bool {
    let n = t.nrows();
    let j2 = j1 + 1;
    if n1 == 1 && n2 == 1 {
        let t11 = t[(j1, j1)];
        let t22 = t[(j2, j2)];
        let (cs, sn) = givens(t[(j1, j2)], t22 - t11);
        if j2 + 1 < n {
            rot_rows(t, j1, j2, j2 + 1..n, cs, sn);
        }
        rot_cols(t, j1, j2, 0..j1, cs, sn);
        t[(j1, j1)] = t22;
        t[(j2, j2)] = t11;
        rot_cols(z, j1, j2, 0..n, cs, sn);
        return true;
    }
    let nd = n1 + n2;
    // copy the diagonal block to D (4x4 max)
    let mut d = Sq::zeros(nd);
    let mut dnorm = 0.0f64;
    for jj in 0..nd {
        for ii in 0..nd {
            d[(ii, jj)] = t[(j1 + ii, j1 + jj)];
            dnorm = dnorm.max(d[(ii, jj)].abs());
        }
    }
    let eps = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE / eps;
    let thresh = (10.0 * eps * dnorm).max(smlnum);
    // T11 X - X T22 = T12
    let mut tl = [0.0; 4];
    let mut tr = [0.0; 4];
    let mut b = [0.0; 4];
    for jj in 0..n1 {
        for ii in 0..n1 {
            tl[ii + 2 * jj] = d[(ii, jj)];
        }
    }
    for jj in 0..n2 {
        for ii in 0..n2 {
            tr[ii + 2 * jj] = d[(n1 + ii, n1 + jj)];
        }
    }
    for jj in 0..n2 {
        for ii in 0..n1 {
            b[ii + 2 * jj] = d[(ii, n1 + jj)];
        }
    }
    let smin = (eps * dnorm).max(smlnum);
    let x = match small_sylvester(n1, n2, &tl, &tr, -1.0, &b, smin) {
        Some(x) => x,
        None => {
            // (nearly) equal eigenvalues: perturb as dlasy2 does by solving with smin pivots
            match small_sylvester_perturbed(n1, n2, &tl, &tr, &b, smin) {
                Some(x) => x,
                None => return false,
            }
        }
    };
    let scale = 1.0;
    let x = |i: usize, j: usize| x[i + 2 * j];
    let mut dd = d.clone();
    if n1 == 1 && n2 == 2 {
        let mut u = [scale, x(0, 0), x(0, 1)];
        let (beta, tau) = {
            let (head, last) = u.split_at_mut(2);
            householder(last[0], head)
        };
        let _ = beta;
        u[2] = 1.0;
        let t11 = t[(j1, j1)];
        reflect_left(&mut dd, &u, tau, 0, 0..3);
        reflect_right(&mut dd, &u, tau, 0, 0..3);
        let err = dd[(2, 0)]
            .abs()
            .max(dd[(2, 1)].abs())
            .max((dd[(2, 2)] - t11).abs());
        if err > thresh {
            return false;
        }
        reflect_left(t, &u, tau, j1, j1..n);
        reflect_right(t, &u, tau, j1, 0..j2 + 1);
        let j3 = j1 + 2;
        t[(j3, j1)] = 0.0;
        t[(j3, j2)] = 0.0;
        t[(j3, j3)] = t11;
        reflect_right(z, &u, tau, j1, 0..n);
    } else if n1 == 2 && n2 == 1 {
        let mut u = [-x(0, 0), -x(1, 0), scale];
        let (_, tau) = {
            let (head, rest) = u.split_at_mut(1);
            householder(head[0], rest)
        };
        u[0] = 1.0;
        let j3 = j1 + 2;
        let t33 = t[(j3, j3)];
        reflect_left(&mut dd, &u, tau, 0, 0..3);
        reflect_right(&mut dd, &u, tau, 0, 0..3);
        let err = dd[(1, 0)]
            .abs()
            .max(dd[(2, 0)].abs())
            .max((dd[(0, 0)] - t33).abs());
        if err > thresh {
            return false;
        }
        reflect_right(t, &u, tau, j1, 0..j3 + 1);
        reflect_left(t, &u, tau, j1, j2..n);
        t[(j1, j1)] = t33;
        t[(j2, j1)] = 0.0;
        t[(j3, j1)] = 0.0;
        reflect_right(z, &u, tau, j1, 0..n);
    } else {
        // n1 = n2 = 2
        let mut u1 = [-x(0, 0), -x(1, 0), scale];
        let (_, tau1) = {
            let (head, rest) = u1.split_at_mut(1);
            householder(head[0], rest)
        };
        u1[0] = 1.0;
        let temp = -tau1 * (x(0, 1) + u1[1] * x(1, 1));
        let mut u2 = [-temp * u1[1] - x(1, 1), -temp * u1[2], scale];
        let (_, tau2) = {
            let (head, rest) = u2.split_at_mut(1);
            householder(head[0], rest)
        };
        u2[0] = 1.0;
        reflect_left(&mut dd, &u1, tau1, 0, 0..4);
        reflect_right(&mut dd, &u1, tau1, 0, 0..4);
        reflect_left(&mut dd, &u2, tau2, 1, 0..4);
        reflect_right(&mut dd, &u2, tau2, 1, 0..4);
        let err = dd[(2, 0)]
            .abs()
            .max(dd[(2, 1)].abs())
            .max(dd[(3, 0)].abs())
            .max(dd[(3, 1)].abs());
        if err > thresh {
            return false;
        }
        let j4 = j1 + 3;
        reflect_left(t, &u1, tau1, j1, j1..n);
        reflect_right(t, &u1, tau1, j1, 0..j4 + 1);
        reflect_left(t, &u2, tau2, j2, j1..n);
        reflect_right(t, &u2, tau2, j2, 0..j4 + 1);
        let j3 = j1 + 2;
        t[(j3, j1)] = 0.0;
        t[(j3, j2)] = 0.0;
        t[(j4, j1)] = 0.0;
        t[(j4, j2)] = 0.0;
        reflect_right(z, &u1, tau1, j1, 0..n);
        reflect_right(z, &u2, tau2, j2, 0..n);
    }
    if n2 == 2 {
        standardise_block(t, Some(&mut *z), j1);
    }
    if n1 == 2 {
        standardise_block(t, Some(&mut *z), j1 + n2);
    }
    true
}

/// dlasy2's fallback: solve with pivots clamped at smin (the swap is then tested).
fn small_sylvester_perturbed(
    n1: usize,
    n2: usize,
    tl: &[f64; 4],
    tr: &[f64; 4],
    b: &[f64; 4],
    smin: f64,
) -> Option<[f64; 4]> {
    // shift TL by smin: a perturbation of size eps ||D||, as dlasy2's pivot clamping
    let mut tl2 = *tl;
    tl2[0] += smin;
    if n1 == 2 {
        tl2[3] += smin;
    }
    small_sylvester(n1, n2, &tl2, tr, -1.0, b, 0.0)
}

/// Reorders the Schur form so that the eigenvalues for which `select(re, im)` holds come
/// first (LAPACK dtrsen's ordering by dtrexc). Returns the number of selected eigenvalues
/// moved to the front, or an error if a swap was rejected.
pub fn reorder(
    s: &mut RealSchur,
    select: impl Fn(f64, f64) -> bool,
) -> Result<usize, RiccatiError> {
    let n = s.t.nrows();
    let mut t = Sq::from_mat(s.t.as_ref());
    let mut z = Sq::from_mat(s.z.as_ref());
    let result = reorder_sq(&mut t, &mut z, n, select);
    s.t = t.to_mat();
    s.z = z.to_mat();
    result
}

/// Moves the diagonal block of the upper quasi-triangular `t` that starts at row `from` up to
/// start at row `to <= from` (LAPACK dtrexc, moving towards the top), by orthogonal swaps of
/// adjacent blocks; `z` (any n x n matrix, e.g. accumulated Schur vectors) is postmultiplied by
/// the same orthogonal transformations. `to` must be the first row of a block. Returns the row
/// where the block starts afterwards (`to`), or an error if a swap was rejected as
/// ill-conditioned (Bai & Demmel's test), with `t` and `z` holding the swaps done before it.
pub fn move_block(
    t: &mut Mat<f64>,
    z: &mut Mat<f64>,
    from: usize,
    to: usize,
) -> Result<usize, RiccatiError> {
    let n = check_square(t.as_ref(), "T")?;
    plumb_dense::check_shape(z.as_ref(), "Z", n, n)?;
    if from >= n || to > from {
        return Err(RiccatiError::Convergence {
            what: "Schur block move (needs to <= from < n)",
            iterations: 0,
        });
    }
    let mut ts = Sq::from_mat(t.as_ref());
    let mut zs = Sq::from_mat(z.as_ref());
    let size = if from + 1 < n && ts[(from + 1, from)] != 0.0 {
        2
    } else {
        1
    };
    let mut here = from;
    let mut result = Ok(to);
    while here > to {
        let p = if here >= 2 && ts[(here - 1, here - 2)] != 0.0 && here - 2 >= to {
            2
        } else {
            1
        };
        if !swap_blocks(&mut ts, &mut zs, here - p, p, size) {
            result = Err(RiccatiError::Convergence {
                what: "Schur block move (block swap rejected as ill-conditioned)",
                iterations: 0,
            });
            break;
        }
        here -= p;
    }
    *t = ts.to_mat();
    *z = zs.to_mat();
    result
}

fn reorder_sq(
    t: &mut Sq,
    z: &mut Sq,
    n: usize,
    select: impl Fn(f64, f64) -> bool,
) -> Result<usize, RiccatiError> {
    let mut k = 0usize;
    let mut j = 0usize;
    while j < n {
        let size = if j + 1 < n && t[(j + 1, j)] != 0.0 {
            2
        } else {
            1
        };
        let (re, im) = block_eigenvalue_sq(t, j, size);
        if select(re, im) {
            let mut here = j;
            while here > k {
                let p = if here >= 2 && t[(here - 1, here - 2)] != 0.0 && here - 2 >= k {
                    2
                } else {
                    1
                };
                if !swap_blocks(t, z, here - p, p, size) {
                    return Err(RiccatiError::Convergence {
                        what: "Schur reordering (block swap rejected as ill-conditioned)",
                        iterations: 0,
                    });
                }
                here -= p;
            }
            k += size;
        }
        j += size;
    }
    Ok(k)
}

fn block_eigenvalue_sq(t: &Sq, j: usize, size: usize) -> (f64, f64) {
    if size == 1 {
        (t[(j, j)], 0.0)
    } else {
        let b = t[(j, j + 1)];
        let c = t[(j + 1, j)];
        (
            0.5 * (t[(j, j)] + t[(j + 1, j + 1)]),
            (b.abs() * c.abs()).sqrt(),
        )
    }
}

/// Real part and |imaginary part| of a diagonal block's eigenvalues.
fn block_eigenvalue(t: MatRef<f64>, j: usize, size: usize) -> (f64, f64) {
    if size == 1 {
        (t[(j, j)], 0.0)
    } else {
        let b = t[(j, j + 1)];
        let c = t[(j + 1, j)];
        (
            0.5 * (t[(j, j)] + t[(j + 1, j + 1)]),
            (b.abs() * c.abs()).sqrt(),
        )
    }
}

/// Moves the eigenvalues with negative real part to the leading positions; returns their
/// number (the dimension of the stable invariant subspace spanned by the leading columns
/// of Z). If a swap is rejected, stops and returns the number placed so far.
pub fn reorder_stable_first(s: &mut RealSchur) -> usize {
    match reorder(s, |re, _| re < 0.0) {
        Ok(k) => k,
        Err(_) => {
            let mut k = 0;
            for (j, size) in s.blocks() {
                if block_eigenvalue(s.t.as_ref(), j, size).0 < 0.0 {
                    k += size;
                } else {
                    break;
                }
            }
            k
        }
    }
}

/// A square column-major matrix on a plain `Vec`, for the scalar inner loops (cheap indexing
/// in the test profile's opt-level 1).
#[derive(Clone)]
pub(crate) struct Sq {
    pub(crate) n: usize,
    pub(crate) d: Vec<f64>,
}

/// The reflector updates of the double-shift QR step, on column slices (contiguous in this
/// column-major storage), so that the column updates vectorise and the row updates index
/// without bounds checks per element.
impl Sq {
    /// Rows k..k+3, columns `cols`: `x <- x - (x0 + v2 x1 + v3 x2) [t1 t2 t3]`.
    fn reflect_rows3(&mut self, k: usize, cols: std::ops::Range<usize>, v: [f64; 2], t: [f64; 3]) {
        let n = self.n;
        for j in cols {
            let c = &mut self.d[j * n + k..j * n + k + 3];
            let sum = c[0] + v[0] * c[1] + v[1] * c[2];
            c[0] -= sum * t[0];
            c[1] -= sum * t[1];
            c[2] -= sum * t[2];
        }
    }

    /// Columns k..k+3, rows `rows`.
    fn reflect_cols3(&mut self, k: usize, rows: std::ops::Range<usize>, v: [f64; 2], t: [f64; 3]) {
        let n = self.n;
        let (c0, rest) = self.d[k * n..(k + 3) * n].split_at_mut(n);
        let (c1, c2) = rest.split_at_mut(n);
        let (c0, c1, c2) = (&mut c0[rows.clone()], &mut c1[rows.clone()], &mut c2[rows]);
        for ((x0, x1), x2) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()) {
            let sum = *x0 + v[0] * *x1 + v[1] * *x2;
            *x0 -= sum * t[0];
            *x1 -= sum * t[1];
            *x2 -= sum * t[2];
        }
    }

    /// Rows k..k+2, columns `cols`.
    fn reflect_rows2(&mut self, k: usize, cols: std::ops::Range<usize>, v2: f64, t: [f64; 2]) {
        let n = self.n;
        for j in cols {
            let c = &mut self.d[j * n + k..j * n + k + 2];
            let sum = c[0] + v2 * c[1];
            c[0] -= sum * t[0];
            c[1] -= sum * t[1];
        }
    }

    /// Columns k..k+2, rows `rows`.
    fn reflect_cols2(&mut self, k: usize, rows: std::ops::Range<usize>, v2: f64, t: [f64; 2]) {
        let n = self.n;
        let (c0, c1) = self.d[k * n..(k + 2) * n].split_at_mut(n);
        let (c0, c1) = (&mut c0[rows.clone()], &mut c1[rows]);
        for (x0, x1) in c0.iter_mut().zip(c1.iter_mut()) {
            let sum = *x0 + v2 * *x1;
            *x0 -= sum * t[0];
            *x1 -= sum * t[1];
        }
    }

    pub(crate) fn zeros(n: usize) -> Self {
        Self {
            n,
            d: vec![0.0; n * n],
        }
    }
    fn from_mat(m: MatRef<f64>) -> Self {
        let n = m.nrows();
        let mut d = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                d.push(m[(i, j)]);
            }
        }
        Self { n, d }
    }
    fn to_mat(&self) -> Mat<f64> {
        Mat::from_fn(self.n, self.n, |i, j| self.d[i + j * self.n])
    }
    fn nrows(&self) -> usize {
        self.n
    }
}

impl std::ops::Index<(usize, usize)> for Sq {
    type Output = f64;
    #[inline(always)]
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.d[i + j * self.n]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Sq {
    #[inline(always)]
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.d[i + j * self.n]
    }
}

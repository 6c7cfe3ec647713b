//! Sylvester and Lyapunov equations by the sign function of the block-triangular matrix
//! `M = [[A, C], [0, -B]]`: when A and B are both stable, `sign(M) = [[-I, 2X], [0, I]]` for the
//! solution of `A X + X B + C = 0` (Roberts 1980, Int. J. Control 32, sec. 4; Higham,
//! "Functions of Matrices", sec. 2.4). The Newton iteration on M decouples into
//! `A <- (A/c + c A^-1)/2`, `B <- (B/c + c B^-1)/2`, `C <- (C/c + c A^-1 C B^-1)/2`.
//! Used as an independent cross-check of Bartels-Stewart and for stable problems.

use faer::{Mat, MatRef, Par};
use plumb_dense::{mul, norm1};

use crate::dense::inverse_logdet;
use crate::sign::{SignConvergence, MAX_SIGN_ITER};
use crate::RiccatiError;

/// `max_i |M_ii + 1|`: how far the converged iterate's diagonal is from that of
/// `sign(M) = -I`, which a stable M has.
fn diagonal_off_minus_one(m: &Mat<f64>) -> f64 {
    (0..m.nrows()).fold(0.0_f64, |d, i| d.max((m[(i, i)] + 1.0).abs()))
}

/// Solves `A X + X B + C = 0` for stable A and B. Inputs are assumed checked.
pub(crate) fn sylvester_sign(
    a: MatRef<f64>,
    b: MatRef<f64>,
    c: MatRef<f64>,
    par: Par,
) -> Result<Mat<f64>, RiccatiError> {
    let (na, nb) = (a.nrows(), b.nrows());
    let nn = (na + nb) as f64;
    let mut ak = a.to_owned();
    let mut bk = b.to_owned();
    let mut ck = c.to_owned();
    let mut stop = SignConvergence::new(na + nb);
    for _ in 1..=MAX_SIGN_ITER {
        let (ai, lda) = inverse_logdet(ak.as_ref(), "A in the Sylvester sign iteration", par)?;
        let (bi, ldb) = inverse_logdet(bk.as_ref(), "B in the Sylvester sign iteration", par)?;
        let s = if stop.scaling() {
            ((lda + ldb) / nn).exp()
        } else {
            1.0
        };
        let aic = mul(&ai, &ck, par);
        let aicbi = mul(&aic, &bi, par);
        let an = Mat::from_fn(na, na, |i, j| 0.5 * (ak[(i, j)] / s + s * ai[(i, j)]));
        let bn = Mat::from_fn(nb, nb, |i, j| 0.5 * (bk[(i, j)] / s + s * bi[(i, j)]));
        let cn = Mat::from_fn(na, nb, |i, j| 0.5 * (ck[(i, j)] / s + s * aicbi[(i, j)]));
        let change = (norm1((&an - &ak).as_ref()) + norm1((&bn - &bk).as_ref()))
            / (norm1(an.as_ref()) + norm1(bn.as_ref())).max(f64::MIN_POSITIVE);
        ak = an;
        bk = bn;
        ck = cn;
        if !change.is_finite() {
            break;
        }
        if stop.converged(change) {
            // A_k -> sign(A) = -I and B_k -> -I when both are stable
            if diagonal_off_minus_one(&ak).max(diagonal_off_minus_one(&bk)) > 1e-6 {
                return Err(RiccatiError::Singular {
                    what: "sign-function Sylvester solver needs stable A and B".into(),
                });
            }
            return Ok(Mat::from_fn(na, nb, |i, j| 0.5 * ck[(i, j)]));
        }
    }
    Err(RiccatiError::Convergence {
        what: "Sylvester sign iteration",
        iterations: MAX_SIGN_ITER,
    })
}

/// Solves the Lyapunov equation `A X + X A' + Q = 0` for stable A by the same iteration with
/// `B = A'`: the B iterate stays the transpose of the A iterate, so one inverse per step
/// serves both (`A_k^-1` and `A_k^-T`), and the work per step is one inverse and two products
/// (Benner and Quintana-Orti 1999, "Solving stable generalized Lyapunov equations with the
/// matrix sign function", Numer. Algorithms 20, sec. 2, with Byers' determinantal scaling
/// `c_k = |det A_k|^{1/n}`). Inputs are assumed checked.
pub(crate) fn lyap_sign(
    a: MatRef<f64>,
    q: MatRef<f64>,
    par: Par,
) -> Result<Mat<f64>, RiccatiError> {
    let n = a.nrows();
    let mut ak = a.to_owned();
    let mut qk = q.to_owned();
    let mut stop = SignConvergence::new(2 * n);
    for _ in 1..=MAX_SIGN_ITER {
        let (ai, logdet) = inverse_logdet(ak.as_ref(), "A in the Lyapunov sign iteration", par)?;
        let s = if stop.scaling() {
            (logdet / n as f64).exp()
        } else {
            1.0
        };
        // Q <- (Q / s + s A^-1 Q A^-T) / 2
        let aiq = mul(&ai, &qk, par);
        let aiqait = mul(&aiq, ai.transpose(), par);
        // both updates in place, with the 1-norms of the new A iterate and of its change
        // (column sums in row order, as `norm1`)
        let (mut diff_norm, mut new_norm) = (0.0f64, 0.0f64);
        for j in 0..n {
            let (mut dcol, mut ncol) = (0.0, 0.0);
            for (x, &y) in ak.col_as_slice_mut(j).iter_mut().zip(ai.col_as_slice(j)) {
                let v = 0.5 * (*x / s + s * y);
                dcol += (v - *x).abs();
                ncol += v.abs();
                *x = v;
            }
            diff_norm = diff_norm.max(dcol);
            new_norm = new_norm.max(ncol);
            for (x, &y) in qk
                .col_as_slice_mut(j)
                .iter_mut()
                .zip(aiqait.col_as_slice(j))
            {
                *x = 0.5 * (*x / s + s * y);
            }
        }
        let change = diff_norm / new_norm.max(f64::MIN_POSITIVE);
        if !change.is_finite() {
            break;
        }
        if stop.converged(change) {
            if diagonal_off_minus_one(&ak) > 1e-6 {
                return Err(RiccatiError::Singular {
                    what: "sign-function Lyapunov solver needs a stable A".into(),
                });
            }
            return Ok(Mat::from_fn(n, n, |i, j| 0.5 * qk[(i, j)]));
        }
    }
    Err(RiccatiError::Convergence {
        what: "Lyapunov sign iteration",
        iterations: MAX_SIGN_ITER,
    })
}

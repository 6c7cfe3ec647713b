//! The Schur method for the CARE (Laub 1979, "A Schur method for solving algebraic Riccati
//! equations", IEEE TAC 24(6), sec. III): an ordered real Schur form
//! `H = Z T Z'` with the n stable eigenvalues leading; the first n columns `[U1; U2]` of Z
//! span the stable invariant subspace and `X = U2 U1^{-1}` (computed by solving
//! `U1' X = U2'`, then symmetrised).

use faer::{Mat, MatRef, Par};
use plumb_dense::{singular_values, symmetrise, Lu};

use crate::schur::{real_schur_par, reorder};
use crate::RiccatiError;

pub(crate) fn solve_schur(
    a: MatRef<f64>,
    g: MatRef<f64>,
    q: MatRef<f64>,
    hnorm: f64,
    axis_tol: f64,
    par: Par,
) -> Result<Mat<f64>, RiccatiError> {
    let n = a.nrows();
    let h = hamiltonian(a, g, q);
    let mut s = real_schur_par(h.as_ref(), par)
        .map_err(|e| explain_failure(h.as_ref(), hnorm, axis_tol, e, par))?;
    let eigs = s.eigenvalues();
    let min_re = eigs
        .iter()
        .map(|l| l.re.abs())
        .fold(f64::INFINITY, f64::min);
    let distance = min_re / hnorm.max(f64::MIN_POSITIVE);
    if distance < axis_tol {
        return Err(RiccatiError::ImaginaryAxis { distance });
    }
    let k = reorder(&mut s, |re, _| re < 0.0)
        .map_err(|e| explain_failure(h.as_ref(), hnorm, axis_tol, e, par))?;
    if k != n {
        // an unequal split means eigenvalues at (numerically) zero real part
        return Err(RiccatiError::ImaginaryAxis { distance });
    }
    let u1 = s.z.as_ref().submatrix(0, 0, n, n);
    let u2 = s.z.as_ref().submatrix(n, 0, n, n);
    let sv = singular_values(u1, par).map_err(|_| RiccatiError::Convergence {
        what: "singular values of U1 (SVD)",
        iterations: 0,
    })?;
    let smin = sv.last().copied().unwrap_or(0.0);
    if !(smin > 1e2 * (n as f64) * f64::EPSILON) {
        return Err(RiccatiError::NoStabilizingSolution {
            detail: format!("stable invariant subspace is not a graph: sigma_min(U1) = {smin:.3e}"),
        });
    }
    // X U1 = U2  <=>  U1' X' = U2'
    let lu = Lu::new(u1.transpose(), par);
    let xt = lu.solve(u2.transpose());
    Ok(symmetrise(xt.transpose()))
}

/// The Hamiltonian `[[A, -G], [-Q, -A']]`.
pub(crate) fn hamiltonian(a: MatRef<f64>, g: MatRef<f64>, q: MatRef<f64>) -> Mat<f64> {
    let n = a.nrows();
    Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => a[(i, j)],
        (true, false) => -g[(i, j - n)],
        (false, true) => -q[(i - n, j)],
        (false, false) => -a[(j - n, i - n)],
    })
}

/// Distance of the Hamiltonian spectrum from the imaginary axis, relative to `hnorm`.
pub(crate) fn axis_distance_of(h: MatRef<f64>, hnorm: f64, par: Par) -> Option<f64> {
    let eigs = crate::schur::eigvals_with(h, par.into()).ok()?;
    let min_re = eigs
        .iter()
        .map(|l| l.re.abs())
        .fold(f64::INFINITY, f64::min);
    Some(min_re / hnorm.max(f64::MIN_POSITIVE))
}

/// Maps a failure of a direct method to ImaginaryAxis when the spectrum explains it
/// (`axis_tol`: `CareOptions::axis_tol`).
pub(crate) fn explain_failure(
    h: MatRef<f64>,
    hnorm: f64,
    axis_tol: f64,
    err: RiccatiError,
    par: Par,
) -> RiccatiError {
    if matches!(err, RiccatiError::ImaginaryAxis { .. }) {
        return err;
    }
    match axis_distance_of(h, hnorm, par) {
        Some(dist) if dist < axis_tol.max(1e3 * f64::EPSILON) => {
            RiccatiError::ImaginaryAxis { distance: dist }
        }
        _ => err,
    }
}

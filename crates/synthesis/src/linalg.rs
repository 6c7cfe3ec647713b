//! Spectral quantities of the synthesis conditions (the dense helpers themselves are
//! plumb-dense's).

use faer::{c64, Mat, Par};
use plumb_dense::self_adjoint_eigenvalues;

use crate::SynthesisError;

/// Eigenvalues of a real square matrix (plumb-riccati's `eigvals`).
pub(crate) fn eigenvalues(a: &Mat<f64>, par: Par) -> Result<Vec<c64>, SynthesisError> {
    if a.nrows() == 0 {
        return Ok(vec![]);
    }
    plumb_riccati::schur::eigvals_with(a.as_ref(), par.into()).map_err(|_| {
        SynthesisError::Numerical {
            what: "eigenvalues",
        }
    })
}

/// (min, max) eigenvalue of the symmetric part of `a`.
pub(crate) fn sym_eig_range(a: &Mat<f64>, par: Par) -> Result<(f64, f64), SynthesisError> {
    if a.nrows() == 0 {
        return Ok((0.0, 0.0));
    }
    let e = self_adjoint_eigenvalues(a, par)?;
    Ok((e[0], e[e.len() - 1]))
}

/// The spectral radius of a real square matrix.
pub(crate) fn spectral_radius(a: &Mat<f64>, par: Par) -> Result<f64, SynthesisError> {
    Ok(eigenvalues(a, par)?
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max))
}

//! The matrix sign function by the scaled Newton iteration
//! `Z_{k+1} = (Z_k / c_k + c_k Z_k^{-1}) / 2`, `Z_0 = M`
//! (Roberts 1980, "Linear model reduction and solution of the algebraic Riccati equation by use
//! of the sign function", Int. J. Control 32, eq. (10)), with Byers' determinantal scaling
//! `c_k = |det Z_k|^{1/N}` (Byers 1987, "Solving the algebraic Riccati equation with the matrix
//! sign function", Linear Algebra Appl. 85, sec. 3) and the stopping rule of Higham,
//! "Functions of Matrices" (SIAM 2008), sec. 5.8: stop scaling once the relative change is
//! below 1e-2, and stop when the change no longer decreases quadratically.

use faer::{Mat, MatRef};

use crate::dense::{inverse_logdet, norm1};
use crate::RiccatiError;

/// Maximum number of Newton steps.
pub(crate) const MAX_SIGN_ITER: usize = 100;

/// Optional structure kept exactly through the iteration.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Structure {
    #[allow(dead_code)]
    General,
    /// `M` is Hamiltonian of order 2n: `M = [[E, F], [G, -E']]`, F and G symmetric.
    Hamiltonian,
}

/// Restores Hamiltonian structure (averaging the two copies of each entry).
fn hamiltonise(z: &mut Mat<f64>) {
    let n = z.nrows() / 2;
    for j in 0..n {
        for i in 0..n {
            // E = Z11 and -E' = Z22
            let e = 0.5 * (z[(i, j)] - z[(n + j, n + i)]);
            z[(i, j)] = e;
            z[(n + j, n + i)] = -e;
        }
    }
    for j in 0..n {
        for i in 0..j {
            let f = 0.5 * (z[(i, n + j)] + z[(j, n + i)]);
            z[(i, n + j)] = f;
            z[(j, n + i)] = f;
            let g = 0.5 * (z[(n + i, j)] + z[(n + j, i)]);
            z[(n + i, j)] = g;
            z[(n + j, i)] = g;
        }
    }
}

/// sign(M) and the number of steps taken. A singular iterate means an eigenvalue on the
/// imaginary axis (reported as `Singular`, mapped by callers).
pub(crate) fn sign(
    m: MatRef<f64>,
    structure: Structure,
) -> Result<(Mat<f64>, usize), RiccatiError> {
    let nn = m.nrows();
    let mut z = m.to_owned();
    let mut scaling = true;
    let mut prev_change = f64::INFINITY;
    let mut finishing = false;
    let tol = (nn as f64).sqrt() * f64::EPSILON * 10.0;
    for k in 1..=MAX_SIGN_ITER {
        let (zinv, logdet) = inverse_logdet(z.as_ref(), "sign-function iterate")?;
        let c = if scaling {
            (logdet / nn as f64).exp()
        } else {
            1.0
        };
        let mut znew = Mat::from_fn(nn, nn, |i, j| 0.5 * (z[(i, j)] / c + c * zinv[(i, j)]));
        if structure == Structure::Hamiltonian {
            hamiltonise(&mut znew);
        }
        let diff = &znew - &z;
        let change = norm1(diff.as_ref()) / norm1(znew.as_ref()).max(f64::MIN_POSITIVE);
        z = znew;
        if !change.is_finite() {
            return Err(RiccatiError::Convergence {
                what: "matrix sign iteration",
                iterations: k,
            });
        }
        if change < 1e-2 {
            scaling = false;
        }
        // quadratic convergence: the step after a change of c changes by about c^2, so once
        // c^2 is below rounding one more step finishes; stagnation means rounding level.
        if finishing || change <= tol || (!scaling && change < 1e-3 && change > 0.5 * prev_change) {
            return Ok((z, k));
        }
        if !scaling && change * change <= tol {
            finishing = true;
        }
        prev_change = change;
    }
    Err(RiccatiError::Convergence {
        what: "matrix sign iteration",
        iterations: MAX_SIGN_ITER,
    })
}

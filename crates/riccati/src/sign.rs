//! The matrix sign function by the scaled Newton iteration
//! `Z_{k+1} = (Z_k / c_k + c_k Z_k^{-1}) / 2`, `Z_0 = M`
//! (Roberts 1980, "Linear model reduction and solution of the algebraic Riccati equation by use
//! of the sign function", Int. J. Control 32, eq. (10)), with Byers' determinantal scaling
//! `c_k = |det Z_k|^{1/N}` (Byers 1987, "Solving the algebraic Riccati equation with the matrix
//! sign function", Linear Algebra Appl. 85, sec. 3) and the stopping rule
//! ([`SignConvergence`]) of Higham, "Functions of Matrices" (SIAM 2008), sec. 5.8: stop
//! scaling once the relative change is below 1e-2, and stop when the change no longer
//! decreases quadratically.

use faer::{Mat, MatRef};

use crate::dense::{inverse_logdet, norm1};
use crate::RiccatiError;

/// Maximum number of Newton steps.
pub(crate) const MAX_SIGN_ITER: usize = 100;

/// The stopping rule shared by the scaled Newton sign iterations (Higham, "Functions of
/// Matrices", sec. 5.8): scaling is switched off once the relative change of a step is below
/// 1e-2; the iteration has converged when the change is below `tol = sqrt(N) eps 10` (N the
/// order of the matrix whose sign is computed), when it stagnates (no longer halves, below
/// 1e-3, without scaling), or one step after the change squared fell below `tol` (quadratic
/// convergence: the next step is at rounding level).
pub(crate) struct SignConvergence {
    tol: f64,
    scaling: bool,
    finishing: bool,
    prev: f64,
}

impl SignConvergence {
    pub(crate) fn new(order: usize) -> Self {
        Self {
            tol: (order as f64).sqrt() * f64::EPSILON * 10.0,
            scaling: true,
            finishing: false,
            prev: f64::INFINITY,
        }
    }

    /// Whether the next step is to be scaled.
    pub(crate) fn scaling(&self) -> bool {
        self.scaling
    }

    /// Records the (finite) relative change of a step; true when the iteration has converged.
    pub(crate) fn converged(&mut self, change: f64) -> bool {
        if change < 1e-2 {
            self.scaling = false;
        }
        if self.finishing
            || change <= self.tol
            || (!self.scaling && change < 1e-3 && change > 0.5 * self.prev)
        {
            return true;
        }
        if !self.scaling && change * change <= self.tol {
            self.finishing = true;
        }
        self.prev = change;
        false
    }
}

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
    let mut stop = SignConvergence::new(nn);
    for k in 1..=MAX_SIGN_ITER {
        let (zinv, logdet) = inverse_logdet(z.as_ref(), "sign-function iterate")?;
        let c = if stop.scaling() {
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
        if stop.converged(change) {
            return Ok((z, k));
        }
    }
    Err(RiccatiError::Convergence {
        what: "matrix sign iteration",
        iterations: MAX_SIGN_ITER,
    })
}

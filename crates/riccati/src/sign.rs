//! The matrix sign function by the scaled Newton iteration
//! `Z_{k+1} = (Z_k / c_k + c_k Z_k^{-1}) / 2`, `Z_0 = M`
//! (Roberts 1980, "Linear model reduction and solution of the algebraic Riccati equation by use
//! of the sign function", Int. J. Control 32, eq. (10)), with Byers' determinantal scaling
//! `c_k = |det Z_k|^{1/N}` (Byers 1987, "Solving the algebraic Riccati equation with the matrix
//! sign function", Linear Algebra Appl. 85, sec. 3) and the stopping rule
//! ([`SignConvergence`]) of Higham, "Functions of Matrices" (SIAM 2008), sec. 5.8: stop
//! scaling once the relative change is below 1e-2, and stop when the change no longer
//! decreases quadratically.

use faer::{Mat, MatRef, Par};
use plumb_dense::norm1;

use crate::dense::inverse_logdet;
use crate::RiccatiError;

/// Maximum number of Newton steps. An eigenvalue at relative distance delta from the
/// imaginary axis needs about log2(1/delta) + 7 steps (test `converges_within_the_limit_near_
/// the_axis`: 34 at 1e-8, the CARE's default axis tolerance, 46 at 1e-12), so 60 steps
/// cover every problem the CARE would accept, with room to spare. The limit matters on
/// failure: a Hamiltonian with eigenvalues on the axis keeps them there under the structured
/// iteration, which then never converges (an infeasible level of the gamma iteration), and
/// every step until the limit is an inverse spent for nothing.
pub(crate) const MAX_SIGN_ITER: usize = 60;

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

/// Step after which a sign iteration that has not converged calls its probe: well-separated
/// spectra converge in about 8-12 steps, so a longer iteration suggests eigenvalues on or near
/// the imaginary axis, which the probe can confirm directly (an eigenvalue computation costs
/// about five inverses; 44 more steps to the limit cost 44).
pub(crate) const SIGN_PROBE_STEP: usize = 16;

/// sign(M) and the number of steps taken. A singular iterate means an eigenvalue on the
/// imaginary axis (reported as `Singular`, mapped by callers). `probe` is called once, after
/// step [`SIGN_PROBE_STEP`] without convergence; an error it returns ends the iteration (a
/// caller's direct check that the iteration cannot converge).
pub(crate) fn sign(
    m: MatRef<f64>,
    structure: Structure,
    par: Par,
    mut probe: impl FnMut() -> Result<(), RiccatiError>,
) -> Result<(Mat<f64>, usize), RiccatiError> {
    let nn = m.nrows();
    let mut z = m.to_owned();
    let mut stop = SignConvergence::new(nn);
    for k in 1..=MAX_SIGN_ITER {
        let (zinv, logdet) = inverse_logdet(z.as_ref(), "sign-function iterate", par)?;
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
        if k == SIGN_PROBE_STEP {
            probe()?;
        }
    }
    Err(RiccatiError::Convergence {
        what: "matrix sign iteration",
        iterations: MAX_SIGN_ITER,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `Q diag(blocks) Q'` of order 40: complex pairs `re +- i im` spread over `spread` in
    /// modulus, one pair at relative distance `delta` from the imaginary axis.
    fn near_axis(delta: f64, spread: f64) -> Mat<f64> {
        let n = 40;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut r = || rng.random_range(-0.5..0.5);
        let q = Mat::from_fn(n, n, |_, _| r()).qr().compute_Q();
        let mut d = Mat::<f64>::zeros(n, n);
        for k in 0..n / 2 {
            let mag = spread.powf(k as f64 / (n / 2 - 1) as f64);
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let (re, im) = if k == n / 4 {
                (delta * mag, mag)
            } else {
                (0.5 * mag, 0.8 * mag)
            };
            d[(2 * k, 2 * k)] = sign * re;
            d[(2 * k + 1, 2 * k + 1)] = sign * re;
            d[(2 * k, 2 * k + 1)] = im;
            d[(2 * k + 1, 2 * k)] = -im;
        }
        &q * &d * q.transpose()
    }

    /// MAX_SIGN_ITER must leave room for every eigenvalue the CARE accepts: those at relative
    /// distance down to its axis_tol (1e-8) need about log2(1/delta) + 7 steps (the Newton map
    /// takes an eigenvalue near the axis to about delta on the real line, from where
    /// unscaled steps halve it). Here: 34 steps at 1e-8, 46 at 1e-12, spread 1e6. The limit
    /// is checked with a margin, at 1e-12, and the result is checked to be the sign.
    #[test]
    fn converges_within_the_limit_near_the_axis() {
        for spread in [1.0, 1e3, 1e6] {
            for delta in [1e-2, 1e-8, 1e-12] {
                let a = near_axis(delta, spread);
                let (w, k) = sign(a.as_ref(), Structure::General, Par::Seq, || Ok(()))
                    .unwrap_or_else(|e| panic!("delta {delta:e} spread {spread:e}: {e}"));
                assert!(k <= MAX_SIGN_ITER);
                // sign(A)^2 = I and sign(A) commutes with A
                let n = a.nrows();
                let w2 = &w * &w - Mat::<f64>::identity(n, n);
                assert!(
                    norm1(w2.as_ref()) < 1e-6,
                    "delta {delta:e}: ||W^2 - I|| too large"
                );
                let comm = &w * &a - &a * &w;
                assert!(norm1(comm.as_ref()) < 1e-6 * norm1(a.as_ref()) * norm1(w.as_ref()));
            }
        }
    }
}

//! The matrix sign function by the scaled Newton iteration
//! `Z_{k+1} = (Z_k / c_k + c_k Z_k^{-1}) / 2`, `Z_0 = M`
//! (Roberts 1980, "Linear model reduction and solution of the algebraic Riccati equation by use
//! of the sign function", Int. J. Control 32, eq. (10)), with Byers' determinantal scaling
//! `c_k = |det Z_k|^{1/N}` (Byers 1987, "Solving the algebraic Riccati equation with the matrix
//! sign function", Linear Algebra Appl. 85, sec. 3) and the stopping rule
//! ([`SignConvergence`]) of Higham, "Functions of Matrices" (SIAM 2008), sec. 5.8: stop
//! scaling once the relative change is below 1e-2, and stop when the change no longer
//! decreases quadratically.

#[cfg(test)]
use faer::MatRef;
use faer::{Mat, Par};
#[cfg(test)]
use plumb_dense::norm1;

#[cfg(test)]
use crate::dense::inverse_logdet;
use crate::sym_inverse::SymInverse;
use crate::RiccatiError;

/// Maximum number of Newton steps. An eigenvalue at relative distance delta from the
/// imaginary axis needs about log2(1/delta) + 7 steps (test `converges_within_the_limit_near_
/// the_axis`: at most 33 at 1e-8, the CARE's default axis tolerance, 45 at 1e-12), so 60 steps
/// cover every problem the CARE would accept, with room to spare. The limit matters on
/// failure: a Hamiltonian with eigenvalues on the axis keeps them there under the structured
/// iteration, which then never converges (an infeasible level of the gamma iteration), and
/// every step until the limit is an inverse spent for nothing.
pub(crate) const MAX_SIGN_ITER: usize = 60;

/// The stopping rule shared by the scaled Newton sign iterations (Higham, "Functions of
/// Matrices", sec. 5.8, eq. (5.46)): scaling is switched off once the relative change of a
/// step is below 1e-2; the iteration has converged when the change is below `tol = sqrt(N)
/// eps 10` (N the order of the matrix whose sign is computed), when it stagnates (no longer
/// halves, below 1e-3, without scaling), or as soon as the change squared is below `tol`:
/// the error of an unscaled Newton iterate is about the square of the change that produced
/// it (quadratic convergence), so that iterate is already at rounding level.
pub(crate) struct SignConvergence {
    tol: f64,
    scaling: bool,
    prev: f64,
}

impl SignConvergence {
    pub(crate) fn new(order: usize) -> Self {
        Self {
            tol: (order as f64).sqrt() * f64::EPSILON * 10.0,
            scaling: true,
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
        if change <= self.tol
            || (!self.scaling
                && (change * change <= self.tol || (change < 1e-3 && change > 0.5 * self.prev)))
        {
            return true;
        }
        self.prev = change;
        false
    }
}

/// Step after which a sign iteration that has not converged calls its probe: well-separated
/// spectra converge in about 8-12 steps, so a longer iteration suggests eigenvalues on or near
/// the imaginary axis, which the probe can confirm directly (an eigenvalue computation costs
/// about five inverses; 44 more steps to the limit cost 44).
pub(crate) const SIGN_PROBE_STEP: usize = 16;

/// sign(M) of a general M and the number of steps taken: the unstructured iteration, the
/// tests' second algorithm for [`sign_hamiltonian_symmetric`]. A singular iterate means an
/// eigenvalue on the imaginary axis (reported as `Singular`).
#[cfg(test)]
pub(crate) fn sign(m: MatRef<f64>, par: Par) -> Result<(Mat<f64>, usize), RiccatiError> {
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
        let znew = Mat::from_fn(nn, nn, |i, j| 0.5 * (z[(i, j)] / c + c * zinv[(i, j)]));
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

/// The structured sign iteration of a Hamiltonian H of order N = 2n on the symmetric
/// `Y = J H`, `J = [[0, I], [-I, 0]]`: `Z_{k+1} = (Z_k / c + c Z_k^-1) / 2` becomes
/// `Y_{k+1} = (Y_k / c + c J Y_k^-1 J) / 2`, which keeps Y exactly symmetric and needs only
/// the inverse of a symmetric indefinite matrix ([`SymInverse`], about half the flops of a
/// general inverse) per step (Byers 1987, who proposes the iteration on `J H`). `|det Z| =
/// |det Y|` gives Byers' scaling and `||Z||_1 = ||Y||_1` the same stopping rule as [`sign`].
/// Returns `Y_k -> J sign(H)` and the steps taken. A singular iterate means an eigenvalue on
/// the imaginary axis (reported as `Singular`, mapped by callers). `probe` is called once,
/// after step [`SIGN_PROBE_STEP`] without convergence; an error it returns ends the iteration
/// (a caller's direct check that the iteration cannot converge).
pub(crate) fn sign_hamiltonian_symmetric(
    y0: Mat<f64>,
    par: Par,
    mut probe: impl FnMut() -> Result<(), RiccatiError>,
) -> Result<(Mat<f64>, usize), RiccatiError> {
    let nn = y0.nrows();
    let n = nn / 2;
    let mut y = y0;
    let mut ynew = Mat::<f64>::zeros(nn, nn);
    let mut inv = SymInverse::new(nn, par);
    let mut stop = SignConvergence::new(nn);
    // J M J = [[-M22, M21], [M12, -M11]]: entry (i, j) is -+M(s(i), s(j)), s(i) = i +- n,
    // minus within the diagonal blocks; with M = P' S P that is -+S(p(s(i)), p(s(j)))
    let swap = |i: usize| if i < n { i + n } else { i - n };
    let mut rows = vec![0usize; nn];
    for k in 1..=MAX_SIGN_ITER {
        let logdet = inv.invert(y.as_ref(), "sign-function iterate")?;
        let c = if stop.scaling() {
            (logdet / nn as f64).exp()
        } else {
            1.0
        };
        let (s, p) = inv.factors();
        for (i, r) in rows.iter_mut().enumerate() {
            *r = p[swap(i)];
        }
        let (half_c, half_over_c) = (0.5 * c, 0.5 / c);
        let mut diff_norm = 0.0f64;
        let mut new_norm = 0.0f64;
        for j in 0..nn {
            let scol = s.col(rows[j]).try_as_col_major().expect("contiguous");
            let scol = scol.as_slice();
            let yc = y.col_as_slice(j);
            let yn = ynew.col_as_slice_mut(j);
            let f_upper = if j < n { -half_c } else { half_c };
            let mut dcol = 0.0;
            let mut ncol = 0.0;
            for (range, f) in [(0..n, f_upper), (n..nn, -f_upper)] {
                for ((v, &yo), &r) in yn[range.clone()]
                    .iter_mut()
                    .zip(&yc[range.clone()])
                    .zip(&rows[range])
                {
                    let x = half_over_c * yo + f * scol[r];
                    dcol += (x - yo).abs();
                    ncol += x.abs();
                    *v = x;
                }
            }
            diff_norm = diff_norm.max(dcol);
            new_norm = new_norm.max(ncol);
        }
        std::mem::swap(&mut y, &mut ynew);
        let change = diff_norm / new_norm.max(f64::MIN_POSITIVE);
        if !change.is_finite() {
            return Err(RiccatiError::Convergence {
                what: "matrix sign iteration",
                iterations: k,
            });
        }
        if stop.converged(change) {
            return Ok((y, k));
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
    /// unscaled steps halve it). Here: 30-33 steps at 1e-8, 42-45 at 1e-12, spreads 1 to 1e6.
    /// Asserted: that model (plus one step), a margin of 20 steps under the limit at 1e-8 and
    /// of 10 at 1e-12, and that the result is the sign.
    #[test]
    fn converges_within_the_limit_near_the_axis() {
        for spread in [1.0, 1e3, 1e6] {
            for delta in [1e-2, 1e-8, 1e-12] {
                let a = near_axis(delta, spread);
                let (w, k) = sign(a.as_ref(), Par::Seq)
                    .unwrap_or_else(|e| panic!("delta {delta:e} spread {spread:e}: {e}"));
                // the step count of the model, log2(1/delta) + 7 (seen up to 0.4 over it, at
                // delta 1e-2), with one step to spare
                let model = (1.0 / delta).log2() + 7.0;
                assert!(
                    (k as f64) <= model + 1.0,
                    "delta {delta:e} spread {spread:e}: {k} steps, the model {model:.1}"
                );
                // the margin of MAX_SIGN_ITER at the CARE's axis tolerance (seen 27 steps to
                // spare: 33 of 60) and beyond it
                if delta >= 1e-8 {
                    assert!(k + 20 <= MAX_SIGN_ITER, "delta {delta:e}: {k} steps");
                }
                assert!(k + 10 <= MAX_SIGN_ITER, "delta {delta:e}: {k} steps");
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

    /// The structured iteration on `J H` against the general one on H (a second algorithm):
    /// `J^-1 Y` equals sign(H) for random Hamiltonians with indefinite G and Q, from the
    /// scalar kernels to faer's blocked ones, and is an involution commuting with H.
    #[test]
    fn structured_matches_general_on_hamiltonians() {
        for (seed, n) in [1usize, 3, 10, 40, 70].into_iter().enumerate() {
            let mut rng = ChaCha8Rng::seed_from_u64(seed as u64 + 11);
            let mut r = move || rng.random_range(-1.0..1.0);
            // E about -2 I + O(1), F, G small: no eigenvalue near the imaginary axis
            let sc = 1.0 / (n as f64).sqrt();
            let e = Mat::from_fn(n, n, |i, j| sc * r() - if i == j { 2.0 } else { 0.0 });
            let f0 = Mat::from_fn(n, n, |_, _| 0.3 * sc * r());
            let g0 = Mat::from_fn(n, n, |_, _| 0.3 * sc * r());
            let f = Mat::from_fn(n, n, |i, j| f0[(i, j)] + f0[(j, i)]);
            let g = Mat::from_fn(n, n, |i, j| g0[(i, j)] + g0[(j, i)]);
            // H = [[E, F], [G, -E']], J H = [[G, -E'], [-E, -F]]
            let h = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
                (true, true) => e[(i, j)],
                (true, false) => f[(i, j - n)],
                (false, true) => g[(i - n, j)],
                (false, false) => -e[(j - n, i - n)],
            });
            let jh = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
                (true, true) => g[(i, j)],
                (true, false) => -e[(j - n, i)],
                (false, true) => -e[(i - n, j)],
                (false, false) => -f[(i - n, j - n)],
            });
            let (w, _) = sign(h.as_ref(), Par::Seq).unwrap();
            let (y, _) = sign_hamiltonian_symmetric(jh, Par::Seq, || Ok(())).unwrap();
            // J^-1 Y = [[-Y21, -Y22], [Y11, Y12]]
            let ws = Mat::from_fn(2 * n, 2 * n, |i, j| {
                if i < n {
                    -y[(i + n, j)]
                } else {
                    y[(i - n, j)]
                }
            });
            let nn = 2 * n;
            let diff = norm1((&ws - &w).as_ref()) / norm1(w.as_ref());
            assert!(
                diff < 1e-10,
                "n {n}: structured and general differ by {diff:e}"
            );
            let w2 = &ws * &ws - Mat::<f64>::identity(nn, nn);
            assert!(norm1(w2.as_ref()) < 1e-9, "n {n}: W^2 != I");
            let comm = &ws * &h - &h * &ws;
            assert!(norm1(comm.as_ref()) < 1e-9 * norm1(h.as_ref()) * norm1(ws.as_ref()));
        }
    }
}

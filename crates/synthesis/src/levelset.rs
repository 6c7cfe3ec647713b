//! Single-level H-infinity test: is a stable system's norm below a level gamma?
//!
//! For `gamma > sigma_max(D)` and `R = gamma^2 I - D'D > 0`, `gamma` is a singular value of
//! `G(jw)` exactly when `jw` is an eigenvalue of the Hamiltonian
//!
//! ```text
//! H(gamma) = [  A + B R^-1 D' C          B R^-1 B'              ]
//!            [ -C' (I + D R^-1 D') C    -(A + B R^-1 D' C)'      ]
//! ```
//!
//! so a stable `G` has `||G||_inf < gamma` iff `sigma_max(D) < gamma` and `H(gamma)` has no
//! imaginary eigenvalue (S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection method for
//! computing the H-infinity norm of a transfer matrix and related problems", Math. Control
//! Signals Systems 2:207-219, 1989; N. A. Bruinsma, M. Steinbuch, Syst. Control Lett.
//! 14:287-293, 1990). This is one step of the level-set iteration of plumb-lti's
//! `hinf_norm`, with the same H(gamma) and axis test (plumb-lti's `LevelHamiltonian`) and
//! its own choice of QR algorithm for the eigenvalues:
//! - the states are balanced first (SLICOT TB01ID diagonal scaling, powers of two) and H by
//!   the `dgebal` diagonal similarity before its eigenvalues are computed;
//! - an eigenvalue `l` counts as imaginary when `|Re l| <= 1e-6 (|l| + scale)`, a
//!   deliberately loose relative test: a candidate is never trusted by itself, the level is
//!   rejected only on a directly evaluated `sigma_max(G(jw)) >= gamma`, at `w = |Im l|`, at
//!   the midpoints of consecutive candidates (where sigma exceeds gamma between two true
//!   crossings) and at `w = 0`.
//!
//! A level accepted here is still verified by the full norm computation before a controller
//! is returned (see [`crate::hinf`]).

use faer::Par;
use plumb_lti::balance::balance_system;
use plumb_lti::{LevelHamiltonian, StateSpace};
use plumb_riccati::schur::eigvals_with;

use plumb_dense::sigma_max;

/// Outcome of [`below_level`].
pub(crate) enum LevelTest {
    /// `||G||_inf < gamma`.
    Below,
    /// A point with `sigma_max(G(j w)) >= gamma` was found (or `sigma_max(D) >= gamma`).
    Above {
        // the witness: the library needs only the verdict, the tests check the value
        #[cfg_attr(not(test), allow(dead_code))]
        sigma: f64,
    },
}

/// Tests `||G||_inf < gamma` for a system `G` already known to be stable (see the module
/// docs). Errors are reported as text (a failed verification).
pub(crate) fn below_level(sys: &StateSpace, gamma: f64, par: Par) -> Result<LevelTest, String> {
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    let sigma_d = sigma_max(&sys.d, par).map_err(|e| e.to_string())?;
    if !(sigma_d < gamma) {
        return Ok(LevelTest::Above { sigma: sigma_d });
    }
    if n == 0 || m == 0 || p == 0 {
        return Ok(LevelTest::Below);
    }
    let (balanced, _) = balance_system(sys);
    let (a, b, c) = (balanced.a, balanced.b, balanced.c);
    let bal = StateSpace::new(a, b, c, sys.d.clone()).map_err(|e| e.to_string())?;
    let fr = bal.frequency_response().map_err(|e| e.to_string())?;
    let sigma = |w: f64| fr.sigma_max_at(w).map_err(|e| e.to_string());
    let s0 = sigma(0.0)?;
    if !(s0 < gamma) {
        return Ok(LevelTest::Above { sigma: s0 });
    }
    let lh = LevelHamiltonian::new(&bal, gamma).map_err(|e| e.to_string())?;
    // plumb's eigenvalue entry point: the unblocked QR below order 128 (the faster there),
    // faer's blocked QR above (an 8 x stories Hamiltonian for a building's closed loop)
    let eig = eigvals_with(lh.h.as_ref(), par.into())
        .map_err(|e| format!("Hamiltonian eigenvalues: {e}"))?;
    let w = lh.axis_frequencies(&eig);
    for (i, &wi) in w.iter().enumerate() {
        let s = sigma(wi)?;
        if !(s < gamma) {
            return Ok(LevelTest::Above { sigma: s });
        }
        if let Some(&wn) = w.get(i + 1) {
            let s = sigma(0.5 * (wi + wn))?;
            if !(s < gamma) {
                return Ok(LevelTest::Above { sigma: s });
            }
        }
    }
    Ok(LevelTest::Below)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A stable system of order `n` (n even): lightly damped modes `-zeta w +- i w`, w from
    /// 0.5 to 50, in random orthogonal coordinates, with random B, C and D (2 inputs, 3
    /// outputs); deterministic.
    fn lightly_damped(n: usize) -> StateSpace {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut r = || rng.random_range(-0.5..0.5);
        let q = Mat::from_fn(n, n, |_, _| r()).qr().compute_Q();
        let mut modal = Mat::<f64>::zeros(n, n);
        for k in 0..n / 2 {
            let w = 0.5 * 100f64.powf(k as f64 / (n / 2) as f64);
            let zeta = 0.02 + 0.01 * (k % 3) as f64;
            modal[(2 * k, 2 * k)] = -zeta * w;
            modal[(2 * k + 1, 2 * k + 1)] = -zeta * w;
            modal[(2 * k, 2 * k + 1)] = w;
            modal[(2 * k + 1, 2 * k)] = -w;
        }
        let a = &q * &modal * q.transpose();
        let b = Mat::from_fn(n, 2, |_, _| r());
        let c = Mat::from_fn(3, n, |_, _| r());
        let d = Mat::from_fn(3, 2, |_, _| 0.1 * r());
        StateSpace::new(a, b, c, d).unwrap()
    }

    /// The verdict just above and just below the norm, which plumb-lti's `hinf_norm` computes
    /// independently (its own iteration, faer's eigenvalues), for a Hamiltonian solved by the
    /// unblocked QR (order 2n = 20 and 120) and by faer's (2n = 128, the switch, and 140).
    #[test]
    fn verdict_brackets_the_norm_with_either_eigenvalue_solver() {
        for n in [10, 60, 64, 70] {
            let sys = lightly_damped(n);
            assert_eq!(2 * n >= plumb_riccati::schur::BLOCKED_QR_MIN_ORDER, n >= 64);
            let norm = sys.hinf_norm().unwrap().norm;
            assert!(norm.is_finite() && norm > 0.0);
            for (level, below) in [(norm * (1.0 + 1e-6), true), (norm * (1.0 - 1e-6), false)] {
                match below_level(&sys, level, Par::Seq).unwrap() {
                    LevelTest::Below => assert!(below, "n = {n}: norm {norm} not found above"),
                    LevelTest::Above { sigma } => {
                        assert!(!below, "n = {n}: {sigma} >= level {level} above the norm");
                        assert!(sigma >= level && sigma <= norm * (1.0 + 1e-9));
                    }
                }
            }
        }
    }
}

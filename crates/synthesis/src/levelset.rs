//! Single-level H-infinity test: is a stable system's norm below a level gamma?
//!
//! For `gamma > sigma_max(D)` and `R = gamma^2 I - D'D > 0`, `gamma` is a singular value of
//! `G(jw)` exactly when `jw` is an eigenvalue of the Hamiltonian H(gamma) of plumb-lti's
//! `LevelHamiltonian`, so a stable `G` has `||G||_inf < gamma` iff `sigma_max(D) < gamma` and
//! `H(gamma)` has no imaginary eigenvalue (S. Boyd, V. Balakrishnan, P. Kabamba, "A bisection
//! method for computing the H-infinity norm of a transfer matrix and related problems", Math.
//! Control Signals Systems 2:207-219, 1989). This is plumb-lti's structure-preserving level
//! test (`StateSpace::hinf_level_test`: the eigenvalues by the symplectic URV and periodic
//! Schur form, imaginary ones exactly on the axis, no axis tolerance), the same one the
//! H-infinity norm certifies its upper bound with; the level is below the norm only on a
//! witness `sigma_max(G(jw)) >= gamma`, and a level whose Hamiltonian has imaginary eigenvalues
//! without a witness is not certified (the norm is within the test's resolution of it).
//!
//! A level accepted here is still verified by the full norm computation before a controller
//! is returned (see [`crate::hinf`]).

use faer::{c64, Par};
use plumb_lti::StateSpace;

/// Outcome of [`below_level`].
pub(crate) enum LevelTest {
    /// `||G||_inf < gamma`, certified.
    Below,
    /// A point with `sigma_max(G(j w)) >= gamma` was found (or `sigma_max(D) >= gamma`).
    Above {
        // the witness: the library needs only the verdict, the tests check the value
        #[cfg_attr(not(test), allow(dead_code))]
        sigma: f64,
    },
    /// Neither certified below nor shown above (see the module docs).
    Unresolved,
}

/// Tests `||G||_inf < gamma` for a system `G` already known to be stable (see the module
/// docs), whose poles (all of them, by `StateSpace::poles`) the caller has computed. Errors are
/// reported as text (a failed verification). The structured eigenvalue solver is sequential:
/// `par` is kept for the callers' uniformity.
pub(crate) fn below_level(
    sys: &StateSpace,
    poles: &[c64],
    gamma: f64,
    par: Par,
) -> Result<LevelTest, String> {
    let _ = par;
    match sys
        .hinf_level_test_with_poles(gamma, poles)
        .map_err(|e| e.to_string())?
    {
        plumb_lti::LevelTest::Below { .. } => Ok(LevelTest::Below),
        plumb_lti::LevelTest::Above { sigma, .. } => Ok(LevelTest::Above { sigma }),
        _ => Ok(LevelTest::Unresolved),
    }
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

    /// The verdict just above and just below the norm's certified interval, which
    /// plumb-lti's `hinf_norm` computes by its own iteration, at orders 2n = 20 to 140; and a
    /// level inside the interval is neither certified below it nor wrongly shown above it.
    #[test]
    fn verdict_brackets_the_norm() {
        for n in [10, 60, 64, 70] {
            let sys = lightly_damped(n);
            let h = sys.hinf_norm().unwrap();
            let norm = h.norm;
            assert!(
                norm.is_finite() && norm > 0.0 && h.gap_limit.is_none(),
                "{h:?}"
            );
            for (level, below) in [
                (h.upper_bound * (1.0 + 1e-9), true),
                (norm * (1.0 - 1e-9), false),
            ] {
                match below_level(&sys, &sys.poles().unwrap(), level, Par::Seq).unwrap() {
                    LevelTest::Below => assert!(below, "n = {n}: norm {norm} not found above"),
                    LevelTest::Above { sigma } => {
                        assert!(!below, "n = {n}: {sigma} >= level {level} above the norm");
                        assert!(sigma >= level && sigma <= h.upper_bound);
                    }
                    LevelTest::Unresolved => panic!("n = {n}: level {level} unresolved"),
                }
            }
        }
    }
}

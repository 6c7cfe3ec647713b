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
//! `hinf_norm`, whose helpers are private, so the test is written here with the same
//! numerical measures:
//! - the states are balanced first (SLICOT TB01ID diagonal scaling, powers of two) and H by
//!   the `dgebal` diagonal similarity before its eigenvalues are computed;
//! - an eigenvalue `l` counts as imaginary when `|Re l| <= AXIS_TOL (|l| + scale)`, a
//!   deliberately loose relative test: a candidate is never trusted by itself, the level is
//!   rejected only on a directly evaluated `sigma_max(G(jw)) >= gamma`, at `w = |Im l|`, at
//!   the midpoints of consecutive candidates (where sigma exceeds gamma between two true
//!   crossings) and at `w = 0`.
//!
//! A level accepted here is still verified by the full norm computation before a controller
//! is returned (see [`crate::hinf`]).

use faer::linalg::solvers::Solve;
use faer::Mat;
use plumb_lti::balance::{balance_matrix, balance_system};
use plumb_lti::StateSpace;
use plumb_riccati::schur::real_schur;

use crate::linalg::{all_finite, eye, mul, sigma_max, t};

/// Relative tolerance of the imaginary-axis test (as plumb-lti's `hinf_norm`).
const AXIS_TOL: f64 = 1e-6;

/// Outcome of [`below_level`].
pub(crate) enum LevelTest {
    /// `||G||_inf < gamma`.
    Below,
    /// A point with `sigma_max(G(j w)) >= gamma` was found (or `sigma_max(D) >= gamma`).
    Above { sigma: f64 },
}

/// Tests `||G||_inf < gamma` for a system `G` already known to be stable (see the module
/// docs). Errors are reported as text (a failed verification).
pub(crate) fn below_level(sys: &StateSpace, gamma: f64) -> Result<LevelTest, String> {
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    let sigma_d = sigma_max(&sys.d).map_err(|e| e.to_string())?;
    if !(sigma_d < gamma) {
        return Ok(LevelTest::Above { sigma: sigma_d });
    }
    if n == 0 || m == 0 || p == 0 {
        return Ok(LevelTest::Below);
    }
    let (balanced, _) = balance_system(sys);
    let (a, b, c) = (balanced.a, balanced.b, balanced.c);
    let bal = StateSpace::new(a, b, c, sys.d.clone()).map_err(|e| e.to_string())?;
    let sigma = |w: f64| bal.sigma_max_at(w).map_err(|e| e.to_string());
    let s0 = sigma(0.0)?;
    if !(s0 < gamma) {
        return Ok(LevelTest::Above { sigma: s0 });
    }
    let (a, b, c, d) = (&bal.a, &bal.b, &bal.c, &bal.d);
    // R = gamma^2 I - D'D > 0 since sigma_max(D) < gamma.
    let mut r = scale_neg(&mul(&t(d), d));
    for i in 0..m {
        r[(i, i)] += gamma * gamma;
    }
    let lu = r.partial_piv_lu();
    let rdc = lu.solve(&mul(&t(d), c)); // R^-1 D'C
    let rbt = lu.solve(t(b)); // R^-1 B'
    let rdt = lu.solve(t(d)); // R^-1 D'
    let ah = a + mul(b, &rdc);
    let g = mul(b, &rbt);
    let inner = eye(p) + mul(d, &rdt);
    let q = mul(&mul(&t(c), &inner), c);
    let mut h = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => ah[(i, j)],
        (true, false) => g[(i, j - n)],
        (false, true) => -q[(i - n, j)],
        (false, false) => -ah[(j - n, i - n)],
    });
    if !all_finite(&h) {
        return Err(format!("Hamiltonian at gamma = {gamma:e} is not finite"));
    }
    let _ = balance_matrix(&mut h);
    let norm1 = (0..2 * n)
        .map(|j| (0..2 * n).map(|i| h[(i, j)].abs()).sum::<f64>())
        .fold(0.0, f64::max);
    let scale = 1e-3 * norm1 / (2 * n) as f64;
    // plumb-riccati's double-shift QR (LAPACK dlahqr) is several times faster than faer's
    // `eigenvalues` at these sizes (measured on the seed closed loop, 2n = 40).
    let eig = real_schur(h.as_ref())
        .map_err(|e| format!("Hamiltonian eigenvalues: {e}"))?
        .eigenvalues();
    let mut w: Vec<f64> = eig
        .iter()
        .filter(|l| l.im >= 0.0 && l.re.abs() <= AXIS_TOL * (l.norm() + scale))
        .map(|l| l.im)
        .collect();
    w.sort_by(f64::total_cmp);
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

fn scale_neg(a: &Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| -a[(i, j)])
}

#![allow(dead_code)]
pub mod oracle;
pub mod paper;
pub mod random;
pub mod seed;

use faer::Mat;
use plumb_lti::{HinfNorm, StateSpace};

/// Builds a generalised plant from its blocks.
#[allow(clippy::too_many_arguments)]
pub fn plant(
    a: Mat<f64>,
    b1: Mat<f64>,
    b2: Mat<f64>,
    c1: Mat<f64>,
    c2: Mat<f64>,
    d11: Mat<f64>,
    d12: Mat<f64>,
    d21: Mat<f64>,
    d22: Mat<f64>,
) -> StateSpace {
    plumb_lti::Partitioned {
        a,
        b1,
        b2,
        c1,
        c2,
        d11,
        d12,
        d21,
        d22,
    }
    .to_state_space()
    .unwrap()
}

pub fn m(rows: usize, cols: usize, v: &[f64]) -> Mat<f64> {
    assert_eq!(v.len(), rows * cols);
    Mat::from_fn(rows, cols, |i, j| v[i * cols + j])
}

/// How far the reference's swept norm (a lower bound of the norm) may exceed a level that
/// hinfsyn certified (its closed loop's certified upper bound at most gamma, `norm_slack` 0):
/// the sweep's own rounding, beyond twice the evaluation spread (see [`check_controller`]);
/// seen up to 1e-14 on the seed designs, 100x that.
pub const SWEEP_ROUNDING: f64 = 1e-12;

/// How far plumb's `achieved_norm` may lie below the swept norm (relative), beyond the
/// evaluation spread below: seen up to 8.8e-9 on the nearly flat closed loops at gamma_opt
/// of the seed designs (where plumb-lti's `hinf_norm` misses the peak by more than its stated
/// 1e-9), 2x that.
pub const ACHIEVED_BELOW_SWEEP: f64 = 2e-8;

/// How far plumb's `achieved_norm` may lie above the swept norm (relative), beyond the
/// evaluation spread below: seen up to 7.5e-14 on the conditioned seed designs (the sweep is
/// a lower bound; plumb's norm is within its tolerance of the peak), 100x that.
pub const ACHIEVED_ABOVE_SWEEP: f64 = 1e-11;

/// The reference's closed-loop check (tests/common/oracle.rs, nalgebra only): stable by
/// nalgebra's eigenvalues, and the swept H-infinity norm (a lower bound; infinite when
/// unstable).
pub fn closed_loop_norm(p: &StateSpace, k: &StateSpace, nmeas: usize, ncon: usize) -> (bool, f64) {
    let (stable, peak) = oracle::closed_loop_check(p, k, nmeas, ncon);
    (stable, peak.norm)
}

/// The relative difference of the reference's two routes to the closed loop's response (the
/// state-space loop and the frequency-domain LFT) at the frequencies `ws`: how much rounding
/// the loop itself amplifies (seen: 7e-7 on a random plant whose controller has a pole at 6e7
/// rad/s; 1e-12 on the seed designs).
fn evaluation_spread(
    p: &StateSpace,
    k: &StateSpace,
    (nmeas, ncon): (usize, usize),
    cl: &oracle::Sys,
    ws: &[f64],
) -> f64 {
    ws.iter()
        .copied()
        .filter(|w| w.is_finite())
        // at a pole of the plant (the frequency-domain route's) the spread is not measured
        .filter_map(|w| {
            let ss = oracle::sigma_max(cl, w);
            let fd = oracle::lft_response(p, k, nmeas, ncon, w)?
                .singular_values()
                .max();
            Some((ss / fd - 1.0).abs())
        })
        .fold(0.0, f64::max)
}

/// A controller of level `gamma` against the reference: its closed loop with `p` (built by
/// the reference) is stable by nalgebra's eigenvalues and its swept norm is at most `gamma`
/// within [`SWEEP_ROUNDING`] and twice the evaluation spread at the swept peak. Returns the
/// swept peak.
pub fn check_level(
    what: &str,
    p: &StateSpace,
    k: &StateSpace,
    dims: (usize, usize),
    gamma: f64,
) -> oracle::Peak {
    let (nmeas, ncon) = dims;
    let cl = oracle::closed_loop(p, k, nmeas, ncon);
    let max_re = oracle::max_real_pole(&cl.a);
    assert!(
        max_re < 0.0,
        "{what}: closed loop unstable (nalgebra's eigenvalues: largest real part {max_re:e})"
    );
    let peak = oracle::hinf_sweep(&cl);
    let spread = evaluation_spread(p, k, dims, &cl, &[peak.frequency]);
    assert!(
        peak.norm <= gamma * (1.0 + SWEEP_ROUNDING + 2.0 * spread),
        "{what}: swept norm {} at {} rad/s above gamma {gamma} ({:+.2e}; evaluation spread {spread:.1e})",
        peak.norm,
        peak.frequency,
        peak.norm / gamma - 1.0
    );
    peak
}

/// [`check_level`]; the interval hinfsyn reported for the closed loop (`achieved`) has its
/// certified upper bound at most `gamma` and above its attained lower bound; and that lower
/// bound (`achieved.norm`, at `peak_frequency`) equals the swept norm within
/// [`ACHIEVED_BELOW_SWEEP`] below and [`ACHIEVED_ABOVE_SWEEP`] above, each widened by twice
/// the evaluation spread at the two peak frequencies. Returns the swept norm.
pub fn check_controller(
    what: &str,
    p: &StateSpace,
    k: &StateSpace,
    dims: (usize, usize),
    gamma: f64,
    achieved: &HinfNorm,
) -> f64 {
    let (nmeas, ncon) = dims;
    assert!(
        achieved.norm <= achieved.upper_bound && achieved.upper_bound <= gamma,
        "{what}: certified interval [{}, {}] not below gamma {gamma}",
        achieved.norm,
        achieved.upper_bound
    );
    let peak = check_level(what, p, k, dims, gamma);
    let cl = oracle::closed_loop(p, k, nmeas, ncon);
    let spread = evaluation_spread(p, k, dims, &cl, &[peak.frequency, achieved.peak_frequency]);
    let rel = achieved.norm / peak.norm - 1.0;
    let (below, above) = (
        ACHIEVED_BELOW_SWEEP + 2.0 * spread,
        ACHIEVED_ABOVE_SWEEP + 2.0 * spread,
    );
    assert!(
        (-below..=above).contains(&rel),
        "{what}: achieved_norm {} at {} rad/s against the swept {} at {} rad/s ({rel:+.2e}; evaluation spread {spread:.1e})",
        achieved.norm,
        achieved.peak_frequency,
        peak.norm,
        peak.frequency
    );
    peak.norm
}

/// The optimum of the DGKF conditions computed by the reference (nalgebra), bisected to
/// `rel_tol` from `(lo, hi)`: `(highest level failing, lowest level meeting them)`.
pub fn reference_gamma_opt(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    lo: f64,
    hi: f64,
    rel_tol: f64,
) -> (f64, f64) {
    oracle::dgkf_gamma_opt(&oracle::blocks(p, nmeas, ncon), lo, hi, rel_tol)
}

/// Whether the reference's DGKF conditions hold at `gamma`.
pub fn reference_feasible(p: &StateSpace, nmeas: usize, ncon: usize, gamma: f64) -> bool {
    oracle::dgkf(&oracle::blocks(p, nmeas, ncon), gamma).feasible
}

/// x' = a x + w1 + u, z = [x; u], y = x + w2. X = Y = (a + sqrt(a^2 + b))/b with
/// b = 1 - gamma^-2 (gamma > 1), and rho(XY) < gamma^2 iff a + sqrt(a^2 + b) < gamma b.
/// For a = 0: gamma_opt = sqrt(2). (Valid for a >= 0, where no gamma <= 1 is feasible.)
pub fn scalar_output_plant(a: f64) -> plumb_lti::StateSpace {
    plant(
        m(1, 1, &[a]),
        m(1, 2, &[1.0, 0.0]),
        m(1, 1, &[1.0]),
        m(2, 1, &[1.0, 0.0]),
        m(1, 1, &[1.0]),
        Mat::zeros(2, 2),
        m(2, 1, &[0.0, 1.0]),
        m(1, 2, &[0.0, 1.0]),
        Mat::zeros(1, 1),
    )
}

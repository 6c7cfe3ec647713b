#![allow(dead_code)]
pub mod paper;
pub mod seed;

use faer::Mat;
use plumb_lti::StateSpace;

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

/// Independent closed-loop check: stable and H-infinity norm.
pub fn closed_loop_norm(p: &StateSpace, k: &StateSpace, nmeas: usize, ncon: usize) -> (bool, f64) {
    let cl = p.lft_lower(k, nmeas, ncon).unwrap();
    let stable = cl.is_stable().unwrap();
    let norm = if stable {
        cl.hinf_norm().unwrap().norm
    } else {
        f64::INFINITY
    };
    (stable, norm)
}

/// gamma_opt by plain log bisection over fixed-level syntheses (the gamma search plumb used
/// before its margin-driven one), between an infeasible `lo` and a feasible `hi`, to
/// `hi / lo <= 1 + rel_tol`; returns the feasible end. A level counts as feasible when its
/// Riccati conditions hold (ZDG Thm 17.1: monotone in gamma), whether or not its computed
/// controller's closed loop then certifies the level itself (near the optimum it may exceed it
/// by 1e-6 relative, and a bisection on that verdict wanders).
pub fn bisection_gamma_opt(
    p: &StateSpace,
    nmeas: usize,
    ncon: usize,
    lo: f64,
    hi: f64,
    rel_tol: f64,
) -> f64 {
    use plumb_synthesis::{hinfsyn, HinfOptions, LevelFailure, SynthesisError};
    let feasible = |g: f64| match hinfsyn(p, nmeas, ncon, &HinfOptions::fixed(g)) {
        Ok(_) => true,
        Err(SynthesisError::Infeasible { diagnostics, .. }) => {
            matches!(
                diagnostics.failure,
                Some(LevelFailure::NormAboveGamma { .. })
            )
        }
        Err(_) => false,
    };
    log_bisection(lo, hi, rel_tol, feasible)
}

/// Log bisection of a level test that fails at `lo` and holds at `hi`, to
/// `hi / lo <= 1 + rel_tol`; returns the end where it holds.
pub fn log_bisection(mut lo: f64, mut hi: f64, rel_tol: f64, holds: impl Fn(f64) -> bool) -> f64 {
    assert!(
        !holds(lo),
        "bisection: the test holds at the lower end {lo}"
    );
    assert!(holds(hi), "bisection: the test fails at the upper end {hi}");
    while hi / lo > 1.0 + rel_tol {
        let mid = (lo * hi).sqrt();
        if holds(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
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

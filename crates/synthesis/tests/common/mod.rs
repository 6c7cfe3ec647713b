#![allow(dead_code)]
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

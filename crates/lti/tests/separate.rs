//! The additive split by poles (stabsep, freqsep) against the original frequency response and
//! the residualisation of fast modes against a closed form.

mod common;

use common::*;
use faer::{c64, Mat};
use plumb_lti::{LtiError, StateSpace};

/// `max |G1(s) + G2(s) - G(s)| / max |G(s)|` over a few points s.
fn sum_error(g: &StateSpace, g1: &StateSpace, g2: &StateSpace) -> f64 {
    let mut worst: f64 = 0.0;
    for s in [
        c64::new(0.3, 0.0),
        c64::new(0.0, 0.7),
        c64::new(-0.2, 3.0),
        c64::new(1.5, -20.0),
    ] {
        let h = g.eval_s(s).unwrap();
        let h1 = g1.eval_s(s).unwrap();
        let h2 = g2.eval_s(s).unwrap();
        let mut num: f64 = 0.0;
        let mut den: f64 = 0.0;
        for i in 0..h.nrows() {
            for j in 0..h.ncols() {
                num = num.max((h1[(i, j)] + h2[(i, j)] - h[(i, j)]).norm());
                den = den.max(h[(i, j)].norm());
            }
        }
        worst = worst.max(num / den);
    }
    worst
}

/// A random system with poles of both signs: a random matrix has eigenvalues on both sides.
fn mixed(seed: u64, n: usize, m: usize, p: usize) -> StateSpace {
    let mut r = rng(seed);
    StateSpace::new(
        random_mat(&mut r, n, n),
        random_mat(&mut r, n, m),
        random_mat(&mut r, p, n),
        random_mat(&mut r, p, m),
    )
    .unwrap()
}

#[test]
fn stabsep_parts_add_up_and_split_the_poles() {
    for seed in 0..6 {
        let g = mixed(seed, 9, 2, 3);
        let n_stable = to_na(&g.a)
            .complex_eigenvalues()
            .iter()
            .filter(|l| l.re < 0.0)
            .count();
        let sep = g.stabsep().unwrap();
        assert_eq!(sep.selected.nstates(), n_stable, "seed {seed}");
        assert_eq!(sep.rest.nstates(), 9 - n_stable);
        assert!(sep.selected.poles().unwrap().iter().all(|z| z.re < 0.0));
        assert!(sep.rest.poles().unwrap().iter().all(|z| z.re >= 0.0));
        assert_eq!(sep.rest.d.norm_max(), 0.0);
        let e = sum_error(&g, &sep.selected, &sep.rest);
        assert!(e < 1e-11, "seed {seed}: G1 + G2 differs from G by {e:e}");
        assert_eq!(sep.selected.input_names, g.input_names);
    }
}

#[test]
fn freqsep_splits_by_modulus() {
    // poles -1, -2 +- 3j, -50, +80, -400 +- 300j hidden by a random similarity
    let mut r = rng(3);
    let blocks = Mat::from_fn(7, 7, |i, j| match (i, j) {
        (0, 0) => -1.0,
        (1, 1) | (2, 2) => -2.0,
        (1, 2) => 3.0,
        (2, 1) => -3.0,
        (3, 3) => -50.0,
        (4, 4) => 80.0,
        (5, 5) | (6, 6) => -400.0,
        (5, 6) => 300.0,
        (6, 5) => -300.0,
        _ => 0.0,
    });
    let t = &Mat::<f64>::identity(7, 7) + &(random_mat(&mut r, 7, 7) * faer::Scale(0.3));
    let tinv = from_na(&to_na(&t).try_inverse().unwrap());
    let a = &(&tinv * &blocks) * &t;
    let g = StateSpace::new(
        a,
        random_mat(&mut r, 7, 2),
        random_mat(&mut r, 2, 7),
        random_mat(&mut r, 2, 2),
    )
    .unwrap();
    let sep = g.freqsep(60.0).unwrap();
    assert_eq!(sep.selected.nstates(), 4);
    assert_eq!(sep.rest.nstates(), 3);
    assert!(sep
        .selected
        .poles()
        .unwrap()
        .iter()
        .all(|z| z.norm() <= 60.0));
    let e = sum_error(&g, &sep.selected, &sep.rest);
    assert!(e < 1e-11, "slow + fast differs from G by {e:e}");
}

/// `1/(s+1) + 10/(s+1000)` residualised above 100 rad/s is `1/(s+1) + 0.01` exactly.
#[test]
fn residualise_fast_matches_the_closed_form() {
    let mut r = rng(5);
    let diag = mat(2, 2, &[-1.0, 0.0, 0.0, -1000.0]);
    let t = &Mat::<f64>::identity(2, 2) + &(random_mat(&mut r, 2, 2) * faer::Scale(0.4));
    let tinv = from_na(&to_na(&t).try_inverse().unwrap());
    let a = &(&tinv * &diag) * &t;
    let b = &tinv * &mat(2, 1, &[1.0, 10.0]);
    let c = &mat(1, 2, &[1.0, 1.0]) * &t;
    let g = StateSpace::new(a, b, c, Mat::zeros(1, 1)).unwrap();
    let res = g.residualise_fast(100.0).unwrap();
    assert_eq!(res.removed, 1);
    assert!((res.removed_poles[0].re + 1000.0).abs() < 1e-9);
    let k = &res.system;
    assert_eq!(k.nstates(), 1);
    assert!((k.a[(0, 0)] + 1.0).abs() < 1e-12);
    assert!((k.d[(0, 0)] - 0.01).abs() < 1e-14, "D = {}", k.d[(0, 0)]);
    assert!((k.b[(0, 0)] * k.c[(0, 0)] - 1.0).abs() < 1e-12);
    // DC gain kept exactly: 1 + 0.01
    let dc = k.dcgain().unwrap()[(0, 0)];
    assert!((dc - g.dcgain().unwrap()[(0, 0)]).abs() < 1e-13);
    // no fast mode: unchanged
    let same = k.residualise_fast(100.0).unwrap();
    assert_eq!(same.removed, 0);
    assert_eq!(&same.system, k);
}

/// An unstable fast mode is residualised the same way (its DC gain is finite).
#[test]
fn residualise_fast_handles_an_unstable_fast_mode() {
    let g = StateSpace::new(
        mat(2, 2, &[-2.0, 0.0, 0.0, 5e4]),
        mat(2, 1, &[1.0, 5e4]),
        mat(1, 2, &[3.0, 1.0]),
        mat(1, 1, &[0.5]),
    )
    .unwrap();
    let res = g.residualise_fast(1e3).unwrap();
    assert_eq!(res.removed, 1);
    assert!(res.system.is_stable().unwrap());
    // D = 0.5 - 1 * 5e4 / 5e4 = -0.5
    assert!((res.system.d[(0, 0)] + 0.5).abs() < 1e-12);
    // low-frequency response kept to O(w / 5e4)
    for w in [0.1, 1.0, 10.0] {
        let h = g.freqresp(w).unwrap()[(0, 0)];
        let hr = res.system.freqresp(w).unwrap()[(0, 0)];
        assert!((h - hr).norm() < 2.0 * w / 5e4, "w {w}: {h} vs {hr}");
    }
}

#[test]
fn bad_cutoff_is_a_typed_error() {
    let g = second_order(0.05, 2.0);
    for c in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            g.freqsep(c),
            Err(LtiError::InvalidArgument { what: "cutoff", .. })
        ));
        assert!(matches!(
            g.residualise_fast(c),
            Err(LtiError::InvalidArgument { what: "cutoff", .. })
        ));
    }
}

//! mu over frequency and robust stability margins against closed forms: a cubic with one real
//! parameter (Routh-Hurwitz margin), one full complex block (the H-infinity norm), diagonal
//! systems with complex scalars (the largest H-infinity norm of the diagonal).

mod common;
use common::cubic;

use faer::{c64, mat, Mat};
use plumb_lti::StateSpace;
use plumb_robust::{
    mu_frequency, mu_frequency_with, robstab, Block, BlockStructure, MuOptions, RobustError,
};

#[test]
fn scalar_real_parameter_has_the_routh_margin() {
    for (a2, a1, a0) in [(2.0, 3.0, 4.0), (1.0, 5.0, 4.0), (3.0, 2.0, 0.5)] {
        let m = cubic(a2, a1, a0);
        let s = BlockStructure::real(1).unwrap();
        let rs = robstab(&m, &s).unwrap();
        let upper_end = a2 * a1 / a0 - 1.0;
        let exact = upper_end.min(1.0);
        let d = rs.destabilising.as_ref().unwrap();
        let delta = d.parameters()[0];
        assert!(
            (rs.margin_lower / exact - 1.0).abs() < 1e-6,
            "({a2}, {a1}, {a0}): guaranteed {} vs {exact}",
            rs.margin_lower
        );
        assert!(
            (rs.margin_upper / exact - 1.0).abs() < 1e-6,
            "({a2}, {a1}, {a0}): destabilising {} vs {exact}",
            rs.margin_upper
        );
        if upper_end < 1.0 {
            assert!((delta - upper_end).abs() < 1e-6 * upper_end);
            assert!(
                (d.frequency - a1.sqrt()).abs() < 1e-4 * a1.sqrt(),
                "w {}",
                d.frequency
            );
            assert!((rs.critical_frequency - a1.sqrt()).abs() < 1e-3 * a1.sqrt());
        } else {
            assert!((delta + 1.0).abs() < 1e-6, "delta {delta}");
            assert!(d.frequency < 1e-6);
        }
        assert!((rs.mu_peak() - 1.0 / exact).abs() < 1e-6 / exact);
    }
}

fn random_stable(seed: u64, n: usize, m: usize, p: usize) -> StateSpace {
    use rand::{Rng, SeedableRng};
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut a = Mat::from_fn(n, n, |_, _| r.random_range(-1.0..1.0));
    for i in 0..n {
        a[(i, i)] -= 2.0 * n as f64 * 0.5;
    }
    // light resonances: a rotation block
    a[(0, 1)] += 3.0;
    a[(1, 0)] -= 3.0;
    let b = Mat::from_fn(n, m, |_, _| r.random_range(-1.0..1.0));
    let c = Mat::from_fn(p, n, |_, _| r.random_range(-1.0..1.0));
    let d = Mat::from_fn(p, m, |_, _| r.random_range(-0.2..0.2));
    let sys = StateSpace::new(a, b, c, d).unwrap();
    assert!(sys.is_stable().unwrap());
    sys
}

#[test]
fn one_full_block_peak_is_the_hinf_norm() {
    for (seed, m, p) in [(1, 3, 3), (2, 2, 4)] {
        let sys = random_stable(seed, 6, m, p);
        let s = BlockStructure::new(vec![Block::Full { rows: m, cols: p }]).unwrap();
        let rs = robstab(&sys, &s).unwrap();
        let h = sys.hinf_norm().unwrap();
        assert!(
            rs.mu_peak() <= h.norm * (1.0 + 1e-9),
            "{} > {}",
            rs.mu_peak(),
            h.norm
        );
        assert!(
            rs.mu_peak() >= h.norm * (1.0 - 1e-3),
            "{} << {}",
            rs.mu_peak(),
            h.norm
        );
        assert!((rs.analysis.peak_lower / rs.mu_peak() - 1.0).abs() < 1e-8);
        // The destabilising Delta makes I - M(jw) Delta singular.
        let d = rs.destabilising.unwrap();
        let g = sys.freqresp(d.frequency).unwrap();
        let k = Mat::<c64>::identity(p, p) - &g * &d.delta;
        let sv = k.singular_values().unwrap();
        assert!(
            sv[sv.len() - 1] < 1e-10,
            "sigma_min(I - M Delta) = {:e}",
            sv[sv.len() - 1]
        );
    }
}

#[test]
fn diagonal_complex_scalars_peak_is_the_largest_diagonal_norm() {
    // M = diag(g1, g2, g3) (three decoupled resonances), complex scalar blocks:
    // mu(M(jw)) = max_i |g_i(jw)|, peak = max_i ||g_i||_inf.
    let g = |zeta: f64, wn: f64, k: f64| {
        StateSpace::new(
            mat![[0.0, 1.0], [-wn * wn, -2.0 * zeta * wn]],
            mat![[0.0], [k * wn * wn]],
            mat![[1.0, 0.0]],
            mat![[0.0]],
        )
        .unwrap()
    };
    let parts = [g(0.05, 2.0, 1.0), g(0.2, 7.0, 2.0), g(0.02, 20.0, 0.3)];
    let sys = parts[0]
        .append(&parts[1])
        .unwrap()
        .append(&parts[2])
        .unwrap();
    let s = BlockStructure::new(vec![Block::Complex; 3]).unwrap();
    let an = mu_frequency(&sys, &s).unwrap();
    let exact = parts
        .iter()
        .map(|p| p.hinf_norm().unwrap().norm)
        .fold(0.0, f64::max);
    assert!(
        an.peak_upper <= exact * (1.0 + 1e-6),
        "{} vs {exact}",
        an.peak_upper
    );
    assert!(
        an.peak_upper >= exact * (1.0 - 1e-3),
        "{} vs {exact}",
        an.peak_upper
    );
    for (i, &w) in an.frequencies.iter().enumerate() {
        let e = parts
            .iter()
            .map(|p| p.sigma_max_at(w).unwrap())
            .fold(0.0, f64::max);
        assert!(
            (an.upper[i] - e).abs() <= 1e-6 * e.max(1e-12),
            "w {w}: {} vs {e}",
            an.upper[i]
        );
        assert!(
            (an.lower[i] - e).abs() <= 1e-6 * e.max(1e-12),
            "w {w}: lower {} vs {e}",
            an.lower[i]
        );
    }
}

#[test]
fn grid_and_errors() {
    let m = cubic(2.0, 3.0, 4.0);
    let s = BlockStructure::real(1).unwrap();
    let mut opts = MuOptions::default();
    opts.frequencies = Some(vec![0.0, 1.0, 3f64.sqrt(), 5.0]);
    let an = mu_frequency_with(&m, &s, &opts).unwrap();
    assert_eq!(an.grid_size(), 4);
    assert!((an.peak_upper - 2.0).abs() < 1e-6 && (an.peak_frequency - 3f64.sqrt()).abs() < 1e-12);
    assert!((an.upper[0] - 1.0).abs() < 1e-9, "DC: {}", an.upper[0]);
    let unstable = StateSpace::new(mat![[0.5]], mat![[1.0]], mat![[1.0]], mat![[0.0]]).unwrap();
    assert!(matches!(
        mu_frequency(&unstable, &s),
        Err(RobustError::Unstable { .. })
    ));
    let two = BlockStructure::real(2).unwrap();
    assert!(matches!(
        mu_frequency(&m, &two),
        Err(RobustError::Dimension { .. })
    ));
    let mut bad = MuOptions::default();
    bad.frequencies = Some(vec![1.0, f64::NAN]);
    assert!(matches!(
        mu_frequency_with(&m, &s, &bad),
        Err(RobustError::InvalidOption { .. })
    ));
}

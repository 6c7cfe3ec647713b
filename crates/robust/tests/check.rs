//! The pass/fail robust stability test (`robustly_stable`) and robust stability as a design
//! criterion (`robust_hinfsyn`), against independent answers: the Routh-Hurwitz margin of a
//! cubic, robstab's full margin (peak of the tightened upper bound and the smallest
//! destabilising perturbation) on the seed building, and buildings built directly from
//! perturbed masses and stiffnesses (not through the LFT) with nalgebra's eigenvalues.

mod common;
use common::cubic;

use nalgebra::DMatrix;
use plumb_lti::StateSpace;
use plumb_robust::{
    mu_frequency, mu_frequency_with, robstab, robstab_with, robust_hinfsyn_with,
    robustly_stabilises_with, robustly_stable, robustly_stable_with, BlockStructure, MuOptions,
    RobustLevelOptions, Verdict,
};
use plumb_structure::UncertainModel;
use plumb_sync::Regulated;
use plumb_synthesis::{hinfsyn, HinfOptions};

#[test]
fn cubic_verdicts_follow_the_routh_margin() {
    let s = BlockStructure::real(1).unwrap();
    let o = MuOptions::default();
    for (a2, a1, a0) in [(2.0, 3.0, 4.0), (1.0, 5.0, 4.0), (3.0, 2.0, 0.5)] {
        let m = cubic(a2, a1, a0);
        let exact = (a2 * a1 / a0 - 1.0).min(1.0);
        // 2 % either side of the margin: the verdict flips
        let inside = robustly_stable_with(&m, &s, 0.98 * exact, &o).unwrap();
        assert_eq!(inside.verdict, Verdict::Guaranteed, "({a2}, {a1}, {a0})");
        assert!(inside.bound < 1.0 / (0.98 * exact));
        assert!(inside.guaranteed_margin().unwrap() >= 0.98 * exact);
        let outside = robustly_stable_with(&m, &s, 1.02 * exact, &o).unwrap();
        assert_eq!(outside.verdict, Verdict::Destabilised, "({a2}, {a1}, {a0})");
        let d = outside.destabilising.unwrap();
        // the critical size along the destabilising direction is the margin itself (1e-9
        // bisection of the state-space screen)
        assert!(
            (d.size / exact - 1.0).abs() < 1e-6,
            "size {} vs {exact}",
            d.size
        );
    }
}

#[test]
fn plain_forms_take_the_default_mu_options() {
    let (m, s) = (cubic(2.0, 3.0, 4.0), BlockStructure::real(1).unwrap());
    let d = MuOptions::default();
    let an = mu_frequency(&m, &s).unwrap();
    assert_eq!(an, mu_frequency_with(&m, &s, &d).unwrap());
    assert_eq!(robstab(&m, &s).unwrap(), robstab_with(&m, &s, &d).unwrap());
    let t = robustly_stable(&m, &s, 0.9).unwrap();
    assert_eq!(t, robustly_stable_with(&m, &s, 0.9, &d).unwrap());
    // the automatic grid by default; given frequencies are the ones analysed
    let mut given = MuOptions::default();
    given.frequencies = Some(vec![0.5, 1.0, 2.0]);
    let at = mu_frequency_with(&m, &s, &given).unwrap();
    assert!(an.frequencies.len() > 3);
    assert_eq!(at.frequencies, vec![0.5, 1.0, 2.0]);
}

#[test]
fn bad_scale_is_refused() {
    let m = cubic(2.0, 3.0, 4.0);
    let s = BlockStructure::real(1).unwrap();
    for scale in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(robustly_stable(&m, &s, scale).is_err());
    }
}

/// Largest real part of the poles of the directly built seed building at `delta` closed with
/// `k` (nalgebra's eigenvalues, not plumb's).
fn direct_abscissa(um: &UncertainModel, reg: &Regulated, k: &StateSpace, delta: &[f64]) -> f64 {
    let p = um
        .perturbed_model(delta)
        .unwrap()
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    let cl = p.lft_lower(k, 3, 5).unwrap();
    let n = cl.nstates();
    let a = DMatrix::from_fn(n, n, |i, j| cl.a[(i, j)]);
    a.complex_eigenvalues()
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn seed_verdicts_agree_with_robstab_and_direct_buildings() {
    // the seed's synchronised plant with story stiffness +-20 %, floor mass +-10 %
    let (um, reg, up) = common::seed_uncertain(0.2, 0.1);
    let nominal = up.nominal().unwrap();
    let s = BlockStructure::real(10).unwrap();
    let o = MuOptions::default();
    for backoff in [1.1, 1.6] {
        let k = hinfsyn(
            &nominal,
            3,
            5,
            &HinfOptions::default().with_backoff(backoff),
        )
        .unwrap()
        .controller;
        let m = up.uncertainty_loop(&k).unwrap();
        let rs = robstab_with(&m, &s, &o).unwrap();
        // below robstab's guaranteed margin the test guarantees, above the destabilising size
        // it does not (the D-G bounds of the two agree within their search tolerances: 5 %)
        let inside = robustly_stable_with(&m, &s, 0.95 * rs.margin_lower, &o).unwrap();
        assert_eq!(inside.verdict, Verdict::Guaranteed, "backoff {backoff}");
        let outside = robustly_stable_with(&m, &s, 1.05 * rs.margin_upper, &o).unwrap();
        assert_ne!(outside.verdict, Verdict::Guaranteed, "backoff {backoff}");
        if let Some(d) = &outside.destabilising {
            // the perturbation reported destabilises the building built directly
            let delta = d.parameters();
            assert!(d.size <= 1.05 * rs.margin_upper);
            assert!(
                direct_abscissa(&um, &reg, &k, &delta) > -1e-6,
                "backoff {backoff}: the reported perturbation leaves the building stable"
            );
        }
        // the same through the controller-level entry point
        let t =
            robustly_stabilises_with(&up.plant, 10, 3, 5, &k, 0.95 * rs.margin_lower, &o).unwrap();
        assert_eq!(t.verdict, Verdict::Guaranteed);
    }
}

#[test]
fn robust_level_holds_a_box_the_conditioned_level_does_not() {
    // the seed's synchronised plant on stiffness +-20 %, mass +-10 %: the conditioning step's
    // controller (1.095 gamma_opt) is destabilised inside the box (robstab: mu 1.5 at
    // backoff 1.1, see tests/seed.rs); the robust level step raises the level until it holds
    let (um, reg, up) = common::seed_uncertain(0.2, 0.1);
    let o = RobustLevelOptions::default();
    let r = robust_hinfsyn_with(&up.plant, 10, 3, 5, &HinfOptions::default(), &o).unwrap();
    let first = hinfsyn(&up.nominal().unwrap(), 3, 5, &HinfOptions::default()).unwrap();
    eprintln!(
        "robust level: gamma {:.5} = {:.4} gamma_opt (conditioned {:.4}), {} levels, passed {}",
        r.solution.gamma,
        r.solution.gamma / r.solution.gamma_opt,
        first.gamma / first.gamma_opt,
        r.levels.len(),
        r.passed()
    );
    assert!(r.passed() && r.raised);
    assert!(
        !r.levels[0].passed,
        "the conditioned level already holds the box"
    );
    // gamma_opt is the one verified optimum, unchanged by the level step
    assert_eq!(r.solution.gamma_opt, first.gamma_opt);
    assert!(r.solution.gamma > first.gamma);
    assert!(r.solution.achieved_norm <= r.solution.gamma * (1.0 + 1e-6));
    // the lowest passing level of the bisection: a level 2 % (the bisection's resolution)
    // lower fails, and the level found holds every vertex of the box, built directly
    let below = r
        .levels
        .iter()
        .filter(|l| !l.passed && l.gamma < r.solution.gamma)
        .map(|l| l.gamma)
        .fold(0.0, f64::max);
    assert!(below > 0.0 && r.solution.gamma / below <= 1.0 + 2.0 * o.level_tol);
    let k = &r.solution.controller;
    for v in 0..1024u32 {
        let delta: Vec<f64> = (0..10)
            .map(|b| if v >> b & 1 == 1 { 1.0 } else { -1.0 })
            .collect();
        assert!(
            direct_abscissa(&um, &reg, k, &delta) < 0.0,
            "vertex {v} unstable"
        );
    }
    // a fixed level is never changed, only tested
    let fixed = HinfOptions::default().with_gamma(first.gamma);
    let r = robust_hinfsyn_with(&up.plant, 10, 3, 5, &fixed, &o).unwrap();
    assert!(!r.raised && !r.passed());
    assert_eq!(r.solution.gamma, first.gamma);
}

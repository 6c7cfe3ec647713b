//! Robust stability of the seed building (stiffness +-20 %, mass +-10 %) under a synchronised
//! H-infinity controller, checked on buildings built directly from perturbed masses and
//! stiffnesses (not through the LFT): the destabilising perturbation found makes the building
//! unstable, every sampled building and every vertex of the box shrunk to the guaranteed
//! margin is stable.

mod common;

use plumb_lti::StateSpace;
use plumb_robust::{robstab, BlockStructure};
use plumb_structure::UncertainModel;
use plumb_sync::Regulated;
use plumb_synthesis::{hinfsyn, HinfOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Largest real part of the poles of the directly built building at `delta` closed with k.
fn direct_abscissa(
    um: &UncertainModel,
    reg: &Regulated,
    k: &StateSpace,
    delta: &[f64],
) -> (f64, f64) {
    let p = um
        .perturbed_model(delta)
        .unwrap()
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    let poles = p.lft_lower(k, 3, 5).unwrap().poles().unwrap();
    let right = poles.iter().max_by(|a, b| a.re.total_cmp(&b.re)).unwrap();
    (right.re, right.im.abs())
}

#[test]
fn seed_margin_against_directly_built_buildings() {
    let (um, reg, up) = common::seed_uncertain(0.2, 0.1);
    let nominal = up.nominal().unwrap();
    let k = hinfsyn(&nominal, 3, 5, &HinfOptions::default().with_backoff(1.1))
        .unwrap()
        .controller;
    let m = up.uncertainty_loop(&k).unwrap();
    let rs = robstab(&m, &BlockStructure::real(10).unwrap()).unwrap();
    eprintln!(
        "seed hinf-sync (backoff 1.1): mu peak {:.4} at {:.2} rad/s, margin [{:.4}, {:.4}], {} frequencies",
        rs.mu_peak(),
        rs.critical_frequency,
        rs.margin_lower,
        rs.margin_upper,
        rs.analysis.grid_size()
    );
    assert!(rs.margin_lower <= rs.margin_upper * (1.0 + 1e-9));
    assert!(
        rs.margin_upper < 1.1 * rs.margin_lower,
        "gap {} vs {}",
        rs.margin_upper,
        rs.margin_lower
    );
    // This controller is not robust for the whole box.
    assert!(rs.mu_peak() > 1.0);

    // The destabilising perturbation: the directly built building is marginal there, unstable
    // just beyond, stable just inside, with the pole on the axis at the reported frequency.
    let d = rs.destabilising.as_ref().unwrap();
    let delta = d.parameters();
    let top = delta.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!((top - rs.margin_upper).abs() < 1e-12 * top);
    let scaled = |f: f64| -> Vec<f64> { delta.iter().map(|v| v * f).collect() };
    let (at, w) = direct_abscissa(&um, &reg, &k, &delta);
    assert!(
        at.abs() < 1e-5 * w.max(1.0),
        "abscissa at delta*: {at:e} (pole at {w} rad/s)"
    );
    assert!(
        (w - d.frequency).abs() < 1e-3 * d.frequency.max(1.0),
        "{w} vs {}",
        d.frequency
    );
    assert!(direct_abscissa(&um, &reg, &k, &scaled(1.001)).0 > 0.0);
    assert!(direct_abscissa(&um, &reg, &k, &scaled(0.999)).0 < 0.0);

    // Inside the guaranteed margin: every vertex and 300 samples of the shrunk box are stable.
    let r = 0.999 * rs.margin_lower;
    for v in 0..1u32 << 10 {
        let corner: Vec<f64> = (0..10)
            .map(|i| if v >> i & 1 == 1 { r } else { -r })
            .collect();
        let (a, _) = direct_abscissa(&um, &reg, &k, &corner);
        assert!(a < 0.0, "vertex {corner:?} unstable ({a:e})");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..300 {
        let s: Vec<f64> = (0..10).map(|_| rng.random_range(-r..=r)).collect();
        assert!(
            direct_abscissa(&um, &reg, &k, &s).0 < 0.0,
            "sample {s:?} unstable"
        );
    }
}

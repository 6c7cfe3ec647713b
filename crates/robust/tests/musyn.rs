//! D-K iteration on a two-story building with stiffness and mass uncertainty: every iterate
//! verified independently, the best one returned, robust stability of the result checked on
//! directly built buildings.

use plumb_robust::{
    mu_frequency, musyn, musyn_with, robstab, BlockStructure, MusynOptions, RobustError,
};
use plumb_structure::{
    Actuators, Damping, ParametricUncertainty, Sensor, ShearBuilding, UncertainModel,
    UncertainPlant,
};
use plumb_sync::{Regulated, RegulatedOutputs};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The uncertain model of `b` with an actuator of `force` N at every story, `sensors` and
/// uniform radii `(stiffness, mass)`, and its generalised plant for the regulated outputs.
fn uncertain(
    b: &ShearBuilding,
    force: f64,
    sensors: &[Sensor],
    (stiffness, mass): (f64, f64),
    reg: &Regulated,
) -> (UncertainModel, UncertainPlant) {
    let n = b.nfloors();
    let act = Actuators::every_story(n, force).unwrap();
    let um = b
        .uncertain_model(
            &act,
            sensors,
            &ParametricUncertainty::uniform(n, stiffness, mass),
        )
        .unwrap();
    let up = um
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .unwrap();
    (um, up)
}

#[test]
fn two_story_dk_iteration() {
    let b = ShearBuilding::from_stories(&[2.0e5, 1.6e5], &[1.2e8, 0.9e8], &[4.0, 3.5])
        .unwrap()
        .with_damping(&Damping::Rayleigh {
            ratio_i: 0.03,
            mode_i: 1,
            ratio_j: 0.03,
            mode_j: 2,
        })
        .unwrap();
    let sensors = [
        Sensor::absolute_acceleration(1, 0.01),
        Sensor::absolute_acceleration(2, 0.01),
    ];
    let reg = RegulatedOutputs::new(2, 2)
        .drift(100.0)
        .effort(1.0)
        .build()
        .unwrap();
    let (um, up) = uncertain(&b, 1e6, &sensors, (0.3, 0.15), &reg);
    let s = BlockStructure::real(4).unwrap();
    let mut opts = MusynOptions::default();
    opts.max_iter = 6;
    let sol = musyn_with(&up.plant, &s, 2, 2, &opts).unwrap();
    for (i, h) in sol.history.iter().enumerate() {
        eprintln!(
            "it {i}: gamma {:.4} scaled norm {:.4} mu {:.4} (complex {:.4}) order {} filters {:?}",
            h.gamma, h.scaled_norm, h.mu_peak, h.complex_mu_peak, h.order, h.filter_orders
        );
        // The K-step's level is verified by an independent norm of the scaled loop.
        assert!(h.scaled_norm <= h.gamma * (1.0 + 1e-6), "it {i}");
        assert!(h.gamma >= h.gamma_opt);
        assert!(h.mu_peak <= h.complex_mu_peak * (1.0 + 1e-9));
    }
    assert!(sol.history.len() >= 3);
    // The best iterate is returned, and D-K improves on D = I.
    let best = sol
        .history
        .iter()
        .map(|h| h.mu_peak)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(sol.mu_peak, best);
    assert_eq!(sol.history[sol.best].mu_peak, best);
    assert!(
        best < 0.5 * sol.history[0].mu_peak,
        "{best} vs {}",
        sol.history[0].mu_peak
    );
    // The returned loop is the plant closed with the returned controller, stable, and its mu
    // recomputed from scratch agrees.
    let cl = up.plant.lft_lower(&sol.controller, 2, 2).unwrap();
    assert_eq!(cl, sol.closed_loop);
    assert!(cl.is_stable().unwrap());
    let again = mu_frequency(&cl, &sol.structure).unwrap();
    assert!((again.peak_upper / sol.mu_peak - 1.0).abs() < 1e-9);
    for f in &sol.scalings {
        assert!(f.state_space(false).unwrap().is_stable().unwrap());
        assert!(f.state_space(true).unwrap().is_stable().unwrap());
    }

    // Robust stability of the design: buildings inside the guaranteed margin are stable.
    let m = up.uncertainty_loop(&sol.controller).unwrap();
    let rs = robstab(&m, &s).unwrap();
    eprintln!("stop: {:?}", sol.stop);
    eprintln!(
        "robust stability margin [{:.4}, {:.4}]",
        rs.margin_lower, rs.margin_upper
    );
    assert!(rs.mu_peak() <= sol.mu_peak * (1.0 + 1e-9));
    let r = 0.999 * rs.margin_lower.min(1e3);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..200 {
        let d: Vec<f64> = (0..4).map(|_| rng.random_range(-r..=r)).collect();
        let Ok(pm) = um.perturbed_model(&d) else {
            continue; // beyond the box a mass or stiffness may be non-positive
        };
        let p = pm
            .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
            .unwrap();
        let cl = p.lft_lower(&sol.controller, 2, 2).unwrap();
        assert!(cl.is_stable().unwrap(), "delta {d:?}");
    }
}

#[test]
fn musyn_rejects_bad_input() {
    let b = ShearBuilding::from_stories(&[1e5], &[1e7], &[3.0]).unwrap();
    let reg = RegulatedOutputs::new(1, 1)
        .displacement(10.0)
        .effort(1.0)
        .build()
        .unwrap();
    let (_, up) = uncertain(&b, 1e3, &[Sensor::displacement(1, 0.01)], (0.1, 0.0), &reg);
    let s = BlockStructure::real(1).unwrap();
    let mut bad = MusynOptions::default();
    bad.max_iter = 0;
    assert!(matches!(
        musyn_with(&up.plant, &s, 1, 1, &bad),
        Err(RobustError::InvalidOption { .. })
    ));
    let big = BlockStructure::real(9).unwrap();
    assert!(matches!(
        musyn(&up.plant, &big, 1, 1),
        Err(RobustError::Dimension { .. })
    ));
}

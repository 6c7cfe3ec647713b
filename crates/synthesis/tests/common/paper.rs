//! The designs of configs/paper.toml built through plumb-structure and plumb-sync (the
//! printed damping matrix), and the perturbed buildings of the fragility targets.
#![allow(dead_code)]

use faer::Mat;
use plumb_lti::StateSpace;
use plumb_structure::presets::{
    seed_actuators, seed_building, seed_damping_matrix, seed_sensors, SEED_HEIGHTS, SEED_MASSES,
    SEED_STIFFNESSES,
};
use plumb_structure::{Damping, ShearBuilding};
use rand::{Rng, SeedableRng};

pub const NMEAS: usize = 3;
pub const NCON: usize = 5;

/// The four H-infinity designs of the paper: (name, synchronised, robust).
pub const DESIGNS: [(&str, bool, bool); 4] = [
    ("hinf", false, false),
    ("hinf-sync", true, false),
    ("robust-hinf", false, true),
    ("robust-hinf-sync", true, true),
];

/// f enters the displacement rows of floors 1-4.
pub fn bf() -> Mat<f64> {
    Mat::from_fn(10, 1, |i, _| if i < 4 { 1.0 } else { 0.0 })
}

/// The generalised plant of a paper design: z = [100 (I + alpha T) q; 1.0 u] (alpha = 1
/// synchronised, 0 plain), w = [a_g; 3 noises; f if robust], y = accelerations of floors
/// 1, 3, 5 + 0.01 noise.
pub fn design_plant(sync: bool, robust: bool) -> StateSpace {
    let model = seed_building()
        .model(&seed_actuators(), &seed_sensors())
        .unwrap();
    let b = plumb_sync::RegulatedOutputs::new(5, 5);
    let b = if sync {
        b.coupled_error(plumb_sync::Alpha::Scalar(1.0), 100.0)
    } else {
        b.displacement(100.0)
    };
    let reg = b.effort(1.0).build().unwrap();
    let extra: Vec<(String, Mat<f64>)> = if robust {
        vec![("f_unmodelled".into(), bf())]
    } else {
        vec![]
    };
    model
        .generalised_plant(&extra, &reg.c1, &reg.d12, &reg.names)
        .unwrap()
}

/// `count` buildings with story stiffness scaled by U(0.9, 1.1) and floor mass by
/// U(0.95, 1.05), independently per story, the printed damping matrix kept; each as its
/// physical plant (inputs [a_g; noise; u], outputs [physical; y]), seeded.
pub fn perturbed_plants(count: usize, seed: u64) -> Vec<StateSpace> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..count)
        .map(|_| {
            let m: Vec<f64> = SEED_MASSES
                .iter()
                .map(|m| m * rng.random_range(0.95..=1.05))
                .collect();
            let k: Vec<f64> = SEED_STIFFNESSES
                .iter()
                .map(|k| k * rng.random_range(0.9..=1.1))
                .collect();
            ShearBuilding::from_stories(&m, &k, &SEED_HEIGHTS)
                .and_then(|b| b.with_damping(&Damping::Matrix(seed_damping_matrix())))
                .and_then(|b| b.model(&seed_actuators(), &seed_sensors()))
                .and_then(|model| model.physical_plant(&[]))
                .unwrap()
        })
        .collect()
}

/// Fraction of the plants whose closed loop with `k` is stable: the loop built by the test
/// reference (tests/common/oracle.rs), its eigenvalues by nalgebra.
pub fn stability_rate(k: &StateSpace, plants: &[StateSpace]) -> f64 {
    let stable = plants
        .iter()
        .filter(|p| {
            let cl = super::oracle::closed_loop(p, k, NMEAS, NCON);
            super::oracle::max_real_pole(&cl.a) < 0.0
        })
        .count();
    stable as f64 / plants.len() as f64
}

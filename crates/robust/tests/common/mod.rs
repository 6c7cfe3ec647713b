//! The seed building of the seed preset with story stiffness +-20 % and floor mass +-10 %
//! and the synchronised regulated outputs z = [100 (I + T) q; 1.0 u] (shared by the tests, the
//! bench and the seed example).
#![allow(dead_code)]

use faer::mat;
use plumb_lti::StateSpace;
use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
use plumb_structure::{ParametricUncertainty, UncertainModel, UncertainPlant};
use plumb_sync::{Alpha, Regulated, RegulatedOutputs};

/// The uncertain model for radii (stiffness, mass), the regulated outputs and the uncertain
/// generalised plant (inputs [w_delta (10); ground; 3 noises; 5 forces], outputs
/// [z_delta (10); z (10); 3 accelerations]).
pub fn seed_uncertain(stiffness: f64, mass: f64) -> (UncertainModel, Regulated, UncertainPlant) {
    let um = seed_building()
        .uncertain_model(
            &seed_actuators(),
            &seed_sensors(),
            &ParametricUncertainty::uniform(5, stiffness, mass),
        )
        .expect("the seed building is a shear building");
    let reg = RegulatedOutputs::new(5, 5)
        .coupled_error(Alpha::Scalar(1.0), 100.0)
        .effort(1.0)
        .build()
        .expect("valid regulated outputs");
    let up = um
        .generalised_plant(&[], &reg.c1, &reg.d12, &reg.names)
        .expect("the seed plant");
    (um, reg, up)
}

/// M(s) = -a0 / (s^3 + a2 s^2 + a1 s + a0): the loop w = delta z, z = M w has the
/// characteristic polynomial s^3 + a2 s^2 + a1 s + a0 (1 + delta), stable iff
/// -1 < delta < a2 a1 / a0 - 1 (Routh-Hurwitz); at the upper end a pole pair is at
/// +-j sqrt(a1).
pub fn cubic(a2: f64, a1: f64, a0: f64) -> StateSpace {
    StateSpace::new(
        mat![[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-a0, -a1, -a2]],
        mat![[0.0], [0.0], [1.0]],
        mat![[-a0, 0.0, 0.0]],
        mat![[0.0]],
    )
    .unwrap()
}

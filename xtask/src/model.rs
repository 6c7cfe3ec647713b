//! The experiment's state-space model (plumb-structure), nominal or perturbed.

use plumb_structure::{ShearBuilding, StructuralModel};

use crate::config::Experiment;
use crate::Error;

fn serr(context: &str) -> impl Fn(plumb_structure::StructureError) -> Error + '_ {
    move |source| Error::Structure {
        context: context.to_owned(),
        source,
    }
}

/// Scale factors of one Monte Carlo sample: per story (mass of floor i, stiffness of story i)
/// and one for the damping matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Perturbation {
    pub mass: Vec<f64>,
    pub stiffness: Vec<f64>,
    pub damping: f64,
}

/// A perturbed building: masses and stiffnesses scaled story by story, the nominal damping
/// matrix scaled by `p.damping` (plumb-structure's one rule, [`ShearBuilding::scaled`]: the
/// convention of the uncertain model the robust step analyses).
pub fn perturbed_building(exp: &Experiment, p: &Perturbation) -> Result<ShearBuilding, Error> {
    exp.structure
        .building
        .scaled(&p.mass, &p.stiffness, p.damping)
        .map_err(serr("perturbed building"))
}

/// The state-space model of a building with the experiment's actuators and sensors.
pub fn structural_model(exp: &Experiment, b: &ShearBuilding) -> Result<StructuralModel, Error> {
    b.model(&exp.actuators, &exp.sensors)
        .map_err(serr("state-space model"))
}

/// The nominal model.
pub fn nominal_model(exp: &Experiment) -> Result<StructuralModel, Error> {
    structural_model(exp, &exp.structure.building)
}

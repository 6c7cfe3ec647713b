//! From the validated structure, actuator and sensor specs to plumb-structure's model.

use faer::Mat;
use plumb_structure::{Actuators, Damping, Sensor, SensorKind, ShearBuilding, StructuralModel};

use crate::config::{DampingSpec, Experiment, SensorKindSpec};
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

/// plumb-structure's damping specification for the configured one.
fn damping(spec: &DampingSpec) -> Damping {
    match spec {
        DampingSpec::None => Damping::None,
        DampingSpec::Matrix(rows) => {
            let n = rows.len();
            Damping::Matrix(Mat::from_fn(n, n, |i, j| rows[i][j]))
        }
        DampingSpec::Rayleigh {
            ratio_i,
            mode_i,
            ratio_j,
            mode_j,
        } => Damping::Rayleigh {
            ratio_i: *ratio_i,
            mode_i: *mode_i,
            ratio_j: *ratio_j,
            mode_j: *mode_j,
        },
        DampingSpec::Modal(r) => Damping::Modal(r.clone()),
    }
}

/// The nominal building (damping as specified).
pub fn nominal_building(exp: &Experiment) -> Result<ShearBuilding, Error> {
    let s = &exp.structure;
    let b = ShearBuilding::from_stories(&s.masses_kg, &s.stiffnesses_n_per_m, &s.heights_m)
        .map_err(serr("building"))?;
    let d = damping(&s.damping);
    b.with_damping(&d).map_err(serr("damping"))
}

/// A perturbed building: masses and stiffnesses scaled story by story. Rayleigh or modal
/// damping is rebuilt from the perturbed M and K (the ratios follow the sample's modes) and
/// then scaled by `p.damping`; an explicit matrix (or none) is the nominal C times
/// `p.damping` (a matrix is identified as such, and does not follow the mass and stiffness
/// errors).
pub fn perturbed_building(
    exp: &Experiment,
    nominal: &ShearBuilding,
    p: &Perturbation,
) -> Result<ShearBuilding, Error> {
    let s = &exp.structure;
    let m: Vec<f64> = s
        .masses_kg
        .iter()
        .zip(&p.mass)
        .map(|(a, b)| a * b)
        .collect();
    let k: Vec<f64> = s
        .stiffnesses_n_per_m
        .iter()
        .zip(&p.stiffness)
        .map(|(a, b)| a * b)
        .collect();
    let b =
        ShearBuilding::from_stories(&m, &k, &s.heights_m).map_err(serr("perturbed building"))?;
    let c = match &s.damping {
        DampingSpec::Rayleigh { .. } | DampingSpec::Modal(_) => b
            .damping_matrix(&damping(&s.damping))
            .map_err(serr("perturbed building damping"))?,
        DampingSpec::None | DampingSpec::Matrix(_) => nominal.damping().to_owned(),
    } * faer::Scale(p.damping);
    b.with_damping(&Damping::Matrix(c))
        .map_err(serr("perturbed building"))
}

pub fn actuators(exp: &Experiment) -> Result<Actuators, Error> {
    let a = &exp.actuators;
    let act = Actuators::inter_story(exp.structure.nfloors(), &a.stories, a.unit_n)
        .map_err(serr("actuators"))?;
    match &a.capacity_n {
        Some(c) => act.with_capacity(c).map_err(serr("actuators.capacity_n")),
        None => Ok(act),
    }
}

pub fn sensors(exp: &Experiment) -> Vec<Sensor> {
    let kind = match exp.sensors.kind {
        SensorKindSpec::AbsoluteAcceleration => SensorKind::AbsoluteAcceleration,
        SensorKindSpec::RelativeDisplacement => SensorKind::RelativeDisplacement,
        SensorKindSpec::RelativeVelocity => SensorKind::RelativeVelocity,
        SensorKindSpec::Drift => SensorKind::Drift,
    };
    exp.sensors
        .floors
        .iter()
        .map(|&f| Sensor::new(kind, f, exp.sensors.noise_gain))
        .collect()
}

/// The state-space model of a building with the experiment's actuators and sensors.
pub fn structural_model(exp: &Experiment, b: &ShearBuilding) -> Result<StructuralModel, Error> {
    b.model(&actuators(exp)?, &sensors(exp))
        .map_err(serr("state-space model"))
}

/// Bf as a 2n x 1 column.
pub fn bf_column(exp: &Experiment) -> Mat<f64> {
    let bf = &exp.unmodelled.bf;
    Mat::from_fn(bf.len(), 1, |i, _| bf[i])
}

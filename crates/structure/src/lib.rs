//! plumb-structure: linear shear buildings for structural control.
//!
//! - [`ShearBuilding`]: masses, stiffnesses (shear-building assembly or full matrices), story
//!   heights, and damping ([`Damping`]: explicit, Rayleigh, modal);
//! - [`ShearBuilding::modal`]: frequencies, mass-normalised shapes, participation factors,
//!   effective masses, modal damping ratios ([`ModalData`]);
//! - [`Actuators`] and [`Sensor`]s, and [`ShearBuilding::model`]: the state-space
//!   [`StructuralModel`] x = [q; q'] driven by ground acceleration and control forces, its
//!   [`StructuralModel::generalised_plant`] for H-infinity/H2 synthesis and its
//!   [`StructuralModel::physical_outputs`];
//! - [`ShearBuilding::uncertain_model`]: the building with real parametric uncertainty in
//!   story stiffness and floor mass as a linear fractional transformation
//!   ([`UncertainModel`], [`UncertainPlant`]: the generalised plant with an uncertainty
//!   channel), and [`ShearBuilding::perturbed`], the same building built directly;
//! - [`Building::modal_stiffness_uncertainty`]: a general building (a design model's modal
//!   truncation) with each mode's stiffness uncertain, the same [`UncertainPlant`]
//!   ([`ModalStiffnessUncertainty`]);
//! - [`ShearBuilding::story_stiffnesses`] and [`ShearBuilding::story_force_maps`]: what a
//!   yielding (hysteretic) evaluation model needs ([`StoryForceMaps`]);
//! - [`plastic`]: plastic hinges at member ends ([`plastic::PlasticFrame`]) and [`hinge_map`],
//!   where a yielding frame's connections are and how far each yielded (its damage figure's data);
//! - [`metrics`]: peaks, RMS, drift ratios, the drift-code check, reductions to a baseline;
//! - [`presets`]: the seed paper's 5-story building.
//!
//! The seed preset's generalised plant (docs/SEED.md), with plumb-sync's regulated outputs:
//!
//! ```
//! use plumb_structure::presets::{seed_actuators, seed_building, seed_sensors};
//! use plumb_sync::{Alpha, RegulatedOutputs};
//!
//! let model = seed_building().model(&seed_actuators(), &seed_sensors()).unwrap();
//! // z = [100 (I + T) q; 1.0 u]
//! let reg = RegulatedOutputs::new(5, 5)
//!     .coupled_error(Alpha::Scalar(1.0), 100.0)
//!     .effort(1.0)
//!     .build()
//!     .unwrap();
//! let p = model.generalised_plant(&[], &reg.c1, &reg.d12, &reg.names).unwrap();
//! // inputs [ground_acceleration; 3 noises; u1..u5], outputs [10 z; 3 y]
//! assert_eq!((p.nstates(), p.ninputs(), p.noutputs()), (10, 9, 13));
//! let parts = p.partition(model.nsensors(), model.ncontrols()).unwrap();
//! assert_eq!(parts.nw(), 4);
//! ```
//!
//! Units are SI throughout (kg, N/m, N s/m, m, s); control inputs are in control units of
//! [`Actuators::unit_newtons`] newtons.

mod actuators;
mod building;
mod damping;
mod error;
pub mod files;
pub mod frame;
pub mod frame_data;
mod general;
mod general_model;
pub mod hinge_map;
mod la;
pub mod metrics;
mod modal;
mod modal_uncertain;
mod model;
pub mod plastic;
pub mod presets;
mod reduction;
mod sensors;
mod uncertain;
mod yielding;

pub use actuators::Actuators;
pub use building::{shear_stiffness, ShearBuilding};
pub use damping::Damping;
pub use error::StructureError;
pub use general::{Building, Floor};
pub use modal::ModalData;
pub use modal_uncertain::ModalStiffnessUncertainty;
pub use model::{ModelNames, StructuralModel, GROUND_INPUT};
pub use reduction::ModalTruncation;
pub use sensors::{Sensor, SensorKind};
pub use uncertain::{ParametricUncertainty, UncertainModel, UncertainParameter, UncertainPlant};
pub use yielding::StoryForceMaps;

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
//! - [`metrics`]: peaks, RMS, drift ratios, the drift-code check, reductions to a baseline;
//! - [`presets`]: the seed paper's 5-story building.
//!
//! Units are SI throughout (kg, N/m, N s/m, m, s); control inputs are in control units of
//! [`Actuators::unit_newtons`] newtons.

mod actuators;
mod building;
mod error;
mod la;
pub mod metrics;
mod modal;
mod model;
pub mod presets;
mod sensors;

pub use actuators::Actuators;
pub use building::{shear_stiffness, Damping, ShearBuilding};
pub use error::StructureError;
pub use modal::ModalData;
pub use model::{ModelNames, StructuralModel, GROUND_INPUT};
pub use sensors::{Sensor, SensorKind};

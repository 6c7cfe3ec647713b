//! plumb-lti: continuous-time state-space systems on faer.
//!
//! `StateSpace { a, b, c, d }` with named inputs and outputs, the partition of a generalised
//! plant (w, u -> z, y), interconnections, poles, the matrix exponential, discretisation and
//! system norms.

mod error;
mod plant;
mod statespace;

pub use error::LtiError;
pub use plant::Partitioned;
pub use statespace::StateSpace;

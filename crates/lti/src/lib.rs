//! plumb-lti: continuous-time state-space systems on faer.
//!
//! `StateSpace { a, b, c, d }` with named inputs and outputs, the partition of a generalised
//! plant (w, u -> z, y), interconnections (series, parallel, feedback, lower LFT,
//! selection), poles, the matrix exponential ([`expm`], Higham 2005), zero- and
//! first-order-hold discretisation, the frequency response and the H2 and H-infinity norms
//! (Bruinsma-Steinbuch 1990).
//!
//! With the `nalgebra` feature, [`nalgebra_interop`] converts matrices both ways.

mod balance;
mod discretise;
mod error;
mod expm;
mod freq;
mod h2;
mod hinf;
mod interconnect;
#[cfg(feature = "nalgebra")]
pub mod nalgebra_interop;
mod plant;
mod poles;
mod statespace;
mod util;

pub use discretise::{Discrete, Foh};
pub use error::LtiError;
pub use expm::expm;
pub use hinf::HinfNorm;
pub use interconnect::WELL_POSED_RCOND;
pub use plant::Partitioned;
pub use statespace::{ss, StateSpace};

//! plumb-synthesis: LQR, Kalman filter, H2/LQG and H-infinity synthesis with gamma iteration,
//! and the robust H-infinity plant of the seed paper.
//!
//! - [`hinfsyn`]: the central H-infinity controller of a general generalised plant (D11, D22,
//!   cross terms, any full-rank D12 and D21), with a verified gamma iteration; by default the
//!   controller is returned at a well-conditioned level ([`Conditioning`]).
//! - [`hinfsyn_discrete`]: the same for a discrete-time (sampled) plant, by the
//!   bilinear-transform method.
//! - [`hinf_state_feedback`] / [`hinf_state_feedback_with`]: H-infinity state feedback (full
//!   information).
//! - [`lqr`], [`lqe`], [`h2syn`] / [`h2syn_with`]: H2 synthesis.
//! - [`reduce_controller`]: a reduced-order controller (balanced truncation or singular
//!   perturbation), accepted only with a stable closed loop.
//! - [`controller_poles`]: a controller's fastest pole and whether it is stable.
//! - [`add_unmodelled_input`]: appends the unmodelled-dynamics input f (seed sec. 6).
//! - [`smallest_passing_weight`] / [`smallest_passing_weight_with`]: the smallest weight (e.g.
//!   the effort weight) whose design passes a test (a force limit, robust stability).
//!
//! Controllers are `u = K y` (positive feedback) as in MATLAB's and python-control's hinfsyn.
//!
//! Every public item has one path, at the crate root (python-control's names: `lqr`, `h2syn`,
//! `hinfsyn`); the modules are private, and the notes on each algorithm and its references
//! are in the item's documentation and its source module.

// `!(x < y)` is used on purpose: it is true for NaN, so a NaN never passes a test.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod checks;
mod conditioning;
mod error;
mod h2;
mod hinf;
mod levelset;
mod linalg;
mod normalise;
mod parrott;
mod reduce;
mod robust;
mod sampled;
mod state_feedback;
mod verified;
mod weights;

pub use conditioning::{
    controller_poles, Conditioning, ConditioningOptions, ConditioningReport, ControllerCheck,
    ControllerPoles, LevelCheck,
};
pub use error::SynthesisError;
pub use h2::{h2syn, h2syn_with, lqe, lqr, H2Options, H2Solution, Lqe, Lqr};
pub use hinf::{hinfsyn, HinfDiagnostics, HinfOptions, HinfSolution};
pub use reduce::{reduce_controller, ReducedController};
pub use robust::add_unmodelled_input;
pub use sampled::{hinfsyn_discrete, DiscreteHinfSolution};
pub use state_feedback::{hinf_state_feedback, hinf_state_feedback_with, HinfStateFeedback};
pub use verified::{LevelDiagnostics, LevelFailure};
pub use weights::{
    smallest_passing_weight, smallest_passing_weight_with, WeightSearch, WeightSearchError,
    WeightSearchOptions,
};

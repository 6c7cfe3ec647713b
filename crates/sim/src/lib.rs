//! plumb-sim: time integration of structural control loops.
//!
//! - LTI systems with sampled inputs, exactly: [`lsim`] / [`lsim_with`] / [`LsimPlan`] on
//!   plumb-lti's first-order-hold (`c2d_foh`, exact for inputs linear between samples, i.e.
//!   ground-motion records) and zero-order-hold (`c2d_zoh`) discretisations; an
//!   allocation-free step loop; the recorded signals chosen up front ([`Record`]).
//! - Nonlinear or time-varying systems: fixed-step [`rk4`] and adaptive Dormand-Prince 5(4)
//!   [`dopri45`] with PI step control, FSAL and order-4 dense output, on a user [`Rhs`];
//!   [`SampledInputs`] reads sampled inputs linearly between samples; [`LinearRhs`] wraps a
//!   [`plumb_lti::StateSpace`].
//! - Closed loops: [`ClosedLoop`] (generalised plant + physical outputs + controller, built
//!   into one LTI system and simulated exactly) and [`NonlinearClosedLoop`] (the same with a
//!   [`ForceLaw`]: saturation or clipped-optimal semi-active devices, integrated by DP45).
//! - Sampled-data loops: [`SampledLoop`], the continuous building simulated exactly between
//!   the samples of a digital controller (plumb-lti's `DigitalController`: ZOH or Tustin, any
//!   sample time that is an integer multiple or fraction of the record step, a delay of whole
//!   samples), its controls held.
//!
//! Results are [`Histories`]: a time vector and one `Vec` per signal, with names and units.

// Numeric kernels index several arrays in one loop, and `!(a <= b)` is the NaN-aware test
// (a NaN norm counts as divergence).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod closed_loop;
mod error;
mod histories;
mod inputs;
mod interconnect;
mod linear_rhs;
mod lsim;
mod matvec;
mod nonlinear;
mod ode;
mod sampled;

pub use closed_loop::{ClosedLoop, ClosedLoopOptions};
pub use error::SimError;
pub use histories::{Histories, Lsim};
pub use inputs::{resample_linear, SampledInputs};
pub use interconnect::{Channel, Excitation};
pub use linear_rhs::LinearRhs;
pub use lsim::{lsim, lsim_with, Divergence, Hold, Kernel, LsimOptions, LsimPlan, Record};
pub use nonlinear::{
    inter_story_velocity, ForceLaw, NonlinearClosedLoop, NonlinearOptions, NonlinearRun,
};
pub use ode::{dopri45, rk4, Dopri45Options, OdeStats, Rhs};
pub use sampled::{SampledLoop, SampledOptions};

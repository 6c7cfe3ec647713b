//! plumb-sim: time integration of structural control loops.
//!
//! - LTI systems with sampled inputs, exactly: [`lsim`] / [`lsim_with`] / [`LsimPlan`] on
//!   plumb-lti's first-order-hold (`c2d_foh`, exact for inputs linear between samples, i.e.
//!   ground-motion records) and zero-order-hold (`c2d_zoh`) discretisations; an
//!   allocation-free step loop; the recorded signals chosen up front ([`Record`]); a dense or
//!   a modal (block-diagonal, O(n) per step) recursion ([`LsimMethod`]), the one used and its
//!   error bound in each result's [`LsimReport`]; many runs through one system in one call
//!   ([`lsim_batch`], [`LsimPlan::run_batch`]: peaks and RMS per run, histories on request,
//!   threads over runs) and intensities by scaling one run ([`Histories::scaled`],
//!   [`LsimPlan::run_intensities`], [`BatchLsim::scaled`]: exact by linearity from rest).
//! - Nonlinear or time-varying systems: fixed-step [`rk4`] and adaptive Dormand-Prince 5(4)
//!   [`dopri45`] with PI step control, FSAL and order-4 dense output, on a user [`Rhs`];
//!   [`SampledInputs`] reads sampled inputs linearly between samples; [`LinearRhs`] wraps a
//!   [`plumb_lti::StateSpace`].
//! - Closed loops: [`ClosedLoop`] (generalised plant + physical outputs + controller, built
//!   into one LTI system and simulated exactly) and [`NonlinearClosedLoop`] (the same with a
//!   [`ForceLaw`]: saturation or clipped-optimal semi-active devices, integrated by DP45).
//!
//! Results are [`Histories`]: a time vector and one `Vec` per signal, with names and units.

// Numeric kernels index several arrays in one loop, and `!(a <= b)` is the NaN-aware test
// (a NaN norm counts as divergence).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod batch;
mod closed_loop;
mod error;
mod histories;
mod inputs;
mod interconnect;
mod linear_rhs;
mod lsim;
mod matvec;
mod modal;
mod nonlinear;
mod ode;

pub use batch::{lsim_batch, BatchLsim, BatchOptions};
pub use closed_loop::{ClosedLoop, ClosedLoopOptions};
pub use error::SimError;
pub use histories::{Histories, Lsim};
pub use inputs::{resample_linear, SampledInputs};
pub use interconnect::{Channel, Excitation};
pub use linear_rhs::LinearRhs;
pub use lsim::{lsim, lsim_with, Divergence, Hold, Kernel, LsimOptions, LsimPlan, Record};
pub use modal::{LsimMethod, LsimPath, LsimReport, ModalOptions, ModalReport};
pub use nonlinear::{
    inter_story_velocity, ForceLaw, NonlinearClosedLoop, NonlinearOptions, NonlinearRun,
};
pub use ode::{dopri45, rk4, Dopri45Options, OdeStats, Rhs};

//! plumb-sim: time integration of structural control loops.
//!
//! - LTI systems with sampled inputs, exactly: [`lsim`] / [`lsim_with`] / [`LsimPlan`] on
//!   plumb-lti's first-order-hold (`c2d_foh`, exact for inputs linear between samples, i.e.
//!   ground-motion records) and zero-order-hold (`c2d_zoh`) discretisations; an
//!   allocation-free step loop; the recorded signals chosen up front ([`Recording`]); a dense or
//!   a modal (block-diagonal, O(n) per step) recursion ([`LsimMethod`]), the one used and its
//!   error bound in each result's [`LsimReport`]; many runs through one system in one call
//!   ([`lsim_batch`], [`LsimPlan::run_batch`]: peaks and RMS per run, histories on request,
//!   threads over runs) and intensities by scaling one run ([`Histories::scaled`],
//!   [`LsimPlan::run_intensities`], [`BatchLsim::scaled`]: exact by linearity from rest).
//! - Nonlinear or time-varying systems: fixed-step [`rk4`], adaptive Dormand-Prince 5(4)
//!   [`dopri45`] with PI step control, FSAL and order-4 dense output, and the stiff
//!   Rosenbrock W-method [`rosenbrock`] (ROS34PW2, L-stable), on a user [`Rhs`];
//!   [`SampledInputs`] reads sampled inputs linearly between samples; [`LinearRhs`] wraps a
//!   [`plumb_lti::StateSpace`].
//! - Closed loops: [`ClosedLoop`] (generalised plant + physical outputs + controller, built
//!   into one LTI system and simulated exactly), [`EvaluationLoop`] (the same through real
//!   devices, [`Device`]: actuators with capacity and dynamics, [`ActuatorModel`], including
//!   the servo-hydraulic actuator with control-structure interaction, its servovalve's
//!   nonlinear flow bounding its force by the supply pressure, or linearised; semi-active [`MrDamper`]s
//!   under clipped-optimal control; on a building whose stories may yield,
//!   [`HystereticStories`]; failures name the run, the time and the state) and
//!   [`NonlinearClosedLoop`] (its [`ForceLaw`]s: saturation or an ideal clipped-optimal
//!   damper). Linear actuators also append to the plant for the exact simulation
//!   ([`actuated_plant`]).
//! - Yielding: [`BoucWenStory`] restoring forces, dissipated hysteretic energy,
//!   [`residual_drift`] after [`Disturbance::with_free_vibration`].
//! - Sampled-data loops: [`SampledLoop`], the continuous building simulated exactly between
//!   the samples of a digital controller (plumb-lti's `DigitalController`: ZOH or Tustin, any
//!   sample time that is an integer multiple or fraction of the record step, a delay of whole
//!   samples), its controls held; the same controller through devices or on a yielding
//!   building in [`EvaluationLoop::digital`]. Its stability is plumb-lti's
//!   `SampledClosedLoop`'s.
//! - Rates of the plant state beside the outputs (`with_rates` of every closed loop): the
//!   story drift rates with every input acting, for the power criterion.
//!
//! - Yielding frames: [`simulate_plastic_frame`], Newmark with Newton iterations on a frame
//!   with plastic hinges (plumb-structure's `plastic::PlasticFrame`), a control law in the
//!   loop ([`FrameControl`]), the energy balance, and the ASCE benchmark's responses and
//!   damage criteria J7-J10 ([`PlasticRun::responses`], [`damage_criteria`]); a building
//!   without hinges (a user's M, C and K) in the same loop, linear:
//!   [`simulate_linear_building`]. The discrete map of one controller sample of that loop as
//!   it runs (Newmark's substeps, the force held), whose spectral radius decides whether its
//!   runs grow: [`newmark_sampled_loop`] (a plumb-lti `SampledClosedLoop`).
//!
//! Results are [`Histories`]: a time vector and one `Vec` per signal, with names and units.
//!
//! Names: a closed loop's inputs are its [`Disturbance`] (the ground acceleration and the other
//! w channels of the generalised plant; plumb-excitation's `Record` is the ground-motion record
//! one is made from), and what a run keeps is its [`Recording`] (which states and outputs).

// Numeric kernels index several arrays in one loop, and `!(a <= b)` is the NaN-aware test
// (a NaN norm counts as divergence).
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod actuator;
pub mod batch;
mod closed_loop;
mod dense;
mod error;
mod evaluation;
mod histories;
mod hysteresis;
mod inputs;
mod integration;
mod interconnect;
mod linear_building;
mod linear_rhs;
mod lsim;
mod matvec;
mod modal;
mod modal_second_order;
mod mr_damper;
mod newmark;
mod newmark_loop;
mod nonlinear;
mod ode;
mod plastic_frame;
mod rates;
mod report;
mod rosenbrock;
mod sampled;
mod second_order;
mod simulate_second_order;
mod skyline;

pub use actuator::{
    actuated_plant, ActuatorModel, HydraulicActuator, OIL_BULK_MODULUS, RETURN_PRESSURE,
    STROKE_TIME, SUPPLY_PRESSURE,
};
pub use batch::{lsim_batch, lsim_batch_with, BatchLsim, BatchOptions};
pub use closed_loop::{ClosedLoop, ClosedLoopOptions};
pub use dense::{Divergence, Hold, Kernel, Recording};
pub use error::{IntegrationFailure, SimError};
pub use evaluation::{Device, EvaluationLoop, EvaluationOptions, EvaluationRun};
pub use histories::{Histories, Lsim};
pub use hysteresis::{residual_drift, BoucWenShape, BoucWenStory, HystereticStories};
pub use inputs::{resample_linear, SampledInputs};
pub use integration::{IntegrationOptions, Integrator, LOOP_ATOL};
pub use interconnect::{Channel, Disturbance};
pub use linear_building::{
    simulate_linear_building, simulate_linear_building_with, LinearBuildingOptions,
    LinearBuildingRun,
};
pub use linear_rhs::LinearRhs;
pub use lsim::{lsim, lsim_with, LsimOptions, LsimPlan};
pub use modal::ModalOptions;
pub use modal_second_order::ModalSecondOrderPlan;
pub use mr_damper::MrDamper;
pub use newmark_loop::{newmark_sampled_loop, NewmarkReadings};
pub use nonlinear::{
    inter_story_drift, inter_story_velocity, ForceLaw, NonlinearClosedLoop, NonlinearOptions,
    NonlinearRun,
};
pub use ode::{dopri45, dopri45_with, rk4, Dopri45Options, OdeStats, Rhs, DOPRI45_RTOL};
pub use plastic_frame::{
    damage_criteria, simulate_plastic_frame, simulate_plastic_frame_with, DamageNormalisation,
    EnergyBalance, FrameControl, FrameResponses, FrameState, PlasticFrameOptions, PlasticRun,
    PlasticStats,
};
pub use report::{LsimMethod, LsimPath, LsimReport, ModalReport};
pub use rosenbrock::{rosenbrock, rosenbrock_with, RosenbrockOptions, ROSENBROCK_RTOL};
pub use sampled::{SampledLoop, SampledOptions};
pub use second_order::{
    absolute_acceleration_rows, Coordinates, SecondOrderMethod, SecondOrderOptions,
    SecondOrderOutputs, SecondOrderRun, SecondOrderSystem,
};
pub use simulate_second_order::{simulate_second_order, simulate_second_order_with};

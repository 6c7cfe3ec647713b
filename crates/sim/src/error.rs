use std::fmt;

use plumb_lti::LtiError;
use thiserror::Error;

/// What stopped an integration of a named run ([`SimError::Integration`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum IntegrationFailure {
    /// The state grew past the divergence bound (or became non-finite).
    Diverged,
    /// The step size the tolerance needs fell below the resolution of the time axis.
    StepSizeUnderflow,
    /// The step budget ran out.
    MaxSteps,
    /// The step budget ran out or the step size underflowed while the explicit method's
    /// stiffness test classified the problem as stiff: an implicit method is needed.
    Stiff,
    /// A recorded output came out non-finite.
    NonFiniteOutput,
    /// The Newton iterations of an implicit step did not converge.
    NotConverged,
}

impl fmt::Display for IntegrationFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Diverged => "diverged",
            Self::StepSizeUnderflow => "step size underflow",
            Self::MaxSteps => "step budget exhausted",
            Self::Stiff => "stiff (the explicit integrator is at its stability limit)",
            Self::NonFiniteOutput => "non-finite output",
            Self::NotConverged => "Newton iterations did not converge",
        })
    }
}

/// Errors of plumb-sim; each names the signal, option or condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimError {
    /// Input channels of different lengths, or too few samples.
    #[error("{what}: channel {channel} has {found} samples, expected {expected}")]
    InputLength {
        what: &'static str,
        channel: usize,
        expected: usize,
        found: usize,
    },
    /// The number of input channels does not match the system.
    #[error("{what}: expected {expected} channels, found {found}")]
    ChannelCount {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A time step that is not finite and positive.
    #[error("time step {what} = {value} must be finite and positive")]
    TimeStep { what: &'static str, value: f64 },
    /// Two signals meant to share a time step do not.
    #[error("time steps disagree: {what}: expected {expected} s, found {found} s")]
    TimeStepMismatch {
        what: &'static str,
        expected: f64,
        found: f64,
    },
    /// An input sample is NaN or infinite.
    #[error("non-finite input: {what}, channel {channel}, sample {sample}")]
    NonFinite {
        what: &'static str,
        channel: usize,
        sample: usize,
    },
    /// The initial state has the wrong length or a non-finite entry.
    #[error("initial state: {detail} (system has {expected} states)")]
    InitialState { expected: usize, detail: String },
    /// The state norm exceeded the divergence bound (an unstable system, or one whose growth
    /// exceeds what the caller allowed).
    #[error("simulation diverged at t = {time} s: state infinity-norm {norm:e} exceeds the bound {bound:e}")]
    Diverged { time: f64, norm: f64, bound: f64 },
    /// The adaptive integrator could not meet the tolerance: the step size underflowed.
    #[error("step size underflow at t = {time} s: h = {step:e} cannot meet rtol = {rtol:e}, atol = {atol:e}")]
    StepSizeUnderflow {
        time: f64,
        step: f64,
        rtol: f64,
        atol: f64,
    },
    /// The adaptive integrator used its step budget.
    #[error("maximum number of steps ({max_steps}) reached at t = {time} s")]
    MaxSteps { time: f64, max_steps: usize },
    /// A time window that is empty or outside the input.
    #[error("time window [{start}, {end}] s: {detail}")]
    Window {
        start: f64,
        end: f64,
        detail: String,
    },
    /// An output requested by name that the system does not have.
    #[error("unknown {what} '{name}'")]
    UnknownSignal { what: &'static str, name: String },
    /// An output or channel index out of range.
    #[error("{what} index {index} out of range ({available} available)")]
    Index {
        what: &'static str,
        index: usize,
        available: usize,
    },
    /// An option with an invalid value.
    #[error("option {what}: {detail}")]
    InvalidOption { what: &'static str, detail: String },
    /// The plant, physical-output system and controller do not fit together.
    #[error("interconnection: {what}: {detail}")]
    Interconnection { what: &'static str, detail: String },
    /// The loop through D22 and the controller's feedthrough cannot be closed.
    #[error("algebraic loop: {detail}")]
    AlgebraicLoop { detail: String },
    /// An error in one run of a batch.
    #[error("run {run}: {source}")]
    Run {
        run: usize,
        #[source]
        source: Box<SimError>,
    },
    /// An integration of a named run failed: when, in which state (by name) and with what
    /// value there, and the underlying error.
    #[error("run '{run}': {failure} at t = {time} s: {state} = {value:e}; {detail}")]
    Integration {
        run: String,
        failure: IntegrationFailure,
        time: f64,
        state: String,
        value: f64,
        detail: String,
    },
    /// An error of plumb-lti (discretisation, matrix exponential).
    #[error(transparent)]
    Lti(#[from] LtiError),
}

//! plumb's typed errors as Python exceptions: every error of a library crate becomes an
//! instance of one class of the hierarchy in `plumb/errors.py` (`PlumbError` and its
//! subclasses), with the crate's own message. Bad input (shapes, non-finite values, options
//! out of range) is an `InputError`, which is also a `ValueError`.

use plumb_dense::{DenseError, HistoryError};
use plumb_lti::LtiError;
use plumb_riccati::RiccatiError;
use plumb_robust::RobustError;
use plumb_sim::SimError;
use plumb_structure::StructureError;
use plumb_sync::SyncError;
use plumb_synthesis::SynthesisError;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyType;

/// An exception of class `class` (a name in `plumb.errors`) with message `msg`.
pub fn raise(class: &str, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    Python::attach(|py| {
        let cls = py
            .import("plumb.errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match cls {
            Ok(cls) => PyErr::from_type(cls, msg),
            // plumb.errors missing means a broken installation; say so with the message
            Err(e) => PyRuntimeError::new_err(format!("{msg} (plumb.errors unavailable: {e})")),
        }
    })
}

/// `what: message` in the class of the error.
fn prefixed(class: &str, what: &str, msg: String) -> PyErr {
    if what.is_empty() {
        raise(class, msg)
    } else {
        raise(class, format!("{what}: {msg}"))
    }
}

/// The class of a plumb-dense check or factorisation failure, whichever crate wraps it.
pub fn dense_class(e: &DenseError) -> &'static str {
    match e {
        DenseError::Dimension { .. } => "DimensionError",
        DenseError::NonFinite { .. } => "NonFiniteError",
        DenseError::NotSymmetric { .. } => "NotSymmetricError",
        DenseError::Singular { .. } => "SingularError",
        // a mass or stiffness matrix that must be positive definite: bad input
        DenseError::NotPositiveDefinite { .. } => "InvalidOptionError",
        DenseError::NoConvergence { .. } => "ConvergenceError",
        _ => "NumericalError",
    }
}

pub fn riccati_class(e: &RiccatiError) -> &'static str {
    match e {
        RiccatiError::Dense(d) => dense_class(d),
        RiccatiError::ImaginaryAxis { .. } | RiccatiError::NoStabilizingSolution { .. } => {
            "NoStabilisingSolutionError"
        }
        RiccatiError::Singular { .. } => "SingularError",
        RiccatiError::Convergence { .. } => "ConvergenceError",
        RiccatiError::Inaccurate { .. } => "AccuracyError",
        _ => "PlumbError",
    }
}

pub fn riccati_err(e: RiccatiError, what: &str) -> PyErr {
    prefixed(riccati_class(&e), what, e.to_string())
}

pub fn lti_class(e: &LtiError) -> &'static str {
    match e {
        LtiError::Dense(d) => dense_class(d),
        LtiError::Partition { .. } | LtiError::Index { .. } => "DimensionError",
        LtiError::Names { .. } | LtiError::InvalidArgument { .. } => "InvalidOptionError",
        LtiError::ReductionOrder { .. } => "InvalidOptionError",
        LtiError::Unstable { .. } | LtiError::Infinite { .. } => "UnstableError",
        LtiError::Singular { .. } => "SingularError",
        LtiError::Convergence { .. } => "ConvergenceError",
        _ => "NumericalError",
    }
}

pub fn lti_err(e: LtiError, what: &str) -> PyErr {
    prefixed(lti_class(&e), what, e.to_string())
}

pub fn synthesis_class(e: &SynthesisError) -> &'static str {
    match e {
        SynthesisError::Dimension { .. } | SynthesisError::Empty { .. } => "DimensionError",
        SynthesisError::Dense(d) => dense_class(d),
        SynthesisError::InvalidOption { .. } | SynthesisError::ReductionOrder { .. } => {
            "InvalidOptionError"
        }
        SynthesisError::NotStabilisable { .. } => "NotStabilisableError",
        SynthesisError::NotDetectable { .. } => "NotDetectableError",
        SynthesisError::D12RankDeficient { .. }
        | SynthesisError::D21RankDeficient { .. }
        | SynthesisError::ControlAxisZero { .. }
        | SynthesisError::MeasurementAxisZero { .. }
        | SynthesisError::D11NonzeroH2 { .. }
        | SynthesisError::IllPosed { .. } => "AssumptionError",
        SynthesisError::Infeasible { .. } | SynthesisError::NoFeasibleLevel { .. } => {
            "InfeasibleError"
        }
        SynthesisError::Riccati { source, .. } => riccati_class(source),
        SynthesisError::ReducedUnstable { .. } => "UnstableError",
        SynthesisError::Lti(l) => lti_class(l),
        _ => "NumericalError",
    }
}

pub fn synthesis_err(e: SynthesisError, what: &str) -> PyErr {
    prefixed(synthesis_class(&e), what, e.to_string())
}

pub fn sim_class(e: &SimError) -> &'static str {
    match e {
        SimError::InputLength { .. }
        | SimError::ChannelCount { .. }
        | SimError::InitialState { .. }
        | SimError::Index { .. }
        | SimError::UnknownSignal { .. } => "DimensionError",
        SimError::NonFinite { .. } => "NonFiniteError",
        SimError::TimeStep { .. }
        | SimError::TimeStepMismatch { .. }
        | SimError::Window { .. }
        | SimError::InvalidOption { .. } => "InvalidOptionError",
        SimError::Diverged { .. } => "DivergedError",
        SimError::Run { source, .. } => sim_class(source),
        SimError::Lti(l) => lti_class(l),
        _ => "SimulationError",
    }
}

pub fn sim_err(e: SimError, what: &str) -> PyErr {
    prefixed(sim_class(&e), what, e.to_string())
}

pub fn robust_class(e: &RobustError) -> &'static str {
    match e {
        RobustError::Structure { .. } | RobustError::Dimension { .. } => "DimensionError",
        RobustError::NonFinite { .. } => "NonFiniteError",
        RobustError::InvalidOption { .. } => "InvalidOptionError",
        RobustError::Unstable { .. } => "UnstableError",
        RobustError::Synthesis { source, .. } => synthesis_class(source),
        RobustError::Lti(l) => lti_class(l),
        _ => "NumericalError",
    }
}

pub fn robust_err(e: RobustError, what: &str) -> PyErr {
    prefixed(robust_class(&e), what, e.to_string())
}

pub fn structure_class(e: &StructureError) -> &'static str {
    match e {
        StructureError::Numerical { .. } => "NumericalError",
        StructureError::Lti(l) => lti_class(l),
        StructureError::Dense(d) => dense_class(d),
        StructureError::NonFinite { .. }
        | StructureError::History(HistoryError::NonFinite { .. }) => "NonFiniteError",
        StructureError::Length { .. }
        | StructureError::Empty { .. }
        | StructureError::History(_) => "DimensionError",
        // every other variant is a value out of its range (masses, modes, floors, radii)
        _ => "InvalidOptionError",
    }
}

pub fn structure_err(e: StructureError, what: &str) -> PyErr {
    prefixed(structure_class(&e), what, e.to_string())
}

pub fn sync_err(e: SyncError, what: &str) -> PyErr {
    let class = match &e {
        SyncError::Dense(d) => dense_class(d),
        SyncError::Singular { .. } => "SingularError",
        SyncError::Numerical { .. } => "NumericalError",
        SyncError::NonFinite { .. } | SyncError::History(HistoryError::NonFinite { .. }) => {
            "NonFiniteError"
        }
        SyncError::NegativeWeight { .. } => "InvalidOptionError",
        _ => "DimensionError",
    };
    prefixed(class, what, e.to_string())
}

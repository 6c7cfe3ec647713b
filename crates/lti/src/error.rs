use plumb_dense::DenseError;
use thiserror::Error;

/// Errors of plumb-lti; each names the matrix or condition at fault.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum LtiError {
    /// A check or factorisation of plumb-dense failed (shape, non-finite entry, singular or
    /// indefinite matrix, no convergence): its message names the matrix at fault.
    #[error(transparent)]
    Dense(#[from] DenseError),
    /// A list of signal names does not match the signal count.
    #[error("{what}: {found} names given for {expected} signals")]
    Names {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A partition asks for more measurements or controls than the system has.
    #[error("partition: {what} = {requested} exceeds the {available} available")]
    Partition {
        what: &'static str,
        requested: usize,
        available: usize,
    },
    /// A numerical kernel (eigenvalues, factorisation, Riccati/Lyapunov solver) failed.
    #[error("numerical failure in {what}: {detail}")]
    Numerical { what: &'static str, detail: String },
    /// A system that must be asymptotically stable (for a norm) has a pole with Re >= 0.
    #[error("{what}: the system is not asymptotically stable (largest pole real part {max_real_part:e})")]
    Unstable {
        what: &'static str,
        max_real_part: f64,
    },
    /// A matrix that must be inverted is singular or too ill-conditioned, judged by its
    /// reciprocal condition number `rcond` (smallest over largest singular value).
    #[error("{what} is singular or ill-conditioned (reciprocal condition {rcond:e} below {threshold:e})")]
    Singular {
        what: &'static str,
        rcond: f64,
        threshold: f64,
    },
    /// An index into the inputs or outputs is out of range.
    #[error("{what}: index {index} out of range for {len} signals")]
    Index {
        what: &'static str,
        index: usize,
        len: usize,
    },
    /// A scalar argument is out of its admissible range (sampling time, tolerance, ...).
    #[error("invalid argument {what} = {value:e}: {expected}")]
    InvalidArgument {
        what: &'static str,
        value: f64,
        expected: &'static str,
    },
    /// A norm is infinite: the H2 norm of a system with D != 0.
    #[error("{what} is infinite: {reason}")]
    Infinite {
        what: &'static str,
        reason: &'static str,
    },
    /// A reduced order outside `unstable <= order < full` (the unstable poles are kept).
    #[error("reduced order {requested} must be below the full order {full} and at least the number of unstable poles ({unstable}), which are kept")]
    ReductionOrder {
        requested: usize,
        full: usize,
        unstable: usize,
    },
    /// An iteration did not converge within its iteration budget.
    #[error("{what} did not converge in {iterations} iterations (bracket [{lower:e}, {upper:e}])")]
    Convergence {
        what: &'static str,
        iterations: usize,
        lower: f64,
        upper: f64,
    },
}
